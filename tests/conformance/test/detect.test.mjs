// Unit tests of the outline detector on synthetic images: node --test tests/conformance/test/
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { detect } from '../lib/detect.mjs';

const W = 64;
const H = 64;
const BG_A = [232, 200, 232];
const BG_B = [176, 226, 188];
const BODY = [200, 150, 90];

function image(fn) {
  const d = new Uint8Array(W * H * 4);
  for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) {
    const c = fn(x, y);
    d.set([...c, 255], (y * W + x) * 4);
  }
  return d;
}
const r = (x, y) => Math.hypot(x - 32, y - 32);
const inDisk = (x, y) => r(x, y) <= 20;
const orig = (bg) => image((x, y) => (inDisk(x, y) ? BODY : bg));
const run = (bakedFn) => detect({ origA: orig(BG_A), origB: orig(BG_B), baked: image(bakedFn), width: W, height: H });

test('a full rim passes', () => {
  const res = run((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 23 ? [0, 0, 0] : BG_A));
  assert.equal(res.coverage, 1);
  assert.equal(res.gaps, 0);
  assert.equal(res.interiorChanged, 0);
  assert.ok(res.pass, res.reasons.join());
  assert.ok(res.rimPx > 2 && res.rimPx < 4, `rim ${res.rimPx}`);
});

test('no outline at all fails on coverage and is one long gap', () => {
  const res = run((x, y) => (inDisk(x, y) ? BODY : BG_A));
  assert.equal(res.coverage, 0);
  assert.equal(res.gaps, 1);
  assert.ok(!res.pass);
});

test('a notch of 4 ring pixels is a gap even with coverage above 0.95', () => {
  const res = run((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 23 && !(x >= 51 && y >= 30 && y <= 33) ? [0, 0, 0] : BG_A));
  assert.ok(res.coverage >= 0.95, `coverage ${res.coverage}`);
  assert.equal(res.gaps, 1);
  assert.ok(!res.pass);
});

test('two isolated missing ring pixels are not a gap', () => {
  const res = run((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 23 && !(x === 52 && (y === 32 || y === 33)) ? [0, 0, 0] : BG_A));
  assert.equal(res.gaps, 0);
  assert.ok(res.pass, res.reasons.join());
});

test('a hull drawn over the body fails on interior change', () => {
  const res = run((x, y) => (r(x, y) <= 23 ? [0, 0, 0] : BG_A));
  assert.equal(res.coverage, 1);
  assert.ok(res.interiorChanged > 0.9);
  assert.ok(!res.pass);
});

test('a body colour equal to the background is still inside the silhouette', () => {
  const o = (bg) => image((x, y) => (inDisk(x, y) ? (x < 32 ? BG_A : BODY) : bg));
  const res = detect({ origA: o(BG_A), origB: o(BG_B), baked: image((x, y) => (inDisk(x, y) ? (x < 32 ? BG_A : BODY) : r(x, y) <= 23 ? [0, 0, 0] : BG_A)), width: W, height: H });
  assert.ok(res.pass, res.reasons.join());
  assert.equal(res.maskPx, [...Array(W * H).keys()].filter((p) => inDisk(p % W, Math.floor(p / W))).length);
});

test('a changed patch inside the body, away from contours, counts', () => {
  const res = run((x, y) => (inDisk(x, y) ? (r(x, y) < 6 ? [0, 0, 0] : BODY) : r(x, y) <= 23 ? [0, 0, 0] : BG_A));
  assert.ok(res.interiorChanged > 0.02);
  assert.ok(!res.pass);
});

test('inner-contour band: changes along a depth jump are set apart, elsewhere they count', () => {
  // left half of the disk is a near part (depth 5), right half a far one (depth 9)
  const depth = new Float32Array(W * H).fill(Infinity);
  for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) if (inDisk(x, y)) depth[y * W + x] = x < 32 ? 5 : 9;
  const line = (x, y) => inDisk(x, y) && x >= 32 && x < 35; // inner line drawn over the far part
  const baked = image((x, y) => (inDisk(x, y) ? (line(x, y) ? [0, 0, 0] : BODY) : r(x, y) <= 23 ? [0, 0, 0] : BG_A));
  const args = { origA: orig(BG_A), origB: orig(BG_B), baked, width: W, height: H, depth, widthWorld: 0.1, fovDeg: 30 };
  const res = detect(args);
  assert.ok(res.interiorChangedRaw > 0.02, `raw ${res.interiorChangedRaw}`);
  assert.equal(res.interiorChanged, 0);
  assert.ok(res.pass, res.reasons.join());
  // the same line where there is no depth jump is an interior change
  const flat = detect({ ...args, depth: new Float32Array(W * H).map((_, p) => (inDisk(p % W, Math.floor(p / W)) ? 5 : Infinity)) });
  assert.ok(!flat.pass);
});

// A near part (x < 32) over a far one (x >= 32); depth(x) gives the depth of a disk pixel.
function bandCase(depthAt, lineAt) {
  const depth = new Float32Array(W * H).fill(Infinity);
  for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) if (inDisk(x, y)) depth[y * W + x] = depthAt(x);
  const baked = image((x, y) => (inDisk(x, y) ? (lineAt(x) ? [0, 0, 0] : BODY) : r(x, y) <= 23 ? [0, 0, 0] : BG_A));
  // widthWorld 0.1 at depth 5: a hull 2.4 px wide on screen
  return detect({ origA: orig(BG_A), origB: orig(BG_B), baked, width: W, height: H, depth, widthWorld: 0.1, fovDeg: 30 });
}
const farLine = (x) => x >= 32 && x < 35;

test('inner-contour band: a step shallower than the hull width (half of it) is still a contour', () => {
  const res = bandCase((x) => (x < 32 ? 5 : 5.05), farLine);
  assert.ok(res.interiorChangedRaw > 0.02, `raw ${res.interiorChangedRaw}`);
  assert.equal(res.interiorChanged, 0);
  assert.ok(res.pass, res.reasons.join());
});

test('inner-contour band: a step of a fifth of the hull width is not a contour', () => {
  const res = bandCase((x) => (x < 32 ? 5 : 5.02), farLine);
  assert.ok(!res.pass, 'a line at a 0.2-width step passed');
});

test('inner-contour band: a step of one hull width past a slanted near part is a contour', () => {
  // GlassBrokenWindow's glass groove seen at 50°: the frame's face recedes by a third of the hull
  // width a pixel, and its lip steps down to the far wall by about one width more: the step is only
  // three times the slope, but far more than the face's own continuation
  const slant = 0.035;
  const res = bandCase((x) => (x < 32 ? 5 - slant * (31 - x) : 5 + 3 * slant + slant * (x - 32)), farLine);
  assert.ok(res.interiorChangedRaw > 0.02, `raw ${res.interiorChangedRaw}`);
  assert.equal(res.interiorChanged, 0);
  assert.ok(res.pass, res.reasons.join());
});

test('inner-contour band: a slanted or curving surface without a step is no contour', () => {
  // the same slope with no step, and a surface curving away (its slope grows pixel to pixel)
  const plane = bandCase((x) => 5 + 0.035 * (x - 31), farLine);
  assert.ok(!plane.pass, 'a line on a slanted plane passed');
  const curve = bandCase((x) => 5 + 0.002 * (x - 12) ** 2, farLine);
  assert.ok(!curve.pass, 'a line on a curving surface passed');
});

test('inner-contour band: a line wider than the hull can draw is counted beyond its reach', () => {
  const res = bandCase((x) => (x < 32 ? 5 : 9), (x) => x >= 32 && x < 41);
  assert.ok(res.interiorChanged > 0.02, `changed ${res.interiorChanged}`);
  assert.ok(!res.pass);
});

test('inner-contour band: the near part is never set apart, even where it recedes past the far limit', () => {
  // the near part's depth grows by 0.05 a pixel away from the contour: 3 px in, it is deeper than
  // the near edge by more than the hull width; a line drawn there is on the near part itself
  const res = bandCase((x) => (x < 32 ? 5 + 0.05 * (31 - x) : 5.5), (x) => x >= 27 && x < 29);
  assert.ok(res.interiorChanged > 0.02, `changed ${res.interiorChanged}`);
  assert.ok(!res.pass);
});

test('a black card around a leaf fails: dark beyond the line where the original shows nothing', () => {
  // The leaf is the disk; the baked file draws its outline and a black square card behind it.
  const res = run((x, y) => (inDisk(x, y) ? BODY : Math.abs(x - 32) <= 28 && Math.abs(y - 32) <= 28 ? [0, 0, 0] : BG_A));
  assert.equal(res.coverage, 1);
  assert.ok(res.strayDarkPx > 20, `stray ${res.strayDarkPx}`);
  assert.ok(!res.pass);
  assert.ok(res.reasons.some((r) => r.includes('beyond the line')), res.reasons.join());
});

test('the reach of a line follows the hull width at the depth of the silhouette', () => {
  // A rim of 3 px passes with a depth map that makes the hull 2 px wide (reach 2 x 2 + 2 = 6 px),
  // a rim of 9 px does not.
  const depth = new Float32Array(W * H).fill(10);
  const fovDeg = 30;
  const kPx = W / (2 * Math.tan((fovDeg * Math.PI) / 360));
  const widthWorld = (2 * 10) / kPx;
  const bake = (rim) => detect({
    origA: orig(BG_A), origB: orig(BG_B), width: W, height: H, depth, widthWorld, fovDeg,
    baked: image((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 20 + rim ? [0, 0, 0] : BG_A)),
  });
  assert.equal(bake(3).strayDarkPx, 0);
  assert.ok(bake(3).pass, bake(3).reasons.join());
  assert.ok(bake(9).strayDarkPx > 100);
  assert.ok(!bake(9).pass);
});

test('pixels seen through glass are not ring and need no line', () => {
  // A disk with a see-through band around it (the background at half strength): the band needs
  // no outline; the outline is around the opaque disk where it touches plain background.
  const glass = (bg) => image((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 26 && x < 32 ? bg.map((c) => c / 2 + 60) : bg));
  const res = detect({
    origA: glass(BG_A), origB: glass(BG_B), width: W, height: H,
    baked: image((x, y) => (inDisk(x, y) ? BODY : r(x, y) <= 26 && x < 32 ? BG_A.map((c) => c / 2 + 60) : r(x, y) <= 23 ? [0, 0, 0] : BG_A)),
  });
  assert.ok(res.seeThroughPx > 100, `see-through ${res.seeThroughPx}`);
  assert.ok(res.coverage >= 0.95, `coverage ${res.coverage}`);
  assert.equal(res.gaps, 0);
  assert.ok(res.pass, res.reasons.join());
});
