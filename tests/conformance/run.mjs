#!/usr/bin/env node
// celhull real-viewer conformance suite.
//
//   node tests/conformance/run.mjs [--celhull PATH] [--out DIR] [--models DIR ...] [--only SUBSTR[,SUBSTR...]]
//                                  [--viewers three,khronos,babylon,blender] [--size PX] [--width-frac F]
//
// For every model in assets/ and $CELHULL_MODELS it bakes an outline with celhull, renders the
// original and the baked file from the same cameras in real third-party viewers (three.js,
// the Khronos glTF Sample Renderer, Babylon.js, and when Blender is installed Blender Eevee on
// a plain import and Solid, Eevee and Cycles with the celhull add-on) and checks the outline
// with the detector in lib/detect.mjs. Control models built by the suite itself (a correct
// hull, and three classic hull bugs) check that the detector can tell them apart.
// Exits 0 only when every model passes (or is an explained exclusion), every positive control passes
// and every negative control is rejected in every viewer.
//
// Only Node built-ins are imported up front: the runner first installs what it needs.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readdirSync, statSync, writeFileSync, readFileSync, rmSync, symlinkSync } from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { fileURLToPath, pathToFileURL } from 'node:url';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
// The bake options of the models that need their own (celhull's config rules, by file).
const CONFIG = path.join(HERE, 'celhull.toml');
const T0 = Date.now();
const elapsed = () => `${((Date.now() - T0) / 1000).toFixed(1)}s`;
const say = (...a) => console.log(`[conformance ${elapsed()}]`, ...a);
const loud = (msg) => {
  const bar = '!'.repeat(78);
  console.error(`\n${bar}\n!! ${msg}\n${bar}\n`);
};
const IN_CI = !!process.env.CI && process.env.CI !== '0' && process.env.CI !== 'false';

// ------------------------------------------------------------------ options
function parseArgs(argv) {
  const o = {
    celhull: path.join(REPO, 'target', 'release', 'celhull'),
    out: path.join(REPO, 'target', 'conformance'),
    models: null,
    only: null,
    viewers: null,
    size: 256,
    widthFrac: 0.015,
    install: true,
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) usage(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--celhull') o.celhull = path.resolve(val());
    else if (a === '--out') o.out = path.resolve(val());
    else if (a === '--models') {
      o.models = o.models || [];
      while (i + 1 < argv.length && !argv[i + 1].startsWith('--')) o.models.push(path.resolve(argv[++i]));
      if (!o.models.length) usage('--models needs at least one folder');
    } else if (a === '--only') o.only = val();
    else if (a === '--viewers') o.viewers = val().split(',').filter(Boolean);
    else if (a === '--size') o.size = parseInt(val(), 10);
    else if (a === '--width-frac') o.widthFrac = parseFloat(val());
    else if (a === '--no-install') o.install = false;
    else if (a === '-h' || a === '--help') usage(null);
    else usage(`unknown argument ${a}`);
  }
  if (!(o.size >= 64 && o.size <= 2048)) usage('--size must be 64..2048');
  if (!(o.widthFrac > 0 && o.widthFrac < 0.2)) usage('--width-frac must be in (0, 0.2)');
  return o;
}

function usage(err) {
  const text = `usage: node tests/conformance/run.mjs [--celhull PATH] [--out DIR] [--models DIR ...]
       [--only SUBSTR[,SUBSTR...]] [--viewers three,khronos,babylon,blender] [--size PX] [--width-frac F] [--no-install]
  --viewers: any of three, khronos, babylon, blender (all of Blender's: blender-plain,
             blender-solid, blender-eevee, blender-cycles), or one of Blender's
  defaults: --celhull ${path.join(REPO, 'target/release/celhull')}
            --out ${path.join(REPO, 'target/conformance')}
            --models ${path.join(REPO, 'assets')} and $CELHULL_MODELS (else ../shared/models)
            --size 256 --width-frac 0.015 (a rim of about 2-3 px)`;
  if (err) {
    console.error(`error: ${err}\n${text}`);
    process.exit(2);
  }
  console.log(text);
  process.exit(0);
}

// ------------------------------------------------------------------ installs
function sh(cmd, args, opts = {}) {
  const r = spawnSync(cmd, args, { stdio: 'inherit', ...opts });
  if (r.error) throw r.error;
  return r.status;
}

function ensureInstalled(opts) {
  const chromium = process.env.CELHULL_CHROMIUM || '/usr/bin/chromium';
  if (!existsSync(chromium)) {
    if (!opts.install) throw new Error(`${chromium} is missing (and --no-install was given)`);
    say(`${chromium} missing: installing the Debian package chromium`);
    const sudo = process.getuid && process.getuid() !== 0 ? ['sudo'] : [];
    const env = { ...process.env, DEBIAN_FRONTEND: 'noninteractive' };
    const run = (args) => sh(sudo[0] || args[0], sudo.length ? args : args.slice(1), { env });
    if (run(['apt-get', 'update']) !== 0 || run(['apt-get', 'install', '-y', 'chromium']) !== 0) {
      throw new Error('apt-get install -y chromium failed');
    }
  }
  const marker = path.join(HERE, 'node_modules', '.package-lock.json');
  const lockMtime = statSync(path.join(HERE, 'package-lock.json')).mtimeMs;
  if (!existsSync(marker) || statSync(marker).mtimeMs < lockMtime - 1000) {
    if (!opts.install) throw new Error('tests/conformance/node_modules is missing (and --no-install was given)');
    say('installing the pinned npm packages (npm ci) in tests/conformance');
    // playwright-core never downloads a browser; the variable makes sure nothing else tries to.
    const env = { ...process.env, PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD: '1', npm_config_fund: 'false', npm_config_audit: 'false' };
    if (sh('npm', ['ci', '--no-audit', '--no-fund'], { cwd: HERE, env }) !== 0) throw new Error('npm ci failed in tests/conformance');
  }
}

// ------------------------------------------------------------------ models
function modelFolders(opts) {
  if (opts.models) return { folders: opts.models.map((d) => ({ dir: d, label: path.basename(d) })), corpusMissing: false };
  const folders = [{ dir: path.join(REPO, 'assets'), label: 'assets' }];
  let corpus = process.env.CELHULL_MODELS;
  let corpusMissing = false;
  // Under CI the corpus must be named: a run that quietly tests fewer models must not pass.
  if (!corpus && !IN_CI) {
    const fallback = path.resolve(REPO, '..', 'shared', 'models');
    if (existsSync(fallback)) {
      say(`CELHULL_MODELS is not set; using ${fallback}`);
      corpus = fallback;
    }
  }
  if (!corpus || !existsSync(corpus) || !statSync(corpus).isDirectory()) {
    corpusMissing = true;
    loud(`THE SHARED MODEL CORPUS IS MISSING (CELHULL_MODELS=${process.env.CELHULL_MODELS ?? '<unset>'}${process.env.CELHULL_MODELS && !existsSync(process.env.CELHULL_MODELS) ? ': no such folder' : ''}).\n!! Only assets/ and the suite's own controls are tested.${IN_CI ? '\n!! CI is set: this run fails (set CELHULL_MODELS to the corpus folder; under CI it is not guessed).' : ''}`);
  } else folders.push({ dir: path.resolve(corpus), label: 'corpus' });
  return { folders, corpusMissing };
}

function findModels(folder) {
  const out = [];
  if (!existsSync(folder.dir)) return out;
  const walk = (d, depth) => {
    for (const e of readdirSync(d, { withFileTypes: true }).sort((a, b) => a.name.localeCompare(b.name))) {
      const p = path.join(d, e.name);
      if (e.isDirectory() && depth < 3 && e.name !== 'node_modules' && !e.name.startsWith('.')) walk(p, depth + 1);
      else if (e.isFile() && /\.(gltf|glb|vrm|obj)$/i.test(e.name) && !/\.(outlined|baked)\.(gltf|glb|vrm)$/i.test(e.name)) out.push(p);
    }
  };
  walk(folder.dir, 0);
  // name: the model's folder inside the corpus (its file name when a folder holds several)
  return out.map((file) => {
    const rel = path.relative(folder.dir, file);
    const dir = path.dirname(rel);
    const siblings = out.filter((f) => path.dirname(path.relative(folder.dir, f)) === dir).length;
    const base = dir === '.' || siblings > 1 ? path.join(dir === '.' ? '' : dir, path.basename(file).replace(/\.[^.]+$/, '')) : dir;
    return { name: `${folder.label === 'corpus' ? '' : `${folder.label}/`}${base}`.replace(/\\/g, '/'), file, kind: 'model' };
  });
}

// ------------------------------------------------------------------ celhull
function celhullRun(bin, args) {
  const r = spawnSync(bin, args, { encoding: 'utf8', timeout: 120000 });
  if (r.error) return { ok: false, msg: r.error.message };
  const msg = `${r.stdout || ''}${r.stderr || ''}`.trim();
  return { ok: r.status === 0, status: r.status, msg };
}

/** Makes the relative URIs of a written glTF/GLB resolvable from its folder (links to the input's). */
function linkResources(gltfFile, sourceDir, readGltf) {
  const { json } = readGltf(gltfFile);
  const dir = path.dirname(gltfFile);
  for (const item of [...(json.buffers || []), ...(json.images || [])]) {
    const uri = item.uri;
    if (!uri || uri.startsWith('data:') || /^[a-z]+:\/\//i.test(uri)) continue;
    const rel = decodeURIComponent(uri);
    const target = path.join(dir, rel);
    const src = path.join(sourceDir, rel);
    if (existsSync(target) || !existsSync(src)) continue;
    mkdirSync(path.dirname(target), { recursive: true });
    symlinkSync(src, target);
  }
}

// ------------------------------------------------------------------ cameras
const VIEWS = [
  { name: 'front-right', az: 35, el: 20 },
  { name: 'back-left-high', az: -140, el: 35 },
];
const FOV = 30;
/** The viewers that run in the browser page (page/renderers.mjs). */
const WEB_VIEWERS = ['three', 'khronos', 'babylon'];

function cameras(box, views = VIEWS) {
  const c = [0, 1, 2].map((k) => (box.min[k] + box.max[k]) / 2);
  const r = Math.max(1e-6, Math.hypot(...[0, 1, 2].map((k) => box.max[k] - box.min[k])) / 2);
  const dist = (r * 1.06) / Math.sin(((FOV / 2) * Math.PI) / 180);
  return views.map((v) => {
    const az = (v.az * Math.PI) / 180;
    const el = (v.el * Math.PI) / 180;
    const dir = [Math.sin(az) * Math.cos(el), Math.sin(el), Math.cos(az) * Math.cos(el)];
    return {
      name: v.name,
      why: v.why,
      position: c.map((x, k) => x + dir[k] * dist),
      target: c,
      fov: FOV,
      near: Math.max(dist - r * 1.6, dist * 0.02),
      far: dist + r * 1.6,
    };
  });
}

// ------------------------------------------------------------------ main
// set in main, after the installs (lib/skips.mjs, lib/glb.mjs)
let writeWithout = null;
let byDesign = {};
const BG_A = [232, 200, 232]; // light pink: the render the detector reads
const BG_B = [176, 226, 188]; // light green: only to find the silhouette exactly

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  ensureInstalled(opts);
  const { readGltf, encodeGlb } = await import('./lib/glb.mjs');
  const { skipsOf, checkSkip, withoutPrimitives, BY_DESIGN } = await import('./lib/skips.mjs');
  writeWithout = (file, drop, out, read) => {
    const { json, bin } = read(file);
    const cut = withoutPrimitives(json, drop);
    if (out.endsWith('.gltf')) {
      writeFileSync(out, JSON.stringify(cut));
      linkResources(out, path.dirname(file), read);
    } else writeFileSync(out, encodeGlb(cut, bin));
    return out;
  };
  byDesign = BY_DESIGN;
  const { writeControls } = await import('./lib/controls.mjs');
  const { detect, THRESHOLDS } = await import('./lib/detect.mjs');
  const { pngBuffer, readPng, sheetHtml } = await import('./lib/sheet.mjs');
  const { startServer } = await import('./lib/server.mjs');
  const { launchBrowser } = await import('./lib/browser.mjs');
  const blender = await import('./lib/blender.mjs');
  const exclusions = JSON.parse(readFileSync(path.join(HERE, 'exclusions.json'), 'utf8')).entries;
  const modelOptions = loadModelOptions(path.join(HERE, 'model-options.json'));
  const framing = JSON.parse(readFileSync(path.join(HERE, 'framing.json'), 'utf8'));

  const failures = [];
  const notes = [];
  const timing = {};
  rmSync(opts.out, { recursive: true, force: true });
  const work = path.join(opts.out, 'work');
  const sheets = path.join(opts.out, 'sheets');
  mkdirSync(work, { recursive: true });
  mkdirSync(sheets, { recursive: true });

  // viewers: `blender` stands for all of Blender's (a plain import in Eevee, and the add-on in
  // Solid, Eevee and Cycles); each can also be named on its own
  const blenderNames = blender.CONFIGS.map((c) => c.name);
  const known = [...WEB_VIEWERS, 'blender', ...blenderNames];
  for (const v of opts.viewers || []) if (!known.includes(v)) usage(`unknown viewer ${v} (known: ${known.join(', ')})`);
  let viewers = [...new Set((opts.viewers || [...WEB_VIEWERS, 'blender']).flatMap((v) => (v === 'blender' ? blenderNames : [v])))];
  const blenderBin = blender.findBlender();
  if (viewers.some((v) => blenderNames.includes(v)) && !blenderBin) {
    notes.push('Blender is not installed: its checks (plain Eevee; Solid, Eevee and Cycles with the add-on) were skipped (they run when `blender` is on PATH).');
    say('blender not found: skipping the Blender viewers');
    viewers = viewers.filter((v) => !blenderNames.includes(v));
  }

  // models
  const { folders, corpusMissing } = modelFolders(opts);
  if (corpusMissing) {
    notes.push('**The shared model corpus was missing**: only assets/ and the controls were tested.');
    if (IN_CI) failures.push(`shared model corpus missing while CI is set (CELHULL_MODELS=${process.env.CELHULL_MODELS ?? '<unset>'})`);
  }
  let models = folders.flatMap(findModels);
  // Parts of a scene rendered on their own (framing.json): e.g. PalmTree's tree without the landscape.
  const parts = framing.parts;
  models = models.flatMap((m) => [m, ...parts.filter((p) => p.model === m.name).map((p) => ({ ...m, name: `${m.name}#${p.name}`, hide: p.hideNodes, why: p.why }))]);
  // Per-model options (model-options.json) and extra views (framing.json), each with its reason.
  for (const m of models) {
    m.bake = modelOptions.find((b) => b.model === m.name) || null;
    m.widthFrac = m.bake && m.bake.widthFrac !== undefined ? m.bake.widthFrac : opts.widthFrac;
    m.size = m.bake && m.bake.size ? m.bake.size : opts.size;
    const extra = (framing.views || []).filter((v) => v.model === m.name);
    m.views = [...VIEWS, ...extra.flatMap((v) => v.views.map((x) => ({ ...x, why: v.why })))];
  }
  if (!opts.models && !opts.only && !corpusMissing) {
    const names = new Set(models.map((m) => m.name));
    for (const b of modelOptions) if (!names.has(b.model)) notes.push(`model-options.json names ${b.model}, which is not among the models (stale entry?)`);
    for (const v of framing.views || []) if (!names.has(v.model)) notes.push(`framing.json gives views for ${v.model}, which is not among the models (stale entry?)`);
    for (const e of exclusions) if (e.model && !e.model.includes('*') && !names.has(e.model)) notes.push(`exclusions.json names ${e.model}, which is not among the models (stale entry?)`);
  }
  const assetCount = models.filter((m) => m.name.startsWith('assets/')).length;
  if (!opts.models && assetCount === 0) notes.push('assets/ holds no model yet.');
  const controls = writeControls(path.join(work, 'controls'), opts.widthFrac);
  let cases = [
    ...controls.map((c) => ({ name: c.name, kind: c.kind, bug: c.bug, original: c.original, baked: c.baked, file: c.original, dir: path.join(work, 'controls', c.name) })),
    ...models,
  ];
  if (opts.only) {
    // a comma list of substrings; a filter that matches nothing is a mistyped name, not a pass
    const parts = opts.only.split(',').map((x) => x.trim()).filter(Boolean);
    cases = cases.filter((c) => parts.some((p) => c.name.includes(p)));
    if (!cases.length) {
      console.error(`conformance: --only ${opts.only} matches no model`);
      process.exit(2);
    }
  }
  for (const c of cases) if (c.dir) mkdirSync(c.dir, { recursive: true });

  // bake
  const tBake = Date.now();
  const celhullOk = existsSync(opts.celhull);
  if (!celhullOk && models.length) {
    loud(`celhull binary not found at ${opts.celhull} (build it: cargo build --release -p celhull).\n!! Real models cannot be baked; only the controls are checked.`);
    failures.push(`celhull binary missing at ${opts.celhull}`);
  }
  for (const m of cases) {
    if (m.kind !== 'model') continue;
    const dir = path.join(work, m.name.replace(/[^A-Za-z0-9_.+-]+/g, '_'));
    mkdirSync(dir, { recursive: true });
    m.dir = dir;
    if (!celhullOk) { m.error = 'celhull binary missing'; continue; }
    const baked = path.join(dir, 'baked.glb');
    const config = configOptions(opts.celhull, m.file);
    m.configOptions = config.text;
    if (m.configOptions && !m.bake) m.bake = { model: m.name, reason: `set in ${path.relative(REPO, CONFIG)}, whose comments give the reason` };
    const r = celhullRun(opts.celhull, ['bake', m.file, '-o', baked, '--width-frac', String(m.widthFrac), '--config', CONFIG, '-q']);
    if (!r.ok) { m.error = `celhull bake exited ${r.status}: ${r.msg.split('\n')[0]}`; continue; }
    linkResources(baked, path.dirname(m.file), readGltf);
    m.baked = baked;
    if (/\.obj$/i.test(m.file)) {
      // The "original" of an OBJ is celhull's own plain conversion: bake, then strip the hulls.
      const plain = path.join(dir, 'original.glb');
      const s = celhullRun(opts.celhull, ['strip', baked, '-o', plain, '-q']);
      if (!s.ok) { m.error = `celhull strip exited ${s.status}: ${s.msg.split('\n')[0]}`; continue; }
      linkResources(plain, path.dirname(m.file), readGltf);
      m.original = plain;
    } else if (/\.vrm$/i.test(m.file)) {
      // A VRM is a GLB; the Khronos renderer tells GLB from glTF by the name, so the original is
      // shown through a .glb link to it.
      m.original = path.join(dir, 'original.glb');
      symlinkSync(m.file, m.original);
    } else m.original = m.file;
    // What got no hull by design (celhull's record, through inspect), each reason checked
    // against the original; the original without those primitives is rendered too.
    const ins = spawnSync(opts.celhull, ['inspect', baked, '--json'], { encoding: 'utf8', timeout: 120000 });
    let inspect = null;
    try { inspect = JSON.parse(ins.stdout); } catch { m.error = `celhull inspect --json failed: ${(ins.stderr || '').split('\n')[0]}`; continue; }
    const { skipped, hulls } = skipsOf(inspect);
    m.hulls = hulls;
    const origJson = readGltf(m.original).json;
    const wrong = skipped.map((k) => ({ k, why: checkSkip(origJson, k, config.excluded) })).filter((x) => x.why);
    for (const { k, why } of wrong) failures.push(`${m.name}: celhull gave mesh ${k.mesh} primitive ${k.primitive} no hull as \`${k.why}\`, but ${why}`);
    m.skipped = skipped.filter((k) => !wrong.some((x) => x.k === k));
    if (m.skipped.length) m.hulled = writeWithout(m.original, m.skipped, path.join(dir, `hulled${path.extname(m.original).toLowerCase() === '.gltf' ? '.gltf' : '.glb'}`), readGltf);
  }
  say(`baked ${cases.filter((m) => m.kind === 'model' && m.baked).length}/${cases.filter((m) => m.kind === 'model').length} models`);

  timing.bake = (Date.now() - tBake) / 1000;
  // render
  const server = await startServer();
  server.mount(path.join(HERE, 'node_modules'), 'nm');
  server.mount(path.join(HERE, 'page'), 'page');
  // The Khronos renderer prefilters its environment light (IBL) at 256 px with 1024-2048 samples per
  // texel, which takes SwiftShader over a minute. The served copy asks for 64 px and 64 samples: the
  // same code, a blurrier sky light. Nothing else of the renderer is touched.
  server.rewrite(path.join(HERE, 'node_modules/@khronosgroup/gltf-viewer/dist/gltf-viewer.module.js'), khronosIblTuning);
  const lutPath = path.join(work, 'lut_sheen_E.png');
  writeFileSync(lutPath, pngBuffer(new Uint8Array(16 * 16 * 4).fill(128), 16, 16));
  const browser = await launchBrowser();
  const page = await browser.newPage();
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
  await page.goto(`${server.origin}/page/index.html`);
  await page.waitForFunction(() => window.conformanceReady === true, null, { timeout: 60000 });
  const info = await page.evaluate((o) => window.conformance.init(o), {
    size: opts.size,
    khronosLibPath: '/nm/@khronosgroup/gltf-viewer/dist/libs/',
    sheenLut: server.urlOf(lutPath),
  });
  say(`browser ready (three r${info.three}; ${info.log.join('; ')})`);
  const webViewers = viewers.filter((v) => WEB_VIEWERS.includes(v));
  info.blenderConfigs = blender.CONFIGS;
  const tWeb = Date.now();
  const decode = (img) => ({ rgba: new Uint8Array(Buffer.from(img.rgba, 'base64')), width: img.width, height: img.height });

  const results = []; // one per case x viewer x view
  const blenderJobs = [];
  for (const m of cases) {
    m.rows = [];
    if (m.error) {
      for (const viewer of viewers) results.push({ model: m.name, kind: m.kind, viewer, view: '-', status: 'fail', note: m.error });
      m.rows.push({ viewer: '-', view: '-', status: 'fail', note: m.error });
      continue;
    }
    try {
      m.box = await page.evaluate(([u, h]) => window.conformance.frame(u, h), [server.urlOf(m.original), m.hide || []]);
    } catch (e) {
      m.error = `three.js could not load the original: ${e.message.split('\n')[0]}`;
      for (const viewer of viewers) results.push({ model: m.name, kind: m.kind, viewer, view: '-', status: 'fail', note: m.error });
      m.rows.push({ viewer: '-', view: '-', status: 'fail', note: m.error });
      continue;
    }
    m.cams = cameras(m.box, m.views || VIEWS);
    m.widthWorld = (m.widthFrac ?? opts.widthFrac) * Math.hypot(...[0, 1, 2].map((k) => m.box.max[k] - m.box.min[k]));
    if (m.hide) {
      // A part on its own: baked again with the same fraction of the part's own diagonal, as an
      // absolute --width (the scene's --width-frac would follow the whole scene's extent).
      const rb = celhullRun(opts.celhull, ['bake', m.file, '-o', m.baked, '--width', String(m.widthWorld), '--config', CONFIG, '-q']);
      if (!rb.ok) {
        m.error = `celhull bake --width exited ${rb.status}: ${rb.msg.split('\n')[0]}`;
        for (const viewer of viewers) results.push({ model: m.name, kind: m.kind, viewer, view: '-', status: 'fail', note: m.error });
        m.rows.push({ viewer: '-', view: '-', status: 'fail', note: m.error });
        continue;
      }
    }
    const renders = {};
    await page.evaluate((n) => window.conformance.setSize(n), m.size || opts.size);
    // three.js renders the original once more as a depth map, for the inner-contour band.
    let threeOrig = null;
    try {
      const r = await page.evaluate(([u, c, b, h]) => window.conformance.depthAndRender(u, c, b, h), [server.urlOf(m.original), m.cams, [BG_A, BG_B], m.hide || []]);
      m.depth = r.map((x) => new Float32Array(Buffer.from(x.depth, 'base64').buffer.slice(0)));
      threeOrig = r.map((x) => x.images);
    } catch (e) {
      m.depthError = e.message.split('\n')[0];
    }
    for (const viewer of webViewers) {
      const t = Date.now();
      let orig = null;
      try {
        pageErrors.length = 0;
        orig = viewer === 'three' && threeOrig ? threeOrig
          : await page.evaluate(([v, u, c, b, h]) => window.conformance.render(v, u, c, b, h), [viewer, server.urlOf(m.original), m.cams, [BG_A, BG_B], m.hide || []]);
      } catch (e) {
        // The viewer cannot show the input file at all: nothing celhull can be judged on.
        renders[viewer] = { error: e.message.split('\n')[0].replace(/^page\.evaluate: /, ''), originalFailed: true };
      }
      if (orig) {
        try {
          const baked = await page.evaluate(([v, u, c, b, h]) => window.conformance.render(v, u, c, b, h), [viewer, server.urlOf(m.baked), m.cams, [BG_A], m.hide || []]);
          // the original without what gets no hull by design: its silhouette is what must be outlined
          const hulled = m.hulled ? await page.evaluate(([v, u, c, b, h]) => window.conformance.render(v, u, c, b, h), [viewer, server.urlOf(m.hulled), m.cams, [BG_A, BG_B], m.hide || []]) : null;
          renders[viewer] = m.cams.map((_, i) => ({
            origA: decode(orig[i][0]), origB: decode(orig[i][1]), baked: decode(baked[i][0]),
            ...(hulled ? { hulledA: decode(hulled[i][0]), hulledB: decode(hulled[i][1]) } : {}),
          }));
          if (pageErrors.length) renders[viewer].warn = pageErrors.slice(0, 3).join(' | ');
        } catch (e) {
          renders[viewer] = { error: `the baked file fails to render although the original renders: ${e.message.split('\n')[0].replace(/^page\.evaluate: /, '')}` };
        }
      }
      m.ms = (m.ms || 0) + (Date.now() - t);
      timing[viewer] = (timing[viewer] || 0) + (Date.now() - t) / 1000;
      if (process.env.CONFORMANCE_DEBUG) say(`${m.name} ${viewer}: ${Date.now() - t} ms`, (await page.evaluate(() => window.conformance.log())).join('; '));
    }
    if (viewers.some((v) => blenderNames.includes(v))) blenderJobs.push(m);
    m.renders = renders;
  }
  // The line in pixels: `_OUTLINE_OFFSET` drawn by three.js with the README's snippet at two
  // distances (lib/line-px.mjs).
  let linePx = [];
  if (webViewers.includes('three') && celhullOk) {
    const { checkLinePx } = await import('./lib/line-px.mjs');
    const t = Date.now();
    linePx = await checkLinePx({ page, server, cases, celhull: opts.celhull, run: celhullRun, detect, backgrounds: [BG_A, BG_B], config: CONFIG });
    for (const r of linePx.filter((x, i, all) => !x.pass && all.findIndex((y) => y.model === x.model) === i)) failures.push(`line in pixels: ${r.model}: ${r.note}`);
    timing.linePx = (Date.now() - t) / 1000;
    say(`line in pixels (three.js): ${new Set(linePx.map((r) => r.model)).size} models in ${timing.linePx.toFixed(0)} s`);
  }
  timing.web = (Date.now() - tWeb) / 1000;
  say(`browser viewers done (${timing.web.toFixed(0)} s: ${webViewers.map((v) => `${v} ${(timing[v] || 0).toFixed(0)} s`).join(', ')}, the rest framing and depth maps)`);
  if (blenderJobs.length) {
    const names = viewers.filter((v) => blenderNames.includes(v));
    say(`rendering ${blenderJobs.length} models in Blender (${names.join(', ')}; ${blenderBin})`);
    const t = Date.now();
    const r = blender.renderAll(blenderBin, blenderJobs, path.join(work, 'blender'), opts.size, [BG_A, BG_B], names);
    timing.blender = (Date.now() - t) / 1000;
    timing.blenderParts = r.seconds || {};
    info.blender = r.blender;
    if (r.error) notes.push(`Blender: ${r.error}`);
    for (const m of blenderJobs) {
      const got = r.byModel.get(m) || {};
      for (const v of names) m.renders[v] = got[v] || { error: r.error || 'not rendered' };
    }
    say(`Blender done (${timing.blender.toFixed(0)} s: ${Object.entries(timing.blenderParts).map(([k, v]) => `${k} ${v.toFixed(0)} s`).join(', ')})`);
  }

  // detect
  const tDetect = Date.now();
  for (const m of cases) {
    if (m.error) continue;
    for (const viewer of viewers) {
      const rs = m.renders[viewer];
      if (!rs || rs.error) {
        const excluded = rs && rs.originalFailed && m.kind === 'model';
        const note = excluded
          ? `expected exclusion: ${viewer} cannot load the original file itself (${rs.error})`
          : `render failed: ${rs ? rs.error : 'no render'}`;
        const status = excluded ? 'excluded' : 'fail';
        results.push({ model: m.name, kind: m.kind, viewer, view: '-', status, note });
        m.rows.push({ viewer, view: '-', status, note });
        continue;
      }
      m.cams.forEach((cam, i) => {
        const r = rs[i];
        const res = detect({
          origA: r.origA.rgba, origB: r.origB.rgba, baked: r.baked.rgba, width: r.origA.width, height: r.origA.height,
          depth: m.depth ? m.depth[i] : null, widthWorld: m.widthWorld, fovDeg: cam.fov,
          hulledA: r.hulledA ? r.hulledA.rgba : null, hulledB: r.hulledB ? r.hulledB.rgba : null,
        });
        const ex = exclusions.find((e) => matchEx(e, m.name, viewer, cam.name));
        let status;
        let note = res.reasons.join('; ');
        const changedPx = () => {
          let n = 0;
          for (let k = 0; k < r.baked.rgba.length; k += 4) {
            if (Math.max(Math.abs(r.baked.rgba[k] - r.origA.rgba[k]), Math.abs(r.baked.rgba[k + 1] - r.origA.rgba[k + 1]), Math.abs(r.baked.rgba[k + 2] - r.origA.rgba[k + 2])) > 24) n++;
          }
          return n;
        };
        if (res.maskPx > 0 && res.hulledPx === 0 && m.kind !== 'negative') {
          // Nothing seen here gets a hull by design (BLEND, glass, points...): the bake must not
          // change the picture either.
          const drawn = changedPx();
          const why = [...new Set((m.skipped || []).map((k) => k.why))].join(', ');
          status = drawn > 8 ? 'fail' : 'excluded';
          note = drawn > 8
            ? `nothing seen here gets a hull by design (${why}), but the baked file changes ${drawn} px`
            : `expected exclusion: nothing seen from this view gets a hull by design (${why}), and the baked file changes nothing`;
        } else if (res.maskPx === 0 && m.kind === 'model') {
          // Nothing to outline: e.g. the back of a single-sided surface. The bake must not draw
          // anything there either.
          const drawn = r.baked.rgba.reduce((n, _, k) => (k % 4 === 0 && Math.abs(r.baked.rgba[k] - BG_A[0]) + Math.abs(r.baked.rgba[k + 1] - BG_A[1]) + Math.abs(r.baked.rgba[k + 2] - BG_A[2]) > 24 ? n + 1 : n), 0);
          status = drawn > 8 ? 'fail' : 'excluded';
          note = drawn > 8
            ? `the original shows nothing from this view, but the baked file draws ${drawn} px here (the hull of a single-sided surface seen from behind?)`
            : 'expected exclusion: the original shows nothing from this view (the back of a single-sided surface), nor does the baked file';
        } else if (m.kind === 'negative') status = res.pass ? 'fail' : 'rejected';
        else if (ex) { status = res.pass ? 'xpass' : 'excluded'; note = `expected exclusion${ex.issue ? ` (issue ${ex.issue})` : ''}: ${ex.reason}${note ? ` (${note})` : ''}`; }
        else status = res.pass ? 'pass' : 'fail';
        if (m.kind === 'negative' && res.pass) note = `detector PASSED a broken hull (${m.bug})`;
        if (rs.warn && status === 'fail') note += ` [page: ${rs.warn}]`;
        const row = {
          model: m.name, kind: m.kind, viewer, view: cam.name, status, note,
          bake: m.bake ? bakeFlags(m, opts) : '', viewWhy: cam.why || '',
          coverage: res.coverage, gaps: res.gaps, longestGap: res.longestGap, interiorChanged: res.interiorChanged, interiorChangedRaw: res.interiorChangedRaw, bandFrac: res.maskPx ? res.contourBandPx / res.maskPx : 0, rimPx: res.rimPx, ringPx: res.ringPx,
        };
        results.push(row);
        const base = path.join(m.dir, `${viewer}-${cam.name}`);
        const bufs = {
          original: pngBuffer(r.origA.rgba, r.origA.width, r.origA.height),
          baked: pngBuffer(r.baked.rgba, r.baked.width, r.baked.height),
          diag: pngBuffer(res.diag, r.origA.width, r.origA.height),
        };
        writeFileSync(`${base}.original.png`, bufs.original);
        writeFileSync(`${base}.baked.png`, bufs.baked);
        writeFileSync(`${base}.detector.png`, bufs.diag);
        if (process.env.CONFORMANCE_DEBUG && m.depth) writeFileSync(`${base}.depth.f32`, Buffer.from(m.depth[i].buffer));
        if (process.env.CONFORMANCE_DEBUG) writeFileSync(`${base}.originalB.png`, pngBuffer(r.origB.rgba, r.origB.width, r.origB.height));
        if (process.env.CONFORMANCE_DEBUG && r.hulledA) writeFileSync(`${base}.hulledA.png`, pngBuffer(r.hulledA.rgba, r.hulledA.width, r.hulledA.height));
        if (process.env.CONFORMANCE_DEBUG && r.hulledB) writeFileSync(`${base}.hulledB.png`, pngBuffer(r.hulledB.rgba, r.hulledB.width, r.hulledB.height));
        if (process.env.CONFORMANCE_DEBUG) writeFileSync(path.join(m.dir, 'meta.json'), JSON.stringify({ widthWorld: m.widthWorld, cams: m.cams, box: m.box }));
        m.rows.push({ viewer, view: cam.name, status, note, result: res, ...bufs });
      });
    }
  }

  // negative controls: rejected in every viewer (in at least one view, reported per view)
  for (const m of cases.filter((c) => c.kind === 'negative')) {
    for (const viewer of viewers) {
      const rows = results.filter((r) => r.model === m.name && r.viewer === viewer);
      if (!rows.some((r) => r.status === 'rejected')) failures.push(`negative control ${m.name} (${m.bug}) was not rejected in ${viewer}`);
    }
  }
  for (const r of results) {
    if (r.status === 'fail' && r.kind !== 'negative') failures.push(`${r.model} / ${r.viewer} / ${r.view}: ${r.note}`);
  }

  // contact sheets
  timing.detect = (Date.now() - tDetect) / 1000;
  const tSheets = Date.now();
  const sheetPage = await browser.newPage();
  for (const m of cases) {
    const sub = m.kind === 'model'
      ? `${path.relative(REPO, m.file).startsWith('..') ? m.file : path.relative(REPO, m.file)}; baked with ${bakeFlags(m, opts)}${m.bake ? ` (per-model options: ${m.bake.reason})` : ''}${m.hulls !== undefined ? `; ${m.hulls} hull primitive(s)` : ''}`
      : `${m.kind} control${m.bug ? `: ${m.bug}` : ''}`;
    const subtitle = m.hide ? `${sub}; without nodes ${m.hide.join(', ')}: ${m.why}` : sub;
    await sheetPage.setContent(sheetHtml(m.name, subtitle, m.rows));
    const file = path.join(sheets, `${m.name.replace(/[^A-Za-z0-9_.+-]+/g, '_')}.png`);
    await sheetPage.screenshot({ path: file, fullPage: true });
    m.sheet = file;
  }
  await browser.close();
  await server.close();

  // summary
  const seconds = (Date.now() - T0) / 1000;
  const counted = results;
  const passed = counted.filter((r) => r.status === 'pass' || r.status === 'rejected').length;
  const failed = counted.filter((r) => r.status === 'fail').length;
  const skipped = counted.filter((r) => r.status === 'excluded' || r.status === 'xpass').length;
  timing.sheets = (Date.now() - tSheets) / 1000;
  const md = summaryMd({ opts, results, cases, notes, failures, seconds, viewers, THRESHOLDS, passed, failed, skipped, info, timing, linePx });
  writeFileSync(path.join(opts.out, 'summary.md'), md);
  writeFileSync(path.join(opts.out, 'results.json'), JSON.stringify({ options: { size: opts.size, widthFrac: opts.widthFrac, views: VIEWS, fov: FOV }, seconds, timing, versions: { three: info.three, babylon: info.babylon, blender: info.blender }, results, linePx, failures, notes }, null, 1));
  say(`summary: ${path.join(opts.out, 'summary.md')}; contact sheets: ${sheets}`);
  for (const n of notes) say(`note: ${n}`);
  if (failures.length) {
    console.error(`\nconformance FAILED (${failures.length}):`);
    for (const f of failures) console.error(`  - ${f}`);
  }
  // failures that are not a failed row (a missing corpus or binary, a negative control not rejected)
  const other = failures.length - results.filter((r) => r.status === 'fail' && r.kind !== 'negative').length;
  console.log(`\nconformance: ${failures.length ? 'FAILED' : 'PASSED'}: ${passed} passed, ${failed} failed, ${skipped} skipped${other > 0 ? `, ${other} other failure(s) (listed above)` : ''}`);
  process.exit(failures.length ? 1 : 0);
}

function khronosIblTuning(src) {
  const subs = [
    ['this.textureSize = 256;', 'this.textureSize = 64;'],
    ['this.ggxSampleCount = 1024;', 'this.ggxSampleCount = 64;'],
    ['this.lambertianSampleCount = 2048;', 'this.lambertianSampleCount = 64;'],
    ['this.sheenSamplCount = 64;', 'this.sheenSamplCount = 16;'],
    ['this.lutResolution = 1024;', 'this.lutResolution = 64;'],
  ];
  for (const [a, b] of subs) {
    if (!src.includes(a)) throw new Error(`Khronos renderer: expected \`${a}\` in gltf-viewer.module.js (package version changed?)`);
    src = src.replace(a, b);
  }
  return src;
}

/**
 * Per-model render options: what a user would do for that model, each with its reason.
 * { model, widthFrac?: number, size?: render px, reason }. The width is given here (so that the
 * detector knows it, and the suite passes it on the command line); every other bake option of a
 * model is a rule of celhull.toml.
 */
function loadModelOptions(file) {
  if (!existsSync(file)) return [];
  const entries = JSON.parse(readFileSync(file, 'utf8')).models || [];
  const known = new Set(['model', 'widthFrac', 'size', 'reason']);
  for (const e of entries) {
    const where = `model-options.json entry ${JSON.stringify(e.model)}`;
    if (typeof e.model !== 'string' || !e.model) throw new Error(`${where}: needs a model name`);
    const unknown = Object.keys(e).filter((k) => !known.has(k));
    if (unknown.length) throw new Error(`${where}: unknown field(s) ${unknown.join(', ')}${unknown.includes('bakeArgs') ? ' (bake options are rules of celhull.toml)' : ''}`);
    if (typeof e.reason !== 'string' || e.reason.trim().length < 20) throw new Error(`${where}: needs a reason`);
    if (e.widthFrac !== undefined && !(e.widthFrac > 0 && e.widthFrac < 0.2)) throw new Error(`${where}: widthFrac must be in (0, 0.2)`);
    if (e.size !== undefined && !(Number.isInteger(e.size) && e.size >= 64 && e.size <= 1024)) throw new Error(`${where}: size must be an integer in 64..1024`);
    if (e.widthFrac === undefined && e.size === undefined) throw new Error(`${where}: gives no option`);
  }
  return entries;
}

/** The bake options of a model: the width flag the suite gives, and what celhull.toml sets. */
function bakeFlags(m, opts) {
  if (!m || m.kind !== 'model') return '';
  const wf = m.widthFrac ?? opts.widthFrac;
  const width = m.hide ? `--width ${Number(m.widthWorld ?? 0).toPrecision(4)} (${wf} of the part)` : `--width-frac ${wf}`;
  const flags = [width, m.configOptions ? `+ celhull.toml: ${m.configOptions}` : ''].filter(Boolean).join(' ');
  return m.size && m.size !== opts.size ? `${flags}; rendered at ${m.size} px` : flags;
}

/**
 * What celhull.toml sets for `file`, from `celhull bake --dry-run -v` (e.g. "stretch-edges = 0.0"),
 * and the materials and meshes it excludes (`material:NAME`, `mesh:NAME`).
 */
function configOptions(bin, file) {
  const r = spawnSync(bin, ['bake', file, '-o', path.join(os.tmpdir(), 'celhull-dry-run.glb'), '--config', CONFIG, '--dry-run', '-v'], { encoding: 'utf8', timeout: 120000 });
  const set = new Set();
  const excluded = new Set();
  let material = '';
  let mesh = '';
  const unquote = (x) => { try { return JSON.parse(x); } catch { return x; } };
  for (const line of (r.stdout || '').split('\n')) {
    const me = line.match(/^\s{2}mesh (.*)$/);
    if (me) { mesh = me[1]; material = ''; }
    const m = line.match(/^\s*material (.*)$/);
    if (m) material = m[1];
    if (!line.includes(`${path.basename(CONFIG)}:`)) continue;
    const setting = line.match(/^\s*(\S+) = (.*?)\s+\[/);
    if (setting) set.add(`${setting[1]} = ${setting[2]}`);
    else if (/no hull: excluded by/.test(line)) {
      if (material) { set.add(`no hull for material ${material}`); excluded.add(`material:${unquote(material)}`); }
      else { set.add(`no hull for mesh ${mesh}`); excluded.add(`mesh:${unquote(mesh)}`); }
    }
  }
  return { text: [...set].join(', '), excluded };
}

function matchEx(e, model, viewer, view) {
  const g = (pat, s) => pat === undefined || pat === '*' || pat === s || (pat.endsWith('*') && s.startsWith(pat.slice(0, -1)));
  // `blender` names every Blender viewer (they share the importer); `blender-cycles` one of them
  const v = e.viewer === 'blender' ? 'blender*' : e.viewer;
  return g(e.model, model) && g(v, viewer) && g(e.view, view);
}

function summaryMd({ opts, results, cases, notes, failures, seconds, viewers, THRESHOLDS, passed, failed, skipped, info, timing, linePx = [] }) {
  const f3 = (x) => (x === undefined ? '' : x.toFixed(3));
  const pc = (x) => (x === undefined ? '' : `${(x * 100).toFixed(2)}%`);
  const lines = [];
  lines.push('# celhull real-viewer conformance');
  lines.push('');
  const versions = {
    three: `three.js r${info.three}`,
    khronos: 'Khronos glTF Sample Renderer 1.1.0',
    babylon: `Babylon.js ${info.babylon}`,
    ...Object.fromEntries((info.blenderConfigs || []).map((c) => [c.name, `Blender ${info.blender || '?'}: ${c.what}`])),
  };
  lines.push(`Run on ${new Date().toISOString()} in ${seconds.toFixed(0)} s (${os.cpus().length} cores). Viewers: ${viewers.map((v) => `${v} (${versions[v] || v})`).join('; ')}. The browser viewers run in headless Chromium with SwiftShader WebGL2.`);
  const t = (x) => `${(x || 0).toFixed(0)} s`;
  const tb = timing.blenderParts || {};
  lines.push(`Time: baking ${t(timing.bake)}; browser viewers ${t(timing.web)} (${viewers.filter((v) => WEB_VIEWERS.includes(v)).map((v) => `${v} ${t(timing[v])}`).join(', ')}; the rest framing and depth maps in three.js)${timing.blender !== undefined ? `; Blender ${t(timing.blender)} (one process: ${Object.entries(tb).map(([k, v]) => `${k} ${t(v)}`).join(', ')})` : ''}; detection ${t(timing.detect)}; contact sheets ${t(timing.sheets)}.`);
  lines.push(`Renders ${opts.size}x${opts.size} px, perspective ${FOV}° framed on the original's bounding box, views ${VIEWS.map((v) => `${v.name} (azimuth ${v.az}°, elevation ${v.el}°)`).join(' and ')}; bake \`--width-frac ${opts.widthFrac}\` (a rim of 2-3 px), except for the models of *Per-model options* below.`);
  lines.push(`Pass: coverage >= ${THRESHOLDS.coverage}, no gap (run of ${THRESHOLDS.gapRun}+ non-dark ring pixels), interior changed <= ${THRESHOLDS.interiorChanged * 100}%. Negative controls must be *rejected*.`);
  lines.push('');
  lines.push(`**${failures.length ? 'FAILED' : 'PASSED'}**: ${passed} passed, ${failed} failed, ${skipped} excluded.`);
  lines.push('');
  if (notes.length) { for (const n of notes) lines.push(`- ${n}`); lines.push(''); }
  if (failures.length) { lines.push('## Failures', ''); for (const f of failures) lines.push(`- ${f}`); lines.push(''); }
  lines.push('## By viewer', '');
  lines.push('Each cell: the model\'s views in that viewer (P pass, F fail, E excluded, X passes although excluded, R rejected negative control, - not rendered). The rows below give every figure.', '');
  lines.push(`| model | ${viewers.join(' | ')} |`);
  lines.push(`|---|${viewers.map(() => ':-:').join('|')}|`);
  const letter = { pass: 'P', fail: 'F', excluded: 'E', xpass: 'X', rejected: 'R' };
  for (const c of cases) {
    const cellsOf = viewers.map((v) => {
      const rs = results.filter((r) => r.model === c.name && r.viewer === v);
      if (!rs.length) return '';
      const txt = rs.map((r) => (r.view === '-' ? `${letter[r.status]}-` : letter[r.status])).join('');
      return rs.some((r) => r.status === 'fail' && r.kind !== 'negative') ? `**${txt}**` : txt;
    });
    lines.push(`| ${c.name} | ${cellsOf.join(' | ')} |`);
  }
  const count = (v, st) => results.filter((r) => r.viewer === v && st.includes(r.status)).length;
  lines.push(`| **passed** | ${viewers.map((v) => count(v, ['pass', 'rejected'])).join(' | ')} |`);
  lines.push(`| **failed** | ${viewers.map((v) => count(v, ['fail'])).join(' | ')} |`);
  lines.push(`| **excluded** | ${viewers.map((v) => count(v, ['excluded', 'xpass'])).join(' | ')} |`);
  lines.push('');
  lines.push('## Results', '');
  lines.push('| model | viewer | view | bake options | coverage | gaps | interior changed | raw interior changed (contour band) | rim px | result | note |');
  lines.push('|---|---|---|---|---:|---:|---:|---:|---:|---|---|');
  const cell = (x) => String(x || '').replace(/\|/g, '\\|');
  for (const r of results) {
    const raw = r.interiorChangedRaw === undefined ? '' : `${pc(r.interiorChangedRaw)} (${pc(r.bandFrac)})`;
    lines.push(`| ${r.model} | ${r.viewer} | ${r.view} | ${r.bake ? `\`${cell(r.bake)}\`` : 'default'} | ${f3(r.coverage)} | ${r.gaps ?? ''} | ${pc(r.interiorChanged)} | ${raw} | ${r.rimPx === undefined ? '' : r.rimPx.toFixed(1)} | ${r.status.toUpperCase()} | ${cell(r.note)} |`);
  }
  lines.push('');
  const withOpts = cases.filter((c) => c.bake);
  if (withOpts.length) {
    lines.push('## Per-model options', '');
    lines.push('Models baked (and rendered) with options of their own (`model-options.json` and the rules of `celhull.toml`), as a user would for that model; every other model gets the defaults above.', '');
    lines.push('| model | options | reason |', '|---|---|---|');
    for (const c of withOpts) lines.push(`| ${c.name} | \`${cell(bakeFlags(c, opts))}\` | ${cell(c.bake.reason)} |`);
    lines.push('');
  }
  const extraViews = cases.flatMap((c) => (c.cams || []).filter((v) => v.why).map((v) => ({ c, v })));
  if (extraViews.length) {
    lines.push('## Extra views', '');
    lines.push('Views added for one model (`framing.json`), beside the two every model gets:', '');
    for (const { c, v } of extraViews) {
      const def = (c.views || []).find((x) => x.name === v.name);
      lines.push(`- ${c.name} / ${v.name} (azimuth ${def.az}°, elevation ${def.el}°): ${v.why}`);
    }
    lines.push('');
  }
  if (linePx.length) {
    lines.push('## The line in pixels (three.js, `_OUTLINE_OFFSET`)', '');
    lines.push('Baked with `--offset-attribute`, drawn by three.js with the README\'s snippet (`page/line-px.mjs`) at 3 px, from the front-right camera and from three times as far; the baked line, drawn as it is, for comparison. Pass: the ring closed at both distances, and the width in pixels within 1 px between them.', '');
    lines.push('| model | distance | baked line: rim px | snippet: rim px | coverage | gaps | result |', '|---|---:|---:|---:|---:|---:|---|');
    const n = (x, d = 2) => (typeof x === 'number' ? x.toFixed(d) : '');
    for (const r of linePx) lines.push(`| ${r.model} | x${r.zoom} | ${n(r.bakedRimPx)} | ${n(r.rimPx)} | ${n(r.coverage, 3)} | ${r.gaps ?? ''} | ${r.pass ? 'PASS' : `FAIL: ${r.note}`} |`);
    lines.push('');
  }
  const ex = results.filter((r) => r.status === 'excluded' || r.status === 'xpass');
  if (ex.length) {
    lines.push('## Expected exclusions', '');
    for (const r of ex) lines.push(`- ${r.model} / ${r.viewer} / ${r.view}: ${r.status === 'xpass' ? 'passes although excluded; ' : ''}${r.note}`);
    lines.push('');
  }
  lines.push('Contact sheets (original, baked, detector overlay: ring green where the outline is, red where it is missing; yellow = interior pixels the bake changed):', '');
  for (const c of cases) if (c.sheet) lines.push(`- [${c.name}](sheets/${path.basename(c.sheet)})`);
  lines.push('');
  return lines.join('\n');
}

main().catch((e) => {
  console.error(`conformance: internal error: ${e.stack || e}`);
  console.log('\nconformance: FAILED: internal error');
  process.exit(1);
});
