// Blender in background mode, through Blender's own glTF importer: Eevee on a plain import, and
// Workbench (Solid), Eevee and Cycles with the celhull add-on (tools/blender/celhull_blender).
// Runs only when `blender` is on PATH (or CELHULL_BLENDER names it). One Blender process renders
// every model; Eevee and Workbench need an OpenGL context, so without DISPLAY it runs under
// xvfb-run.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { readPng } from './sheet.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const SCRIPT = path.join(HERE, '..', 'blender', 'render.py');

function which(cmd) {
  for (const dir of (process.env.PATH || '').split(path.delimiter)) {
    const p = path.join(dir, cmd);
    if (dir && existsSync(p)) return p;
  }
  return null;
}

export function findBlender() {
  if (process.env.CELHULL_BLENDER) return existsSync(process.env.CELHULL_BLENDER) ? process.env.CELHULL_BLENDER : null;
  return which('blender');
}

/** Composites a straight-alpha RGBA render over an opaque background colour. */
function over(img, bg) {
  const out = new Uint8Array(img.rgba.length);
  for (let i = 0; i < out.length; i += 4) {
    const a = img.rgba[i + 3] / 255;
    for (let k = 0; k < 3; k++) out[i + k] = Math.round(img.rgba[i + k] * a + bg[k] * (1 - a));
    out[i + 3] = 255;
  }
  return { rgba: out, width: img.width, height: img.height };
}

/** Blender's viewers in the suite: one Blender process, four ways of looking at a file. */
export const CONFIGS = [
  { name: 'blender-plain', engine: 'EEVEE', addon: false, what: 'Eevee, a plain import (no add-on)' },
  { name: 'blender-solid', engine: 'WORKBENCH', addon: true, what: 'Workbench (Solid) with the celhull add-on' },
  { name: 'blender-eevee', engine: 'EEVEE', addon: true, what: 'Eevee with the celhull add-on, shadows on' },
  { name: 'blender-cycles', engine: 'CYCLES', addon: true, what: 'Cycles with the celhull add-on, 1 sample, direct light' },
];
export const ADDON_DIR = path.join(HERE, '..', '..', '..', 'tools', 'blender');

/**
 * Renders the original and baked file of every model with every camera, in each of the named
 * configs (CONFIGS; a model's own list in m.blenderConfigs, when it has one).
 * Returns { byModel: Map(model -> { config: [{origA, origB, baked}] | {error} }), seconds, error? }.
 */
export function renderAll(bin, models, dir, size, [bgA, bgB], configNames) {
  mkdirSync(dir, { recursive: true });
  const configs = CONFIGS.filter((c) => configNames.includes(c.name));
  const jobs = [];
  const byModel = new Map();
  models.forEach((m, i) => {
    const mine = configs.filter((c) => !m.blenderConfigs || m.blenderConfigs.includes(c.name)).map((c) => c.name);
    if (!mine.length) return;
    for (const which of ['original', 'baked']) {
      jobs.push({ file: m[which], out: path.join(dir, `${i}-${which}`), cams: m.cams, hide: m.hide || [], size: m.size || size, model: i, which, configs: mine });
    }
  });
  const jobFile = path.join(dir, 'jobs.json');
  const resFile = path.join(dir, 'results.json');
  writeFileSync(jobFile, JSON.stringify({ size, addon_dir: ADDON_DIR, configs, jobs }));
  let cmd = bin;
  let args = ['-b', '--factory-startup', '--python-exit-code', '1', '--python', SCRIPT, '--', jobFile, resFile];
  if (!process.env.DISPLAY && !process.env.WAYLAND_DISPLAY) {
    const xvfb = which('xvfb-run');
    if (!xvfb) return { byModel, error: 'Eevee and Workbench need an OpenGL context: no DISPLAY and no xvfb-run (apt-get install xvfb)' };
    args = ['-a', '-s', '-screen 0 1280x1024x24', cmd, ...args];
    cmd = xvfb;
  }
  const r = spawnSync(cmd, args, { encoding: 'utf8', timeout: 20 * 60 * 1000, maxBuffer: 256 * 1024 * 1024 });
  writeFileSync(path.join(dir, 'blender.log'), `${r.stdout || ''}\n${r.stderr || ''}`);
  if (r.error || r.status !== 0 || !existsSync(resFile)) {
    return { byModel, error: `blender exited ${r.status ?? r.error}; see ${path.join(dir, 'blender.log')}` };
  }
  const res = JSON.parse(readFileSync(resFile, 'utf8'));
  models.forEach((m, i) => {
    const out = {};
    for (const c of configs) {
      const jr = (which) => {
        const job = jobs.find((j) => j.model === i && j.which === which);
        return job && res.results.find((x) => x.out === job.out && x.configs.includes(c.name));
      };
      const o = jr('original');
      const b = jr('baked');
      if (!o && !b) continue; // not asked for this model
      if (!o || !o.ok || !b || !b.ok) {
        out[c.name] = { error: `Blender import/render failed: ${(o && o.error) || (b && b.error) || 'no result'}` };
        continue;
      }
      try {
        out[c.name] = m.cams.map((_, k) => {
          const orig = readPng(readFileSync(path.join(dir, `${i}-original-${c.name}-${k}.png`)));
          const baked = readPng(readFileSync(path.join(dir, `${i}-baked-${c.name}-${k}.png`)));
          return { origA: over(orig, bgA), origB: over(orig, bgB), baked: over(baked, bgA) };
        });
      } catch (e) {
        out[c.name] = { error: `reading Blender's renders: ${e.message}` };
      }
    }
    byModel.set(m, out);
  });
  return { byModel, blender: res.blender, seconds: res.seconds };
}
