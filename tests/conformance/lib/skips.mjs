// What gets no hull by design, read from the baked file: celhull records in its bake record
// which body primitives it gave no hull and why (`celhull inspect --json` shows it as each
// primitive's `no_hull`), and every hull primitive names the body primitive it outlines
// (`extras.celhull.body`). The suite does not re-derive celhull's rules; it only checks that
// each reason is true of the original file (a BLEND claim on a BLEND material, and so on), so
// that a bake cannot excuse itself from an outline it owes.
//
// The pixels of such primitives are then not asked to carry an outline (see detect.mjs): the
// suite renders the original once more without them (`withoutPrimitives`), and the silhouette
// of that render is what the ring and the line's reach are measured from.

/** Reasons that mean "no hull by design" (the others, e.g. `empty`, must be checked too). */
export const BY_DESIGN = {
  transparent: 'alphaMode BLEND (no hull unless --include-transparent)',
  glass: 'see-through glass (transmission, volume or diffuse transmission; no hull unless --include-transparent)',
  'vrm-outline': 'a VRM material with its own MToon outline, which VRM viewers draw (no hull unless --vrm-outline bake)',
  excluded: 'excluded by a rule of celhull.toml',
  mode: 'points or lines: no surface to outline',
  invisible: 'a MASK material that cuts every texel: nothing of it is visible',
  empty: 'no triangle to outline',
};

const GLASS = ['KHR_materials_transmission', 'KHR_materials_volume', 'KHR_materials_diffuse_transmission'];

/**
 * The skipped body primitives of a baked file from `celhull inspect --json`:
 * [{ mesh, primitive, why }], and how many hull primitives there are.
 */
export function skipsOf(inspect) {
  const skipped = [];
  let hulls = 0;
  for (const mesh of inspect.meshes || []) {
    (mesh.primitives || []).forEach((p, i) => {
      if (p.hull) hulls++;
      else if (p.no_hull) skipped.push({ mesh: mesh.index, primitive: i, why: p.no_hull });
    });
  }
  return { skipped, hulls };
}

/**
 * Whether a skip's reason is true of the original file's JSON. Returns null when it is, else
 * what is wrong. `excluded` is the set of material names and mesh names the suite's own config
 * excludes for this model (from `celhull bake --dry-run -v`).
 */
export function checkSkip(json, s, excluded = new Set()) {
  const mesh = (json.meshes || [])[s.mesh];
  const prim = mesh && (mesh.primitives || [])[s.primitive];
  if (!prim) return `mesh ${s.mesh} primitive ${s.primitive} is not in the original`;
  const mat = prim.material !== undefined ? (json.materials || [])[prim.material] : undefined;
  const matName = mat ? mat.name ?? `#${prim.material}` : 'the default material';
  const mode = prim.mode ?? 4;
  switch (s.why) {
    case 'transparent':
      return mat && mat.alphaMode === 'BLEND' ? null : `${matName} is not BLEND`;
    case 'glass':
      return mat && GLASS.some((k) => mat.extensions && mat.extensions[k]) ? null : `${matName} has no glass extension`;
    case 'vrm-outline': {
      const ext = json.extensions || {};
      const mtoon = mat && mat.extensions && mat.extensions.VRMC_materials_mtoon;
      const vrm0 = ext.VRM && (ext.VRM.materialProperties || []).find((p) => p.name === (mat && mat.name));
      const on = (mtoon && mtoon.outlineWidthMode && mtoon.outlineWidthMode !== 'none')
        || (vrm0 && vrm0.floatProperties && vrm0.floatProperties._OutlineWidthMode > 0);
      return on ? null : `${matName} has no MToon outline`;
    }
    case 'excluded':
      return (mat && excluded.has(`material:${mat.name}`)) || excluded.has(`mesh:${mesh.name}`) ? null : `neither ${matName} nor its mesh is excluded by the suite's config`;
    case 'mode':
      return mode <= 3 ? null : `mode ${mode} is a triangle mode`;
    case 'invisible':
      return mat && mat.alphaMode === 'MASK' ? null : `${matName} is not MASK`;
    case 'empty': {
      const acc = (i) => (json.accessors || [])[i];
      const count = prim.indices !== undefined ? acc(prim.indices)?.count : acc(prim.attributes?.POSITION)?.count;
      return prim.attributes?.POSITION === undefined || !(count >= 3) ? null : `it has ${count} vertices or indices`;
    }
    default:
      return `unknown reason ${JSON.stringify(s.why)}`;
  }
}

/**
 * A copy of a glTF JSON without the given primitives ([{ mesh, primitive }]): a mesh left with
 * none is detached from its nodes (with their skin and weights), and KHR_animation_pointer
 * channels follow the renumbered primitives (those of a removed one are dropped, and an
 * animation left with no channel goes). Everything else is untouched.
 */
export function withoutPrimitives(json, drop) {
  const out = JSON.parse(JSON.stringify(json));
  const gone = new Map(); // mesh -> Set(primitive)
  for (const d of drop) {
    if (!gone.has(d.mesh)) gone.set(d.mesh, new Set());
    gone.get(d.mesh).add(d.primitive);
  }
  const emptied = new Set();
  const renumber = new Map(); // mesh -> old primitive -> new primitive (or -1)
  for (const [m, set] of gone) {
    const mesh = out.meshes[m];
    const map = new Map();
    let k = 0;
    mesh.primitives.forEach((_, i) => map.set(i, set.has(i) ? -1 : k++));
    renumber.set(m, map);
    if (k === 0) emptied.add(m); // keep it whole but unreferenced (a mesh needs a primitive)
    else mesh.primitives = mesh.primitives.filter((_, i) => !set.has(i));
  }
  for (const n of out.nodes || []) {
    if (n.mesh !== undefined && emptied.has(n.mesh)) {
      delete n.mesh;
      delete n.skin;
      delete n.weights;
    }
  }
  if (out.animations) {
    for (const a of out.animations) {
      a.channels = (a.channels || []).filter((c) => {
        const ptr = c.target?.extensions?.KHR_animation_pointer;
        if (!ptr || typeof ptr.pointer !== 'string') return true;
        const hit = ptr.pointer.match(/^\/meshes\/(\d+)\/primitives\/(\d+)(\/.*)?$/);
        if (!hit) return true;
        const m = Number(hit[1]);
        const map = renumber.get(m);
        if (!map || emptied.has(m)) return true; // an emptied mesh keeps its primitives
        const p = map.get(Number(hit[2]));
        if (p === undefined || p < 0) return false;
        ptr.pointer = `/meshes/${m}/primitives/${p}${hit[3] || ''}`;
        return true;
      });
    }
    out.animations = out.animations.filter((a) => a.channels.length);
    if (!out.animations.length) delete out.animations;
  }
  return out;
}
