// Minimal GLB reading and writing, enough for the negative/positive controls the suite builds
// itself and for looking at the materials of the models it renders. No dependencies.
import { readFileSync } from 'node:fs';
import path from 'node:path';

const GLB_MAGIC = 0x46546c67; // 'glTF'
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;

/** Reads the JSON of a .gltf or .glb file (binary chunk is returned too for .glb). */
export function readGltf(file) {
  const bytes = readFileSync(file);
  if (bytes.length >= 12 && bytes.readUInt32LE(0) === GLB_MAGIC) {
    const jsonLen = bytes.readUInt32LE(12);
    if (bytes.readUInt32LE(16) !== CHUNK_JSON) throw new Error(`${file}: first GLB chunk is not JSON`);
    const json = JSON.parse(bytes.subarray(20, 20 + jsonLen).toString('utf8'));
    let bin = null;
    const off = 20 + jsonLen;
    if (off + 8 <= bytes.length && bytes.readUInt32LE(off + 4) === CHUNK_BIN) {
      bin = bytes.subarray(off + 8, off + 8 + bytes.readUInt32LE(off));
    }
    return { json, bin, dir: path.dirname(file) };
  }
  return { json: JSON.parse(bytes.toString('utf8')), bin: null, dir: path.dirname(file) };
}

/** Writes a GLB from a glTF JSON object and one binary buffer (buffer 0). */
export function encodeGlb(json, bin) {
  const pad = (buf, byte) => {
    const n = (4 - (buf.length % 4)) % 4;
    return n ? Buffer.concat([buf, Buffer.alloc(n, byte)]) : buf;
  };
  const jsonBuf = pad(Buffer.from(JSON.stringify(json), 'utf8'), 0x20);
  const binBuf = bin ? pad(Buffer.from(bin), 0) : null;
  const total = 12 + 8 + jsonBuf.length + (binBuf ? 8 + binBuf.length : 0);
  const header = Buffer.alloc(12);
  header.writeUInt32LE(GLB_MAGIC, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(total, 8);
  const jh = Buffer.alloc(8);
  jh.writeUInt32LE(jsonBuf.length, 0);
  jh.writeUInt32LE(CHUNK_JSON, 4);
  const parts = [header, jh, jsonBuf];
  if (binBuf) {
    const bh = Buffer.alloc(8);
    bh.writeUInt32LE(binBuf.length, 0);
    bh.writeUInt32LE(CHUNK_BIN, 4);
    parts.push(bh, binBuf);
  }
  return Buffer.concat(parts);
}

/**
 * Builds a glTF document from meshes given as plain arrays.
 * meshes: [{ name, primitives: [{ positions: Float32Array, normals?: Float32Array,
 *            indices: Uint16Array|Uint32Array, material: index }] }]
 * materials: glTF material objects. One node per mesh, one scene.
 */
export function buildGlb({ meshes, materials, extensionsUsed = [], nodeExtra = {} }) {
  const chunks = [];
  let byteLength = 0;
  const bufferViews = [];
  const accessors = [];
  const addView = (typed, target) => {
    const buf = Buffer.from(typed.buffer, typed.byteOffset, typed.byteLength);
    const pad = (4 - (byteLength % 4)) % 4;
    if (pad) { chunks.push(Buffer.alloc(pad)); byteLength += pad; }
    bufferViews.push({ buffer: 0, byteOffset: byteLength, byteLength: buf.length, target });
    chunks.push(buf);
    byteLength += buf.length;
    return bufferViews.length - 1;
  };
  const addVec3 = (arr) => {
    const min = [Infinity, Infinity, Infinity];
    const max = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < arr.length; i += 3) {
      for (let k = 0; k < 3; k++) {
        min[k] = Math.min(min[k], arr[i + k]);
        max[k] = Math.max(max[k], arr[i + k]);
      }
    }
    const bv = addView(arr, 34962);
    accessors.push({ bufferView: bv, componentType: 5126, count: arr.length / 3, type: 'VEC3', min, max });
    return accessors.length - 1;
  };
  const addIndices = (arr) => {
    const bv = addView(arr, 34963);
    accessors.push({ bufferView: bv, componentType: arr instanceof Uint32Array ? 5125 : 5123, count: arr.length, type: 'SCALAR' });
    return accessors.length - 1;
  };
  const jsonMeshes = meshes.map((m) => ({
    name: m.name,
    primitives: m.primitives.map((p) => {
      const attributes = { POSITION: addVec3(p.positions) };
      if (p.normals) attributes.NORMAL = addVec3(p.normals);
      const prim = { attributes, indices: addIndices(p.indices), material: p.material, mode: 4 };
      if (p.extras) prim.extras = p.extras;
      return prim;
    }),
  }));
  const json = {
    asset: { version: '2.0', generator: 'celhull conformance controls' },
    scene: 0,
    scenes: [{ nodes: meshes.map((_, i) => i) }],
    nodes: meshes.map((m, i) => ({ name: m.name, mesh: i, ...nodeExtra })),
    meshes: jsonMeshes,
    materials,
    accessors,
    bufferViews,
    buffers: [{ byteLength }],
  };
  if (extensionsUsed.length) json.extensionsUsed = extensionsUsed;
  return encodeGlb(json, Buffer.concat(chunks));
}
