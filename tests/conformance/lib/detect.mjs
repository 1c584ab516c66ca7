// The outline detector. Pure functions over RGBA8 images (Uint8Array, top row first).
//
// Inputs, all from the same camera in the same viewer:
//   origA  - the original file on background A
//   origB  - the original file on background B (only used to find the silhouette)
//   baked  - the baked file on background A
// The silhouette mask is the set of pixels that do not change when the background changes, so it is
// exact whatever the model's own colours are (a model pixel that happens to equal the background
// colour is still found). The ring is the one-pixel band just outside the mask: pixels not in the
// mask with a mask pixel among their 8 neighbours.
//   coverage         - fraction of ring pixels that are dark in the baked render
//   gaps             - number of runs of 3 or more consecutive non-dark ring pixels. The ring is a
//                      one-pixel-wide closed curve (or several: outer contour, holes, separate parts),
//                      and a run along it is a connected stretch of ring pixels, so runs are found
//                      as 8-connected components of non-dark ring pixels, walking the ring from pixel
//                      to neighbouring pixel.
//   interiorChangedRaw - fraction of mask pixels whose colour changed notably (any channel by more
//                      than CHANGE_DELTA) between the original and the baked render
//   interiorChanged  - the same, leaving out the band along inner contours (see contourBand) where
//                      an inverted hull correctly draws inner silhouette lines; needs the depth map
//                      of the original (from three.js, same camera). Without one it equals the raw.
//   rimPx            - mean rim width in pixels: dark pixels outside the mask within RIM_SEARCH px
//                      of it, divided by the ring length (information, not a pass criterion)
//   strayDarkPx      - dark pixels where the original shows nothing (plain background), farther
//                      from the silhouette than a line can reach (STRAY.reach hull widths on screen,
//                      at the depth of the nearest silhouette pixel, + STRAY.slackPx): a black card
//                      around a leaf, the far wall's hull seen through a hole
// See-through pixels (glass: the background shows through, attenuated) are neither silhouette nor
// background: they are left out of the ring (celhull gives glass no hull), but a dark one beyond
// the line's reach is stray (a hull drawn on glass shows through it).
// What gets no hull by design (see skips.mjs): with hulledA/hulledB, the original rendered
// without those primitives, the *hulled* silhouette is known. Then the ring is only the ring
// pixels next to a hulled silhouette pixel, silhouette pixels of unhulled surfaces within the
// line's reach of a hulled one are not counted as changed (the line of a part next to glass or
// a point cloud, seen through or beside it), and the reach of strayDarkPx is measured from the
// hulled silhouette.
// Pass: coverage >= 0.95, gaps == 0, interiorChanged <= 0.02, strayDarkPx <= STRAY.maxPx (or
// STRAY.maxRingFrac of the ring, if more).

export const THRESHOLDS = { coverage: 0.95, gaps: 0, interiorChanged: 0.02, gapRun: 3 };
export const DARK_LUMA = 64; // 0..255; the outline is unlit black (0), backgrounds are far above
export const MASK_DELTA = 8; // a pixel that moves by more than this with the background is background
export const CHANGE_DELTA = 40; // "changed notably"
const RIM_SEARCH = 12;
// A pixel that is not silhouette and lets less than this share of the background difference
// through is seen through a surface (glass), not empty background.
export const SEE_THROUGH = 0.85;
const GLASS_EDGE = 3;
// "Nothing dark beyond the line width": a correct hull reaches at most its width beyond the
// silhouette (card rims, open-edge tilts; folds lengthen offsets inward, not past the contour).
// Twice the on-screen width, plus rasterization slack, is allowed.
export const STRAY = { reach: 2, slackPx: 2, maxPx: 12, maxRingFrac: 0.01 };

const luma = (d, i) => 0.2126 * d[i] + 0.7152 * d[i + 1] + 0.0722 * d[i + 2];

export function silhouette(origA, origB, w, h) {
  const mask = new Uint8Array(w * h);
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    const dd = Math.max(Math.abs(origA[i] - origB[i]), Math.abs(origA[i + 1] - origB[i + 1]), Math.abs(origA[i + 2] - origB[i + 2]));
    mask[p] = dd <= MASK_DELTA ? 1 : 0;
  }
  return mask;
}

/**
 * Pixels of the original seen through a surface: not silhouette, but the background shows through
 * them attenuated (less than SEE_THROUGH of the largest background difference in the image).
 */
export function seeThroughOf(origA, origB, mask, w, h) {
  const diff = new Float32Array(w * h);
  let full = 0;
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    diff[p] = Math.max(Math.abs(origA[i] - origB[i]), Math.abs(origA[i + 1] - origB[i + 1]), Math.abs(origA[i + 2] - origB[i + 2]));
    if (diff[p] > full) full = diff[p];
  }
  const out = new Uint8Array(w * h);
  if (!full) return out;
  for (let p = 0; p < w * h; p++) if (!mask[p] && diff[p] < SEE_THROUGH * full) out[p] = 1;
  return out;
}

export function ringOf(mask, w, h) {
  const ring = new Uint8Array(w * h);
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const p = y * w + x;
      if (mask[p]) continue;
      let near = 0;
      for (let dy = -1; dy <= 1 && !near; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const xx = x + dx;
          const yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          if (mask[yy * w + xx]) { near = 1; break; }
        }
      }
      ring[p] = near;
    }
  }
  return ring;
}

/** Sizes of the 8-connected components of the pixels where sel is set. */
function componentSizes(sel, w, h) {
  const seen = new Uint8Array(w * h);
  const sizes = [];
  const stack = [];
  for (let s = 0; s < w * h; s++) {
    if (!sel[s] || seen[s]) continue;
    let n = 0;
    seen[s] = 1;
    stack.push(s);
    while (stack.length) {
      const p = stack.pop();
      n++;
      const x = p % w;
      const y = (p - x) / w;
      for (let dy = -1; dy <= 1; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const xx = x + dx;
          const yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const q = yy * w + xx;
          if (sel[q] && !seen[q]) { seen[q] = 1; stack.push(q); }
        }
      }
    }
    sizes.push(n);
  }
  return sizes;
}

/**
 * Distance (chessboard, in px) from the mask, up to limit (limit+1 beyond), and for each pixel
 * reached the index of a nearest mask pixel (-1 where none within limit).
 */
function nearestMask(mask, w, h, limit) {
  const dist = new Uint16Array(w * h).fill(limit + 1);
  const from = new Int32Array(w * h).fill(-1);
  let frontier = [];
  for (let p = 0; p < w * h; p++) if (mask[p]) { dist[p] = 0; from[p] = p; frontier.push(p); }
  for (let d = 1; d <= limit && frontier.length; d++) {
    const next = [];
    for (const p of frontier) {
      const x = p % w;
      const y = (p - x) / w;
      for (let dy = -1; dy <= 1; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const xx = x + dx;
          const yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const q = yy * w + xx;
          if (dist[q] > d) { dist[q] = d; from[q] = from[p]; next.push(q); }
        }
      }
    }
    frontier = next;
  }
  return { dist, from };
}

// The inner-contour band (see contourBand). A contour is a depth step between neighbouring pixels
// of at least CONTOUR.jumpFrac hull widths that is CONTOUR.steep times steeper than the surface on
// either side. A quarter of the hull width, not a whole one: where a near part occludes a farther
// surface, a correct hull draws its line over the far surface whatever the step's depth (the hull of
// the occluding edge lies between the two depths), so shallow steps have full-width lines too:
// PalmTree's stacked trunk segments (ledges of about half the width), the milk truck's door and
// grille recesses. Not lower: steps of a few percent of the width are what quantized positions and
// coplanar layers produce, and they are no occlusion. Past a slanted near surface a step is also a
// contour when it is slant times its slope and slantStep hull widths beyond its continuation.
export const CONTOUR = { jumpFrac: 0.25, steep: 4, slant: 2, slantStep: 0.5 };

/**
 * Inner contours: mask pixels next to a depth step (a near part in front of a farther surface, see
 * CONTOUR). There the hull of the near part rightly draws a line over the far surface (the inner
 * silhouette lines of a cel outline), so a band beyond them, as wide as the hull can be on screen
 * there, is set apart from the interior measure. Returns a Uint8Array band mask.
 */
export function contourBand(mask, depth, w, h, { widthWorld, fovDeg, jumpFrac = CONTOUR.jumpFrac, steep = CONTOUR.steep }) {
  const band = new Uint8Array(w * h);
  const k = (w / (2 * Math.tan((fovDeg * Math.PI) / 360))) * widthWorld; // hull width in px at depth 1
  const D = (x, y) => {
    if (x < 0 || y < 0 || x >= w || y >= h) return NaN;
    const p = y * w + x;
    return mask[p] && Number.isFinite(depth[p]) ? depth[p] : NaN;
  };
  // A jump between neighbours p and q counts when it exceeds jumpFrac hull widths and is far steeper
  // than the surface on either side of it (so that a surface seen at a grazing angle, whose depth
  // ramps up quickly but smoothly, is not taken for an occluding contour).
  const isJump = (x, y, dx, dy) => {
    const dp = D(x, y);
    const dq = D(x + dx, y + dy);
    if (!(dq - dp > jumpFrac * widthWorld)) return false;
    const before = Math.abs(dp - D(x - dx, y - dy));
    const after = Math.abs(D(x + 2 * dx, y + 2 * dy) - dq);
    // Next to the silhouette one side's slope is unknown: the other decides (a far surface one
    // pixel wide, such as the back lip of a window frame's glass groove seen past the front
    // lip, is still a far surface). With neither side known it is not counted.
    if (Number.isNaN(before) && Number.isNaN(after)) return false;
    const slope = Math.max(Number.isNaN(before) ? 0 : before, Number.isNaN(after) ? 0 : after);
    // On a slanted surface (a frame's face seen at 50°, whose depth changes by a third of the hull
    // width a pixel) a step of one hull width is only three times the slope: it is an occlusion
    // too when it exceeds the surface's own continuation (its slope) by slantStep hull widths and
    // is at least slant times the slope (a surface curving away, whose slope grows pixel to pixel,
    // is no occlusion: its far side's slope is as large as the step).
    return dq - dp > steep * slope || (dq - dp > CONTOUR.slant * slope && dq - dp - slope > CONTOUR.slantStep * widthWorld);
  };
  // A contour-sized step either way between neighbours a and a + e (for the flood below; a side
  // whose slope is unknown counts as flat, so that more steps block).
  const blocks = (ax, ay, ex, ey) => {
    const da = D(ax, ay);
    const db = D(ax + ex, ay + ey);
    const jump = Math.abs(db - da);
    if (!(jump >= jumpFrac * widthWorld)) return false;
    const before = Math.abs(da - D(ax - ex, ay - ey)) || 0;
    const after = Math.abs(D(ax + 2 * ex, ay + 2 * ey) - db) || 0;
    return jump > steep * Math.max(before, after);
  };
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const p = y * w + x;
      if (Number.isNaN(D(x, y))) continue;
      for (const [dx, dy] of [[1, 0], [-1, 0], [0, 1], [0, -1]]) {
        if (!isJump(x, y, dx, dy)) continue;
        // p is on the near part, q = p + (dx, dy) on the far surface. The near part's hull can draw
        // over the far surface beyond the contour, up to its on-screen width there (and a pixel for
        // rasterization): a disk of radius 1.25 hull widths + 1 px around p. Only the far surface
        // is set apart: the pixels in that disk that are joined to q without crossing a contour (a
        // step as the one from p to q, either way), and deeper than p by the hull width or, at a
        // shallower step, by half the step. The near part's own pixels lie across the contour and
        // are never set apart (not even where the near part recedes from the camera), so a hull
        // that covers a part itself is still counted; nor is a line wider than a hull of the given
        // width can draw (control-wide).
        const r = 1.25 * (k / depth[p]) + 1;
        const q0 = p + dy * w + dx;
        const limit = depth[p] + Math.min(widthWorld, (depth[q0] - depth[p]) / 2);
        const stack = [q0];
        const seen = new Set([q0]);
        while (stack.length) {
          const q = stack.pop();
          band[q] = 1;
          const qx = q % w;
          const qy = (q - qx) / w;
          for (const [ex, ey] of [[1, 0], [-1, 0], [0, 1], [0, -1]]) {
            const nx = qx + ex;
            const ny = qy + ey;
            if ((nx - x) ** 2 + (ny - y) ** 2 > r * r) continue;
            const dn = D(nx, ny);
            const n = ny * w + nx;
            if (!(dn > limit) || seen.has(n) || blocks(qx, qy, ex, ey)) continue;
            seen.add(n);
            stack.push(n);
          }
        }
      }
    }
  }
  return band;
}

/**
 * Runs the detector. Returns the measures, the verdict and a diagnostic RGBA image:
 * the baked render, dimmed, with ring pixels green where dark (outline present) and red where not,
 * and changed interior pixels yellow (blue where they lie in the inner-contour band).
 */
export function detect({ origA, origB, baked, width: w, height: h, depth = null, widthWorld = 0, fovDeg = 30, hulledA = null, hulledB = null }) {
  const mask = silhouette(origA, origB, w, h);
  // the silhouette of what has a hull (all of it, unless told otherwise)
  const hulled = hulledA && hulledB ? silhouette(hulledA, hulledB, w, h).map((v, p) => v & mask[p]) : mask;
  const seeThrough = seeThroughOf(origA, origB, mask, w, h);
  const ring = ringOf(mask, w, h);
  let unhulledRing = 0;
  if (hulled !== mask) {
    // only ring pixels next to a surface that has a hull must carry a line
    for (let p = 0; p < w * h; p++) {
      if (!ring[p]) continue;
      const x = p % w;
      const y = (p - x) / w;
      let near = false;
      for (let dy = -1; dy <= 1 && !near; dy++) {
        for (let dx = -1; dx <= 1; dx++) {
          const xx = x + dx;
          const yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < w && yy < h && hulled[yy * w + xx]) { near = true; break; }
        }
      }
      if (!near) { ring[p] = 0; unhulledRing++; }
    }
  }
  // The contour of a see-through surface (a glass's rim, which a viewer may render opaque where
  // it reflects at a grazing angle): silhouette pixels within GLASS_EDGE px of see-through pixels.
  // A ring pixel all of whose silhouette neighbours are such is the glass's own contour: no line.
  const nearGlass = nearestMask(seeThrough, w, h, GLASS_EDGE).dist;
  for (let p = 0; p < w * h; p++) {
    if (!ring[p]) continue;
    if (seeThrough[p]) { ring[p] = 0; continue; }
    const x = p % w;
    const y = (p - x) / w;
    let solid = false;
    for (let dy = -1; dy <= 1 && !solid; dy++) {
      for (let dx = -1; dx <= 1; dx++) {
        const xx = x + dx;
        const yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        const q = yy * w + xx;
        if (mask[q] && nearGlass[q] > GLASS_EDGE) { solid = true; break; }
      }
    }
    if (!solid) ring[p] = 0;
  }
  const band = depth && widthWorld > 0 ? contourBand(mask, depth, w, h, { widthWorld, fovDeg }) : new Uint8Array(w * h);
  // The reach of a line: the hull's on-screen width at the depth of the nearest hulled
  // silhouette pixel (RIM_SEARCH px without a depth map or a width).
  const kPx = (w / (2 * Math.tan((fovDeg * Math.PI) / 360))) * widthWorld;
  const reachOf = (q) => (depth && widthWorld > 0 && q >= 0 && Number.isFinite(depth[q]) && depth[q] > 0
    ? STRAY.reach * (kPx / depth[q]) + STRAY.slackPx
    : RIM_SEARCH);
  const near = nearestMask(hulled, w, h, 255);
  const inReach = (p) => near.from[p] >= 0 && near.dist[p] <= reachOf(near.from[p]);
  // Surfaces without a hull by design, within a line's reach of one with a hull: the line of
  // that part shows through them or beside them; a correct bake changes nothing else there.
  const excused = new Uint8Array(w * h);
  if (hulled !== mask) for (let p = 0; p < w * h; p++) if (mask[p] && !hulled[p] && inReach(p)) excused[p] = 1;
  let offCount = 0;
  let offChanged = 0;
  let maskCount = 0;
  let ringCount = 0;
  let ringDark = 0;
  let changed = 0;
  let touchesBorder = false;
  const open = new Uint8Array(w * h);
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    if (mask[p]) {
      maskCount++;
      const x = p % w;
      const y = (p - x) / w;
      if (x === 0 || y === 0 || x === w - 1 || y === h - 1) touchesBorder = true;
      const dd = Math.max(Math.abs(origA[i] - baked[i]), Math.abs(origA[i + 1] - baked[i + 1]), Math.abs(origA[i + 2] - baked[i + 2]));
      if (dd > CHANGE_DELTA) changed++;
      if (!band[p] && !excused[p]) {
        offCount++;
        if (dd > CHANGE_DELTA) offChanged++;
      }
    }
    if (ring[p]) {
      ringCount++;
      if (luma(baked, i) < DARK_LUMA) ringDark++;
      else open[p] = 1;
    }
  }
  const runs = componentSizes(open, w, h);
  const gaps = runs.filter((n) => n >= THRESHOLDS.gapRun).length;
  const longestGap = runs.length ? Math.max(...runs) : 0;
  const dist = nearestMask(mask, w, h, RIM_SEARCH).dist;
  let rimDark = 0;
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    if (mask[p] || luma(baked, i) >= DARK_LUMA) continue;
    if (dist[p] <= RIM_SEARCH) rimDark++;
  }
  // Dark where the original shows nothing (or glass), beyond the reach of a line of a surface
  // that has a hull.
  const stray = new Uint8Array(w * h);
  let strayDark = 0;
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    if (mask[p] || luma(baked, i) >= DARK_LUMA) continue;
    if (!inReach(p)) {
      stray[p] = 1;
      strayDark++;
    }
  }
  const coverage = ringCount ? ringDark / ringCount : 0;
  const interiorChangedRaw = maskCount ? changed / maskCount : 0;
  const interiorChanged = offCount ? offChanged / offCount : interiorChangedRaw;
  const diag = new Uint8Array(w * h * 4);
  for (let p = 0, i = 0; p < w * h; p++, i += 4) {
    let c = [baked[i] * 0.45 + 140 * 0.55, baked[i + 1] * 0.45 + 140 * 0.55, baked[i + 2] * 0.45 + 140 * 0.55];
    if (mask[p]) {
      const dd = Math.max(Math.abs(origA[i] - baked[i]), Math.abs(origA[i + 1] - baked[i + 1]), Math.abs(origA[i + 2] - baked[i + 2]));
      if (dd > CHANGE_DELTA) c = band[p] || excused[p] ? [60, 120, 255] : [255, 220, 0];
      else if (hulled !== mask && !hulled[p]) c = [baked[i] * 0.3 + 150, baked[i + 1] * 0.3 + 150, baked[i + 2] * 0.3 + 170];
      else c = [baked[i] * 0.6 + 40, baked[i + 1] * 0.6 + 40, baked[i + 2] * 0.6 + 40];
    } else if (ring[p]) {
      c = open[p] ? [255, 0, 0] : [0, 200, 0];
    } else if (stray[p]) {
      c = [255, 0, 255];
    } else if (luma(baked, i) < DARK_LUMA) {
      c = [0, 0, 0];
    }
    diag[i] = c[0];
    diag[i + 1] = c[1];
    diag[i + 2] = c[2];
    diag[i + 3] = 255;
  }
  const hulledPx = hulled === mask ? maskCount : hulled.reduce((a, b) => a + b, 0);
  const reasons = [];
  if (!maskCount) reasons.push('the original renders nothing');
  if (touchesBorder) reasons.push('silhouette touches the frame');
  if (coverage < THRESHOLDS.coverage) reasons.push(`coverage ${coverage.toFixed(3)} < ${THRESHOLDS.coverage}`);
  if (gaps > THRESHOLDS.gaps) reasons.push(`${gaps} gap(s), longest ${longestGap} px`);
  if (interiorChanged > THRESHOLDS.interiorChanged) reasons.push(`interior changed ${(interiorChanged * 100).toFixed(1)}% > ${THRESHOLDS.interiorChanged * 100}%`);
  const strayLimit = Math.max(STRAY.maxPx, STRAY.maxRingFrac * ringCount);
  if (strayDark > strayLimit) reasons.push(`${strayDark} dark px beyond the line's reach where the original shows nothing (> ${Math.round(strayLimit)})`);
  return {
    maskPx: maskCount,
    ringPx: ringCount,
    coverage,
    gaps,
    longestGap,
    interiorChanged,
    interiorChangedRaw,
    contourBandPx: band.reduce((a, b) => a + b, 0),
    rimPx: ringCount ? rimDark / ringCount : 0,
    strayDarkPx: strayDark,
    seeThroughPx: seeThrough.reduce((a, b) => a + b, 0),
    hulledPx,
    unhulledRingPx: unhulledRing,
    excusedPx: excused.reduce((a, b) => a + b, 0),
    pass: reasons.length === 0,
    reasons,
    diag,
  };
}
