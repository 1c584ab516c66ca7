// The line in pixels in a real viewer: a file baked with `--offset-attribute`, drawn by three.js
// with the README's snippet (page/line-px.mjs), keeps its outline's width in pixels from the
// suite's camera and from three times as far, where the baked (world-width) line thins to a
// third. Each model passes when the ring is closed at both distances (the detector's coverage
// and gaps) and its mean width in pixels differs by at most 1 px between them.

/** The width the snippet is asked for, in pixels (the suite's rims are 2-4 px). */
export const LINE_PX = 3;
/** The models checked: a smooth solid, a hard-edged robot of several parts, a skinned fox. */
export const LINE_PX_MODELS = ['assets/knot', 'assets/robot', 'Fox'];
/** The camera distances, as factors of the suite's framing distance. */
export const LINE_PX_ZOOMS = [1, 3];

/** `cam` moved `f` times as far from its target (near and far planes with it). */
function zoomed(cam, f, box) {
  const r = Math.hypot(...[0, 1, 2].map((k) => box.max[k] - box.min[k])) / 2;
  const position = cam.position.map((x, k) => cam.target[k] + (x - cam.target[k]) * f);
  const dist = Math.hypot(...position.map((x, k) => x - cam.target[k]));
  return { ...cam, name: `${cam.name} x${f}`, position, near: Math.max(dist - r * 1.6, dist * 0.02), far: dist + r * 1.6 };
}

/**
 * Bakes and renders every model of `cases` named in LINE_PX_MODELS (already framed: `box`,
 * `cams`) and returns one row per model and zoom: { model, zoom, coverage, gaps, rimPx,
 * bakedRimPx, pass, note }, the rows of a model sharing its verdict.
 */
export async function checkLinePx({ page, server, cases, celhull, run, detect, backgrounds, config }) {
  const rows = [];
  const decode = (img) => ({ rgba: new Uint8Array(Buffer.from(img.rgba, 'base64')), width: img.width, height: img.height });
  for (const m of cases.filter((c) => c.kind === 'model' && LINE_PX_MODELS.includes(c.name) && c.box && !c.error)) {
    const baked = `${m.dir}/offsets.glb`;
    const r = run(celhull, ['bake', m.file, '-o', baked, '--offset-attribute', '--width-frac', String(m.widthFrac), '--config', config, '-q']);
    if (!r.ok) {
      rows.push({ model: m.name, zoom: '-', pass: false, note: `celhull bake --offset-attribute exited ${r.status}: ${r.msg.split('\n')[0]}` });
      continue;
    }
    await page.evaluate((n) => window.conformance.setSize(n), m.size);
    const cams = LINE_PX_ZOOMS.map((f) => zoomed(m.cams[0], f, m.box));
    const original = await page.evaluate(([u, c, b]) => window.conformance.render('three', u, c, b, []), [server.urlOf(m.original), cams, backgrounds]);
    const plain = await page.evaluate(([u, c, b]) => window.conformance.render('three', u, c, b, []), [server.urlOf(baked), cams, [backgrounds[0]]]);
    const px = await page.evaluate(([u, c, b, n]) => window.conformance.renderLinePx(u, c, b, n), [server.urlOf(baked), cams, [backgrounds[0]], LINE_PX]);
    const measured = cams.map((cam, i) => {
      const [a, b] = original[i].map(decode);
      const on = (img) => detect({ origA: a.rgba, origB: b.rgba, baked: decode(img).rgba, width: a.width, height: a.height, fovDeg: cam.fov });
      const withSnippet = on(px[i][0]);
      return { zoom: LINE_PX_ZOOMS[i], coverage: withSnippet.coverage, gaps: withSnippet.gaps, rimPx: withSnippet.rimPx, bakedRimPx: on(plain[i][0]).rimPx };
    });
    const closed = measured.every((x) => x.coverage >= 0.95 && x.gaps === 0);
    const spread = Math.max(...measured.map((x) => x.rimPx)) - Math.min(...measured.map((x) => x.rimPx));
    const pass = closed && spread <= 1;
    const note = pass
      ? `closed at both distances; the width in pixels moves by ${spread.toFixed(2)} px`
      : `${closed ? '' : 'the ring is not closed; '}${spread > 1 ? `the width in pixels moves by ${spread.toFixed(2)} px (more than 1)` : ''}`;
    for (const x of measured) rows.push({ model: m.name, ...x, pass, note });
  }
  return rows;
}
