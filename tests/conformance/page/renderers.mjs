// In-browser side of the conformance suite: three real, unmodified third-party glTF renderers,
// each on its own canvas of one page, driven from Node through window.conformance.
//  - three.js GLTFLoader + WebGLRenderer (what three.js apps and model-viewer use)
//  - the Khronos glTF Sample Renderer (@khronosgroup/gltf-viewer)
//  - Babylon.js (the `babylonjs` and `babylonjs-loaders` bundles, loaded by index.html as the
//    global BABYLON, as a page that uses them from a CDN would)
// None is told about outlines: they render the files as any user's viewer would.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { RoomEnvironment } from 'three/addons/environments/RoomEnvironment.js';
import { GltfView } from 'gltf-viewer';
import { outlineInPixels } from './line-px.mjs';

const log = [];
const note = (m) => log.push(String(m));

let SIZE = 256;
const three = {};
const khr = {};

function toBase64(u8) {
  let s = '';
  const CH = 0x8000;
  for (let i = 0; i < u8.length; i += CH) s += String.fromCharCode.apply(null, u8.subarray(i, i + CH));
  return btoa(s);
}

/** Reads the default framebuffer of a WebGL2 context, top row first. */
function readCanvas(gl) {
  const w = gl.drawingBufferWidth;
  const h = gl.drawingBufferHeight;
  const buf = new Uint8Array(w * h * 4);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, buf);
  const out = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) out.set(buf.subarray((h - 1 - y) * w * 4, (h - y) * w * 4), y * w * 4);
  return { width: w, height: h, rgba: toBase64(out) };
}

function makeCanvas() {
  const c = document.createElement('canvas');
  c.width = SIZE;
  c.height = SIZE;
  c.style.width = `${SIZE}px`;
  c.style.height = `${SIZE}px`;
  document.body.appendChild(c);
  return c;
}

/** A camera placed as the suite asks: { position, target, fov (deg), near, far }. */
function threeCamera(cam) {
  const c = new THREE.PerspectiveCamera(cam.fov, 1, cam.near, cam.far);
  c.position.fromArray(cam.position);
  c.up.set(0, 1, 0);
  c.lookAt(new THREE.Vector3().fromArray(cam.target));
  c.updateMatrixWorld(true);
  c.updateProjectionMatrix();
  return c;
}

// ---------------------------------------------------------------- three.js
async function initThree() {
  const canvas = makeCanvas();
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true, alpha: false });
  renderer.setPixelRatio(1);
  renderer.setSize(SIZE, SIZE, false);
  const pmrem = new THREE.PMREMGenerator(renderer);
  const env = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
  Object.assign(three, { canvas, renderer, env, loader: new GLTFLoader() });
}

function threeScene(root, bg) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color().setRGB(bg[0] / 255, bg[1] / 255, bg[2] / 255, THREE.SRGBColorSpace);
  scene.environment = three.env;
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 1.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.0);
  sun.position.set(0.5, 1, 0.8);
  scene.add(sun);
  scene.add(root);
  return scene;
}

/** Loads the default scene; nodes named in hide are taken out (with their children). */
async function loadThree(url, hide = []) {
  const gltf = await three.loader.loadAsync(url);
  const root = gltf.scene || gltf.scenes[0];
  if (hide.length) {
    const gone = [];
    root.traverse((o) => { if (o !== root && hide.includes(o.name)) gone.push(o); });
    for (const o of gone) o.removeFromParent();
  }
  root.updateMatrixWorld(true);
  return root;
}

/** Bounding box of the file's default scene in three.js, with skinning and morphs applied. */
async function frame(url, hide) {
  const root = await loadThree(url, hide);
  const box = new THREE.Box3().setFromObject(root, true);
  if (box.isEmpty()) throw new Error('empty bounding box (nothing renderable in the default scene)');
  return { min: box.min.toArray(), max: box.max.toArray() };
}

/**
 * Distance from the camera plane (view-space depth, scene units) of every pixel, Infinity where
 * nothing is drawn, top row first; rendered by three.js with each mesh's own culling side, alpha
 * test, skinning and morphs (MeshDepthMaterial), into a float target. See-through surfaces
 * (alphaMode BLEND, and glass: KHR_materials_transmission) are left out: they hide nothing, so
 * the depth is that of what is seen through them (a goggle's lens does not hide the inner
 * contours behind it, nor a window pane the frame's inner edge).
 */
function renderDepth(root, c, cam) {
  if (!three.depthTarget) {
    three.depthTarget = new THREE.WebGLRenderTarget(SIZE, SIZE, { type: THREE.FloatType, format: THREE.RGBAFormat });
  }
  const saved = new Map();
  const hidden = [];
  root.traverse((o) => {
    if (!o.isMesh) return;
    if (o.visible && [].concat(o.material).every((m) => m.transparent || m.transmission > 0)) {
      o.visible = false;
      hidden.push(o);
      return;
    }
    saved.set(o, o.material);
    const mats = [].concat(o.material).map((m) => new THREE.MeshDepthMaterial({
      depthPacking: THREE.BasicDepthPacking,
      side: m.side,
      map: m.alphaTest > 0 ? m.map : null,
      alphaMap: m.alphaTest > 0 ? m.alphaMap : null,
      alphaTest: m.alphaTest,
    }));
    o.material = Array.isArray(o.material) ? mats : mats[0];
  });
  const scene = new THREE.Scene();
  scene.background = null;
  scene.add(root);
  const r = three.renderer;
  r.setRenderTarget(three.depthTarget);
  r.setClearColor(0x000000, 0);
  r.clear();
  r.render(scene, c);
  const buf = new Float32Array(SIZE * SIZE * 4);
  r.readRenderTargetPixels(three.depthTarget, 0, 0, SIZE, SIZE, buf);
  r.setRenderTarget(null);
  for (const [o, m] of saved) {
    for (const d of [].concat(o.material)) d.dispose();
    o.material = m;
  }
  for (const o of hidden) o.visible = true;
  const n = cam.near;
  const f = cam.far;
  const out = new Float32Array(SIZE * SIZE);
  for (let y = 0; y < SIZE; y++) {
    for (let x = 0; x < SIZE; x++) {
      const i = ((SIZE - 1 - y) * SIZE + x) * 4;
      if (buf[i + 3] === 0) { out[y * SIZE + x] = Infinity; continue; }
      const z = 2 * (1 - buf[i]) - 1; // NDC depth
      out[y * SIZE + x] = (2 * n * f) / (f + n - z * (f - n));
    }
  }
  return toBase64(new Uint8Array(out.buffer));
}

/**
 * Renders url from each camera, once on each of the given backgrounds (and a depth map if
 * asked); with `linePx`, its celhull outlines redrawn that many pixels wide from their
 * `_OUTLINE_OFFSET` by the README's snippet (page/line-px.mjs).
 */
async function renderThree(url, cameras, backgrounds, withDepth, hide, linePx = 0) {
  const root = await loadThree(url, hide);
  if (linePx > 0) outlineInPixels(root, three.renderer, linePx);
  const out = [];
  for (const cam of cameras) {
    const c = threeCamera(cam);
    const per = [];
    for (const bg of backgrounds) {
      const scene = threeScene(root, bg);
      three.renderer.render(scene, c);
      per.push(readCanvas(three.renderer.getContext()));
    }
    if (withDepth) per.depth = renderDepth(root, c, cam);
    out.push(withDepth ? { images: per, depth: per.depth } : per);
  }
  // free GPU memory of this model
  root.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) for (const m of [].concat(o.material)) {
      for (const v of Object.values(m)) if (v && v.isTexture) v.dispose();
      m.dispose();
    }
  });
  return out;
}

// ---------------------------------------------------------------- Khronos glTF Sample Renderer
/** A small equirectangular Radiance HDR sky: bright above, dimmer below (flat RGBE scanlines). */
function skyHdr(w = 64, h = 32) {
  const header = `#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y ${h} +X ${w}\n`;
  const head = new TextEncoder().encode(header);
  const data = new Uint8Array(head.length + w * h * 4);
  data.set(head, 0);
  let p = head.length;
  for (let y = 0; y < h; y++) {
    const t = 1 - y / (h - 1); // 1 at the zenith, 0 at the nadir
    const v = 0.55 + 0.9 * t;
    const rgb = [v, v, v * 1.02];
    const m = Math.max(...rgb);
    const e = Math.ceil(Math.log2(m)) + (m === 2 ** Math.ceil(Math.log2(m)) ? 1 : 0);
    const scale = 256 / 2 ** e;
    for (let x = 0; x < w; x++) {
      data[p++] = Math.min(255, Math.floor(rgb[0] * scale));
      data[p++] = Math.min(255, Math.floor(rgb[1] * scale));
      data[p++] = Math.min(255, Math.floor(rgb[2] * scale));
      data[p++] = e + 128;
    }
  }
  return data.buffer;
}

async function initKhronos(opts) {
  const canvas = makeCanvas();
  const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: true, alpha: false });
  if (!gl) throw new Error('no WebGL2 context for the Khronos renderer');
  const view = new GltfView(gl);
  // No Draco in any model here; a stub keeps the renderer from looking for a global decoder.
  const dracoStub = (t) => setTimeout(() => t.onModuleLoaded({}), 0);
  const loader = view.createResourceLoader(dracoStub, undefined, opts.khronosLibPath);
  const state = view.createState();
  const t0 = performance.now();
  state.environment = await loader.loadEnvironment(skyHdr(), { lut_sheen_E_file: opts.sheenLut });
  note(`khronos: environment ready in ${Math.round(performance.now() - t0)} ms`);
  const rp = state.renderingParameters;
  rp.renderEnvironmentMap = false;
  rp.useIBL = true;
  rp.usePunctual = true;
  rp.toneMap = 'Khronos PBR Neutral';
  rp.morphing = true;
  rp.skinning = true;
  Object.assign(khr, { canvas, gl, view, loader, state });
}

async function renderKhronos(url, cameras, backgrounds, hide = []) {
  const { state, view, loader, gl } = khr;
  state.gltf = await loader.loadGltf(url);
  if (hide.length) {
    // the same nodes three.js takes out, with their subtrees
    const nodes = state.gltf.nodes;
    const drop = (i) => { nodes[i].mesh = undefined; for (const c of nodes[i].children || []) drop(c); };
    nodes.forEach((n, i) => { if (hide.includes(n.name)) drop(i); });
  }
  state.sceneIndex = state.gltf.scene ?? 0;
  state.cameraIndex = undefined;
  state.animationIndices = [];
  const out = [];
  for (const cam of cameras) {
    const c = threeCamera(cam);
    state.userCamera.transform = new Float32Array(c.matrixWorld.elements);
    state.userCamera.perspective.yfov = (cam.fov * Math.PI) / 180;
    state.userCamera.perspective.znear = cam.near;
    state.userCamera.perspective.zfar = cam.far;
    const per = [];
    for (const bg of backgrounds) {
      // The renderer hands clearColor straight to gl.clearColor, so it takes 0..1 floats.
      state.renderingParameters.clearColor = [bg[0] / 255, bg[1] / 255, bg[2] / 255, 1];
      view.renderFrame(state, SIZE, SIZE);
      per.push(readCanvas(gl));
    }
    out.push(per);
  }
  return out;
}

// ---------------------------------------------------------------- Babylon.js
/* global BABYLON */
const bjs = {};

async function initBabylon() {
  const canvas = makeCanvas();
  const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: true, alpha: false, stencil: true });
  if (!gl) throw new Error('no WebGL2 context for Babylon.js');
  const engine = new BABYLON.Engine(gl, false, { preserveDrawingBuffer: true, doNotHandleContextLost: true, audioEngine: false }, false);
  engine.setHardwareScalingLevel(1);
  // A scene of its own for the environment light, shared by every model's scene: the same small
  // sky as the Khronos renderer's, prefiltered once.
  const hdr = URL.createObjectURL(new Blob([skyHdr()]));
  const t0 = performance.now();
  const holder = new BABYLON.Scene(engine);
  const env = await new Promise((resolve, reject) => {
    const tex = new BABYLON.HDRCubeTexture(hdr, holder, 32, false, true, false, true, () => resolve(tex), (m, e) => reject(new Error(`Babylon.js environment: ${m || e}`)));
  });
  note(`babylon: environment ready in ${Math.round(performance.now() - t0)} ms`);
  Object.assign(bjs, { canvas, gl, engine, env, holder });
}

/**
 * A glTF position as Babylon sees it: its glTF loader keeps Babylon's default left-handed system
 * and puts the file under a root node turned 180 degrees about Y and mirrored in Z, which maps
 * glTF (x, y, z) to (-x, y, z).
 */
const toBabylon = (v) => new BABYLON.Vector3(-v[0], v[1], v[2]);

async function loadBabylon(url, hide) {
  const { engine } = bjs;
  const scene = new BABYLON.Scene(engine);
  scene.environmentTexture = bjs.env;
  scene.environmentIntensity = 0.7;
  const hemi = new BABYLON.HemisphericLight('hemi', new BABYLON.Vector3(0, 1, 0), scene);
  hemi.intensity = 0.5;
  hemi.groundColor = new BABYLON.Color3(0.54, 0.54, 0.54);
  const sun = new BABYLON.DirectionalLight('sun', new BABYLON.Vector3(-0.5, -1, 0.8), scene);
  sun.intensity = 1.0;
  const container = await BABYLON.LoadAssetContainerAsync(url, scene, {
    pluginExtension: url.toLowerCase().includes('.gltf') ? '.gltf' : '.glb',
    // the rest pose, as in the other viewers: no animation plays
    pluginOptions: { gltf: { animationStartMode: 0 } },
  });
  container.addAllToScene();
  // Babylon's glass (KHR_materials_transmission) sorts each new mesh into opaque or see-through
  // on a later tick (Tools.SetImmediate): let those run before anything is drawn, or a glass
  // mesh drawn first gets no refraction of the opaque scene (a grey cup, in some CI runs).
  await new Promise((r) => setTimeout(r, 0));
  await new Promise((r) => setTimeout(r, 0));
  for (const g of scene.animationGroups) g.stop();
  if (hide.length) {
    for (const n of scene.getNodes().filter((x) => hide.includes(x.name))) n.dispose(false, false);
  }
  const cam = new BABYLON.FreeCamera('cam', new BABYLON.Vector3(0, 0, -1), scene);
  cam.fovMode = BABYLON.Camera.FOVMODE_VERTICAL_FIXED;
  scene.activeCamera = cam;
  await scene.whenReadyAsync();
  // Then one frame (the opaque scene's render target is filled and glass's shader variant
  // that reads it requested, compiled in parallel, slowly on SwiftShader), and a wait for every
  // material again, render targets included.
  scene.render();
  await new Promise((r) => setTimeout(r, 0));
  await scene.whenReadyAsync(true);
  return { scene, cam };
}

async function renderBabylon(url, cameras, backgrounds, hide = []) {
  const { engine, gl } = bjs;
  engine.setSize(SIZE, SIZE);
  const { scene, cam } = await loadBabylon(url, hide);
  try {
    return cameras.map((c) => {
      cam.position = toBabylon(c.position);
      cam.setTarget(toBabylon(c.target));
      cam.fov = (c.fov * Math.PI) / 180;
      cam.minZ = c.near;
      cam.maxZ = c.far;
      return backgrounds.map((bg) => {
        scene.clearColor = new BABYLON.Color4(bg[0] / 255, bg[1] / 255, bg[2] / 255, 1);
        // Twice: glass (KHR_materials_transmission) refracts a render target of the opaque
        // scene that Babylon fills during a frame; the first frame after a camera move can
        // refract what the target held before (glass-cup's cup came out grey in one CI run).
        scene.render();
        scene.render();
        return readCanvas(gl);
      });
    });
  } finally {
    scene.dispose();
  }
}

window.conformance = {
  async init(opts) {
    SIZE = opts.size;
    await initThree();
    await initKhronos(opts);
    // (waits for the Khronos renderer's light prefiltering, still running on SwiftShader)
    const t = performance.now();
    await initBabylon();
    note(`babylon: ready in ${Math.round(performance.now() - t)} ms`);
    return { log, three: THREE.REVISION, babylon: BABYLON.Engine.Version };
  },
  frame,
  /** Renders at size x size px from now on (a model's own render size; see model-options.json). */
  setSize(size) {
    if (size === SIZE) return SIZE;
    SIZE = size;
    for (const c of [three.canvas, khr.canvas, bjs.canvas]) {
      if (!c) continue;
      c.width = SIZE;
      c.height = SIZE;
      c.style.width = `${SIZE}px`;
      c.style.height = `${SIZE}px`;
    }
    three.renderer.setSize(SIZE, SIZE, false);
    if (three.depthTarget) {
      three.depthTarget.dispose();
      three.depthTarget = null;
    }
    return SIZE;
  },
  depthAndRender: (url, cameras, backgrounds, hide) => renderThree(url, cameras, backgrounds, true, hide),
  /** three.js with the README's snippet: the outline `px` pixels wide at every distance. */
  renderLinePx: (url, cameras, backgrounds, px) => renderThree(url, cameras, backgrounds, false, [], px),
  render(viewer, url, cameras, backgrounds, hide) {
    if (viewer === 'three') return renderThree(url, cameras, backgrounds, false, hide);
    if (viewer === 'khronos') return renderKhronos(url, cameras, backgrounds, hide);
    if (viewer === 'babylon') return renderBabylon(url, cameras, backgrounds, hide);
    throw new Error(`unknown viewer ${viewer}`);
  },
  log: () => log.splice(0),
};
window.conformanceReady = true;
