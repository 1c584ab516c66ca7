// Contact sheets: one PNG per model, laid out as HTML and screenshotted by the same browser.
// Rows: viewer x view. Columns: original, baked, detector overlay (ring green = outline present,
// red = missing; yellow = interior pixels the bake changed), and the numbers.
import { PNG } from 'pngjs';

export function pngBuffer(rgba, width, height) {
  const png = new PNG({ width, height });
  Buffer.from(rgba.buffer, rgba.byteOffset, rgba.byteLength).copy(png.data);
  return PNG.sync.write(png);
}

export function readPng(buf) {
  const png = PNG.sync.read(buf);
  return { rgba: new Uint8Array(png.data.buffer, png.data.byteOffset, png.data.byteLength), width: png.width, height: png.height };
}

const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' })[c]);
const pct = (x) => `${(x * 100).toFixed(1)}%`;

/**
 * rows: [{ viewer, view, original: pngBuf, baked: pngBuf, diag: pngBuf, result, status, note }]
 */
export function sheetHtml(title, subtitle, rows) {
  const img = (buf) => (buf ? `<img src="data:image/png;base64,${buf.toString('base64')}">` : '<div class="none">not rendered</div>');
  const body = rows.map((r) => {
    const m = r.result;
    const nums = m
      ? `coverage ${m.coverage.toFixed(3)}<br>gaps ${m.gaps}${m.gaps ? ` (longest ${m.longestGap} px)` : ''}<br>interior changed ${pct(m.interiorChanged)}<br>rim ${m.rimPx.toFixed(1)} px`
      : '';
    return `<tr class="${esc(r.status)}"><th>${esc(r.viewer)}<br><small>${esc(r.view)}</small></th>
      <td>${img(r.original)}</td><td>${img(r.baked)}</td><td>${img(r.diag)}</td>
      <td class="nums"><b>${esc(r.status.toUpperCase())}</b><br>${nums}${r.note ? `<br><i>${esc(r.note)}</i>` : ''}</td></tr>`;
  }).join('\n');
  return `<!doctype html><html><head><meta charset="utf-8"><style>
    body { font: 13px 'DejaVu Sans', sans-serif; margin: 8px; background: #fff; color: #111; width: max-content; }
    h1 { font-size: 16px; margin: 0 0 2px; } p { margin: 0 0 6px; color: #444; max-width: 1060px; }
    table { border-collapse: collapse; } td, th { border: 1px solid #ccc; padding: 3px; vertical-align: middle; }
    th { text-align: left; width: 90px; } .nums { width: 190px; } img { display: block; image-rendering: pixelated; }
    .none { width: 128px; text-align: center; color: #888; }
    tr.pass .nums b { color: #080; } tr.fail .nums b { color: #c00; } tr.rejected .nums b { color: #080; }
    tr.excluded .nums b, tr.xpass .nums b { color: #a60; }
    thead th { text-align: center; width: auto; }
  </style></head><body><h1>${esc(title)}</h1><p>${esc(subtitle)}</p>
  <table><thead><tr><th></th><th>original</th><th>baked</th><th>detector</th><th></th></tr></thead>${body}</table></body></html>`;
}
