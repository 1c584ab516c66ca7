// Control models the suite builds itself, independent of celhull: a hard-edged cube, a smooth torus
// and a stepped block with shallow ledges, with a correct inverted hull (positive controls, which
// must pass), and broken hulls (negative controls, which every viewer must show as failures): three
// on the cube, and one on the stepped block for the inner-contour band.
import { mkdirSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { buildGlb } from './glb.mjs';

const BODY_MATERIAL = {
  name: 'body',
  pbrMetallicRoughness: { baseColorFactor: [0.85, 0.55, 0.3, 1], metallicFactor: 0, roughnessFactor: 0.7 },
};
const outlineMaterial = (doubleSided) => ({
  name: 'celhull_outline',
  pbrMetallicRoughness: { baseColorFactor: [0, 0, 0, 1], metallicFactor: 0, roughnessFactor: 1 },
  doubleSided,
  extensions: { KHR_materials_unlit: {} },
  extras: { celhull: { role: 'outline', color: '#000000' } },
});

/** A cube of side 2 centred on the origin with split (per-face) vertices: hard edges everywhere. */
export function hardCube() {
  const faces = [
    [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    [[-1, 0, 0], [0, 1, 0], [0, 0, -1]],
    [[0, 1, 0], [0, 0, 1], [1, 0, 0]],
    [[0, -1, 0], [0, 0, -1], [1, 0, 0]],
    [[0, 0, 1], [1, 0, 0], [0, 1, 0]],
    [[0, 0, -1], [-1, 0, 0], [0, 1, 0]],
  ];
  const pos = [];
  const nor = [];
  const idx = [];
  for (const [n, u, v] of faces) {
    const base = pos.length / 3;
    for (const [su, sv] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
      for (let k = 0; k < 3; k++) pos.push(n[k] + su * u[k] + sv * v[k]);
      nor.push(...n);
    }
    idx.push(base, base + 1, base + 2, base, base + 2, base + 3);
  }
  return { positions: new Float32Array(pos), normals: new Float32Array(nor), indices: new Uint16Array(idx) };
}

/** An axis-aligned box [x0,x1] x [y0,y1] x [z0,z1] with split vertices, appended to body. */
function addBox(body, [x0, y0, z0], [x1, y1, z1]) {
  const c = hardCube();
  const base = body.pos.length / 3;
  for (let i = 0; i < c.positions.length; i += 3) {
    body.pos.push(x0 + ((c.positions[i] + 1) / 2) * (x1 - x0), y0 + ((c.positions[i + 1] + 1) / 2) * (y1 - y0), z0 + ((c.positions[i + 2] + 1) / 2) * (z1 - z0));
    body.nor.push(c.normals[i], c.normals[i + 1], c.normals[i + 2]);
  }
  for (const k of c.indices) body.idx.push(base + k);
}

/**
 * A stepped block: a base slab with two thin tiers stacked on it, each a separate closed box (as
 * PalmTree's trunk segments are), set back by 8 outline widths and 0.3 outline widths tall, so that
 * from the suite's views (elevation 20° and 35°) the ledge behind a tier is a depth step of about
 * 0.5-0.9 outline widths: shallower than the width, where the hull of the tier still draws its line
 * over the tier below (the inner-contour band has to set such lines apart, and only them).
 */
const SETBACK = 8;
export function steppedBlock(widthFrac) {
  const body = { pos: [], nor: [], idx: [] };
  // the extent (and so the outline width) is nearly that of the base slab alone
  const w = widthFrac * Math.hypot(2, 0.62, 2);
  addBox(body, [-1, 0, -1], [1, 0.6, 1]);
  let y = 0.6;
  for (let k = 1; k <= 2; k++) {
    const e = 1 - SETBACK * w * k;
    addBox(body, [-e, y, -e], [e, y + 0.3 * w, e]);
    y += 0.3 * w;
  }
  return { positions: new Float32Array(body.pos), normals: new Float32Array(body.nor), indices: new Uint16Array(body.idx) };
}

/** A smooth torus (major radius R, minor r), seam vertices shared: no hard edges. */
export function smoothTorus(R = 1, r = 0.4, nu = 48, nv = 24) {
  const pos = [];
  const nor = [];
  const idx = [];
  for (let i = 0; i < nu; i++) {
    const u = (i / nu) * Math.PI * 2;
    for (let j = 0; j < nv; j++) {
      const v = (j / nv) * Math.PI * 2;
      const n = [Math.cos(u) * Math.cos(v), Math.sin(v), Math.sin(u) * Math.cos(v)];
      pos.push(Math.cos(u) * R + n[0] * r, n[1] * r, Math.sin(u) * R + n[2] * r);
      nor.push(...n);
    }
  }
  for (let i = 0; i < nu; i++) {
    for (let j = 0; j < nv; j++) {
      const a = i * nv + j;
      const b = ((i + 1) % nu) * nv + j;
      const c = ((i + 1) % nu) * nv + ((j + 1) % nv);
      const d = i * nv + ((j + 1) % nv);
      idx.push(a, d, c, a, c, b);
    }
  }
  return { positions: new Float32Array(pos), normals: new Float32Array(nor), indices: new Uint16Array(idx) };
}

/**
 * An inverted hull of a body.
 * weld: true welds vertices by exact position and offsets along the angle-weighted average of the
 *       face normals around each welded vertex (what celhull does by default); false offsets every
 *       vertex along its own split NORMAL (the classic crack bug).
 * reverse: reverse the winding (correct) or keep it (bug).
 */
export function hull(body, width, { weld = true, reverse = true } = {}) {
  const { positions: P, normals: N, indices: I } = body;
  const n = P.length / 3;
  const outPos = [];
  const remap = new Int32Array(n);
  if (weld) {
    const key = new Map();
    for (let i = 0; i < n; i++) {
      const k = `${P[3 * i]},${P[3 * i + 1]},${P[3 * i + 2]}`;
      if (!key.has(k)) {
        key.set(k, outPos.length / 3);
        outPos.push(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
      }
      remap[i] = key.get(k);
    }
    const acc = new Float64Array(outPos.length);
    const sub = (u, v) => [0, 1, 2].map((k) => P[3 * u + k] - P[3 * v + k]);
    const dot = (u, v) => u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    for (let t = 0; t < I.length; t += 3) {
      const [a, b, c] = [I[t], I[t + 1], I[t + 2]];
      const e1 = sub(b, a);
      const e2 = sub(c, a);
      const cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      const area2 = Math.hypot(...cr);
      if (!area2) continue;
      for (const [v, p, q] of [[a, b, c], [b, c, a], [c, a, b]]) {
        const u1 = sub(p, v);
        const u2 = sub(q, v);
        const angle = Math.acos(Math.max(-1, Math.min(1, dot(u1, u2) / (Math.hypot(...u1) * Math.hypot(...u2)))));
        for (let k = 0; k < 3; k++) acc[3 * remap[v] + k] += (cr[k] / area2) * angle;
      }
    }
    for (let v = 0; v < outPos.length / 3; v++) {
      const l = Math.hypot(acc[3 * v], acc[3 * v + 1], acc[3 * v + 2]) || 1;
      for (let k = 0; k < 3; k++) outPos[3 * v + k] += (acc[3 * v + k] / l) * width;
    }
  } else {
    for (let i = 0; i < n; i++) {
      remap[i] = i;
      for (let k = 0; k < 3; k++) outPos.push(P[3 * i + k] + N[3 * i + k] * width);
    }
  }
  const idx = [];
  for (let t = 0; t < I.length; t += 3) {
    const [a, b, c] = [remap[I[t]], remap[I[t + 1]], remap[I[t + 2]]];
    if (reverse) idx.push(a, c, b);
    else idx.push(a, b, c);
  }
  return { positions: new Float32Array(outPos), indices: new Uint16Array(idx) };
}

const diagonal = (P) => {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < P.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      min[k] = Math.min(min[k], P[i + k]);
      max[k] = Math.max(max[k], P[i + k]);
    }
  }
  return Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
};

function bodyOnly(body, name) {
  return buildGlb({
    meshes: [{ name, primitives: [{ ...body, material: 0 }] }],
    materials: [BODY_MATERIAL],
  });
}

function withHull(body, h, name, doubleSided) {
  return buildGlb({
    meshes: [{ name, primitives: [{ ...body, material: 0 }, { positions: h.positions, indices: h.indices, material: 1, extras: { celhull: { role: 'hull' } } }] }],
    materials: [BODY_MATERIAL, outlineMaterial(doubleSided)],
    extensionsUsed: ['KHR_materials_unlit'],
  });
}

/**
 * Writes the control models into dir and returns their descriptions:
 * { name, kind: 'positive'|'negative', bug, original, baked }.
 */
export function writeControls(dir, widthFrac) {
  mkdirSync(dir, { recursive: true });
  const cube = hardCube();
  const torus = smoothTorus();
  const steps = steppedBlock(widthFrac);
  const wc = diagonal(cube.positions) * widthFrac;
  const wt = diagonal(torus.positions) * widthFrac;
  const ws = diagonal(steps.positions) * widthFrac;
  const defs = [
    { name: 'control+cube', kind: 'positive', bug: null, body: cube, hull: hull(cube, wc), doubleSided: false },
    { name: 'control+torus', kind: 'positive', bug: null, body: torus, hull: hull(torus, wt), doubleSided: false },
    { name: 'control-winding', kind: 'negative', bug: 'hull winding not reversed', body: cube, hull: hull(cube, wc, { reverse: false }), doubleSided: false },
    { name: 'control-doublesided', kind: 'negative', bug: 'outline material doubleSided: true', body: cube, hull: hull(cube, wc), doubleSided: true },
    { name: 'control-splitnormals', kind: 'negative', bug: 'hull offset along split (unwelded) normals', body: cube, hull: hull(cube, wc, { weld: false }), doubleSided: false },
    { name: 'control+steps', kind: 'positive', bug: null, body: steps, hull: hull(steps, ws), doubleSided: false },
    // A hull three times the width asked for (as a width taken in a node's local space under a
    // scale of 3 would be): the rim is still whole, but the inner lines at the ledges are wider
    // than any correct hull can draw, so the inner-contour band must not swallow them.
    { name: 'control-wide', kind: 'negative', bug: 'hull three times the width asked for', body: steps, hull: hull(steps, 3 * ws), doubleSided: false },
  ];
  const written = new Map();
  return defs.map((d) => {
    const bodyName = d.body === cube ? 'cube' : d.body === torus ? 'torus' : 'steps';
    const original = path.join(dir, `${bodyName}.glb`);
    if (!written.has(original)) {
      writeFileSync(original, bodyOnly(d.body, bodyName));
      written.set(original, true);
    }
    const baked = path.join(dir, `${d.name}.baked.glb`);
    writeFileSync(baked, withHull(d.body, d.hull, bodyName, d.doubleSided));
    return { name: d.name, kind: d.kind, bug: d.bug, original, baked };
  });
}
