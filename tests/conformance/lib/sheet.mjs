// Contact sheets: one PNG per model, laid out as HTML and screenshotted by the same browser.
// Columns: the viewers. Rows, for each view: original, baked, detector overlay (ring green =
// outline present, red = missing; yellow = interior pixels the bake changed, blue inside the
// contour band), and the verdict with its figures.
import { PNG } from 'pngjs';

export function pngBuffer(rgba, width, height) {
  const png = new PNG({ width, height });
  Buffer.from(rgba.buffer, rgba.byteOffset, rgba.byteLength).copy(png.data);
  // the fastest deflate: three PNGs per view and viewer, and lossless at any level
  return PNG.sync.write(png, { deflateLevel: 1 });
}

export function readPng(buf) {
  const png = PNG.sync.read(buf);
  return { rgba: new Uint8Array(png.data.buffer, png.data.byteOffset, png.data.byteLength), width: png.width, height: png.height };
}

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
const pct = (x) => `${(x * 100).toFixed(1)}%`;

/**
 * One contact sheet: a column per viewer, and for each view three rows of images (the original,
 * the baked file, the detector's overlay) with the verdict and figures under them.
 * rows: [{ viewer, view, original: pngBuf, baked: pngBuf, diag: pngBuf, result, status, note }]
 * (view '-' for a viewer that rendered nothing: its note says why).
 */
export function sheetHtml(title, subtitle, rows) {
  const img = (buf) => (buf ? `<img src="data:image/png;base64,${buf.toString('base64')}">` : '');
  const viewers = [...new Set(rows.map((r) => r.viewer))];
  const views = [...new Set(rows.filter((r) => r.view !== '-').map((r) => r.view))];
  const find = (viewer, view) => rows.find((r) => r.viewer === viewer && r.view === view) || rows.find((r) => r.viewer === viewer && r.view === '-');
  const nums = (r) => {
    const m = r.result;
    const figures = m
      ? `coverage ${m.coverage.toFixed(3)} · gaps ${m.gaps}${m.gaps ? ` (longest ${m.longestGap} px)` : ''}<br>interior changed ${pct(m.interiorChanged)} · rim ${m.rimPx.toFixed(1)} px`
      : '';
    return `<b>${esc(r.status.toUpperCase())}</b> ${figures}${r.note ? `<br><i>${esc(r.note)}</i>` : ''}`;
  };
  const head = `<tr><th></th>${viewers.map((v) => `<th class="viewer">${esc(v)}</th>`).join('')}</tr>`;
  const body = (views.length ? views : ['-']).map((view) => {
    const cells = viewers.map((v) => find(v, view));
    const imageRow = (kind, label) => `<tr><th>${esc(view)}<br><small>${label}</small></th>${cells.map((r) => `<td>${r && r.view !== '-' ? img(r[kind]) : ''}</td>`).join('')}</tr>`;
    const verdicts = `<tr><th></th>${cells.map((r) => `<td class="nums ${r ? esc(r.status) : ''}">${r ? nums(r) : ''}</td>`).join('')}</tr>`;
    return imageRow('original', 'original') + imageRow('baked', 'baked') + imageRow('diag', 'detector') + verdicts;
  }).join('\n');
  return `<!doctype html><html><head><meta charset="utf-8"><style>
    body { font: 12px 'DejaVu Sans', sans-serif; margin: 8px; background: #fff; color: #111; width: max-content; }
    h1 { font-size: 16px; margin: 0 0 2px; } p { margin: 0 0 6px; color: #444; max-width: 1400px; }
    table { border-collapse: collapse; } td, th { border: 1px solid #ccc; padding: 2px; vertical-align: top; }
    th { text-align: left; width: 84px; } th.viewer { text-align: center; width: auto; }
    td.nums { max-width: 256px; font-size: 11px; } img { display: block; image-rendering: pixelated; max-width: 384px; }
    td.pass b, td.rejected b { color: #080; } td.fail b { color: #c00; } td.excluded b, td.xpass b { color: #a60; }
  </style></head><body><h1>${esc(title)}</h1><p>${esc(subtitle)}</p>
  <table>${head}${body}</table></body></html>`;
}
