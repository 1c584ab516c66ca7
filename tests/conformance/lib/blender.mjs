// Optional third viewer: Blender's Eevee in background mode, through Blender's own glTF importer.
// Runs only when `blender` is on PATH (or CELHULL_BLENDER names it). One Blender process renders
// every model; Eevee needs an OpenGL context, so without DISPLAY it runs under xvfb-run.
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

/**
 * Renders the original and baked file of every model with every camera.
 * Returns { byModel: Map(model -> [{origA, origB, baked}] | {error}), error? }.
 */
export function renderAll(bin, models, dir, size, [bgA, bgB]) {
  mkdirSync(dir, { recursive: true });
  const jobs = [];
  const byModel = new Map();
  models.forEach((m, i) => {
    for (const which of ['original', 'baked']) {
      jobs.push({ file: m[which], out: path.join(dir, `${i}-${which}`), cams: m.cams, hide: m.hide || [], size: m.size || size, model: i, which });
    }
  });
  const jobFile = path.join(dir, 'jobs.json');
  const resFile = path.join(dir, 'results.json');
  writeFileSync(jobFile, JSON.stringify({ size, jobs }));
  let cmd = bin;
  let args = ['-b', '--factory-startup', '--python-exit-code', '1', '--python', SCRIPT, '--', jobFile, resFile];
  if (!process.env.DISPLAY && !process.env.WAYLAND_DISPLAY) {
    const xvfb = which('xvfb-run');
    if (!xvfb) return { byModel, error: 'Eevee needs an OpenGL context: no DISPLAY and no xvfb-run (apt-get install xvfb)' };
    args = ['-a', '-s', '-screen 0 1280x1024x24', cmd, ...args];
    cmd = xvfb;
  }
  const r = spawnSync(cmd, args, { encoding: 'utf8', timeout: 8 * 60 * 1000, maxBuffer: 64 * 1024 * 1024 });
  writeFileSync(path.join(dir, 'blender.log'), `${r.stdout || ''}\n${r.stderr || ''}`);
  if (r.error || r.status !== 0 || !existsSync(resFile)) {
    return { byModel, error: `blender exited ${r.status ?? r.error}; see ${path.join(dir, 'blender.log')}` };
  }
  const res = JSON.parse(readFileSync(resFile, 'utf8'));
  models.forEach((m, i) => {
    const jr = (which) => res.results[jobs.findIndex((j) => j.model === i && j.which === which)];
    const o = jr('original');
    const b = jr('baked');
    if (!o || !o.ok || !b || !b.ok) {
      byModel.set(m, { error: `Blender import/render failed: ${(o && o.error) || (b && b.error) || 'no result'}` });
      return;
    }
    try {
      byModel.set(m, m.cams.map((_, k) => {
        const orig = readPng(readFileSync(path.join(dir, `${i}-original-${k}.png`)));
        const baked = readPng(readFileSync(path.join(dir, `${i}-baked-${k}.png`)));
        return { origA: over(orig, bgA), origB: over(orig, bgB), baked: over(baked, bgA) };
      }));
    } catch (e) {
      byModel.set(m, { error: `reading Blender's renders: ${e.message}` });
    }
  });
  return { byModel, blender: res.blender };
}
