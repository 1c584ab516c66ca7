// Control models the suite builds itself, independent of celhull: a hard-edged cube and a smooth
// torus with a correct inverted hull (positive controls, which must pass), and three broken hulls on
// the cube (negative controls, which every viewer must show as failures).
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
  extras: { celhull: { outline: true } },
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
 * weld: true welds vertices by exact position and offsets along the area-weighted average of the
 *       face normals around each welded vertex (what celhull does); false offsets every vertex along
 *       its own split NORMAL (the classic crack bug).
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
    for (let t = 0; t < I.length; t += 3) {
      const [a, b, c] = [I[t], I[t + 1], I[t + 2]];
      const e1 = [0, 1, 2].map((k) => P[3 * b + k] - P[3 * a + k]);
      const e2 = [0, 1, 2].map((k) => P[3 * c + k] - P[3 * a + k]);
      const cr = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      for (const v of [a, b, c]) for (let k = 0; k < 3; k++) acc[3 * remap[v] + k] += cr[k];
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
    meshes: [{ name, primitives: [{ ...body, material: 0 }, { positions: h.positions, indices: h.indices, material: 1, extras: { celhull: { hull: true } } }] }],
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
  const wc = diagonal(cube.positions) * widthFrac;
  const wt = diagonal(torus.positions) * widthFrac;
  const defs = [
    { name: 'control+cube', kind: 'positive', bug: null, body: cube, hull: hull(cube, wc), doubleSided: false },
    { name: 'control+torus', kind: 'positive', bug: null, body: torus, hull: hull(torus, wt), doubleSided: false },
    { name: 'control-winding', kind: 'negative', bug: 'hull winding not reversed', body: cube, hull: hull(cube, wc, { reverse: false }), doubleSided: false },
    { name: 'control-doublesided', kind: 'negative', bug: 'outline material doubleSided: true', body: cube, hull: hull(cube, wc), doubleSided: true },
    { name: 'control-splitnormals', kind: 'negative', bug: 'hull offset along split (unwelded) normals', body: cube, hull: hull(cube, wc, { weld: false }), doubleSided: false },
  ];
  const written = new Map();
  return defs.map((d) => {
    const bodyName = d.body === cube ? 'cube' : 'torus';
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
