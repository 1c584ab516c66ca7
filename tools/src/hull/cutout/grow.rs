//! Growing a cutout's mask by the outline width (exactly, with distance transforms), at most
//! a share of each feature's own local thickness, so that a card's hull follows the alpha
//! contour with a line that fits every strand.

use super::AlphaMap;

/// Squared Euclidean distance transform in one dimension (Felzenszwalb and Huttenlocher,
/// the lower envelope of parabolas): on return, `f[q]` is the least of `f[p]` plus the squared
/// distance from p to q (with `f` 0 at seeds and [`FAR`] elsewhere, the squared distance to
/// the nearest seed; it is exact for any values). `v`, `z` and `out` are scratch (`z` one
/// longer).
///
/// Distances along the line are scaled by `scale` (texels of an axis stretched to a common
/// unit), so that two passes give an elliptical distance.
fn edt_1d(f: &mut [f64], v: &mut [usize], z: &mut [f64], out: &mut [f64], scale: f64) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let s2 = scale * scale;
    let meet = |f: &[f64], q: usize, p: usize| {
        ((f[q] + s2 * (q * q) as f64) - (f[p] + s2 * (p * p) as f64))
            / (2.0 * s2 * (q as f64 - p as f64))
    };
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s = meet(f, q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = meet(f, q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = s2 * d * d + f[v[k]];
    }
    f.copy_from_slice(out);
}

/// [`edt_1d`] for a line whose every value is 0 (a seed) or [`FAR`]: the squared distance to
/// the nearest seed, by one sweep each way instead of the envelope (the same values; a line
/// without a seed stays at [`FAR`]). `previous` is scratch.
fn seed_distances_1d(f: &mut [f64], previous: &mut [usize], scale: f64) {
    let s2 = scale * scale;
    let mut seed = usize::MAX;
    for (q, p) in previous.iter_mut().enumerate().take(f.len()) {
        if f[q] == 0.0 {
            seed = q;
        }
        *p = seed;
    }
    let mut next = usize::MAX;
    for q in (0..f.len()).rev() {
        if f[q] == 0.0 {
            next = q;
        }
        let before = q
            .checked_sub(previous[q])
            .filter(|_| previous[q] != usize::MAX);
        let after = next.checked_sub(q).filter(|_| next != usize::MAX);
        if let Some(d) = before.into_iter().chain(after).min() {
            let d = d as f64;
            // As edt_1d computes it, so that both give the same bits.
            f[q] = s2 * d * d + 0.0;
        }
    }
}

/// "No seed here" for [`edt_1d`]: far beyond any squared distance in an image, and small
/// enough that differences of such values stay exact next to squared texel indices.
const FAR: f64 = 1e18;

/// The mask of the texels whose alpha is at least `threshold` (0..=255), grown by `radius`
/// texels along x and y (an ellipse: texels need not be square on the surface): 255 inside,
/// 0 outside. Tiles wrap around where `repeat` says so, and clamp to the edge otherwise.
///
/// Cost: an exact distance transform, O(texels) time, over the image padded by `radius`.
pub fn grow(map: &AlphaMap, threshold: u8, radius: [f32; 2], repeat: [bool; 2]) -> Vec<u8> {
    let seeds: Vec<bool> = map.alpha.iter().map(|&a| a >= threshold).collect();
    let mut scratch = Scratch::default();
    grown(&mut scratch, map.width, map.height, &seeds, radius, repeat)
        .into_iter()
        .map(|g| if g { 255 } else { 0 })
        .collect()
}

/// A line at most this many texels wide (along x) is not limited by the local thickness:
/// it is at the mask's own resolution, where a feature's texels are its detail (bilinear
/// filtering and mipmaps blur them anyway). A low-resolution mask (a hair card's strands,
/// one texel wide for their last few rows) keeps its line to the tips.
pub const UNLIMITED_TEXELS: f64 = 4.0;

/// Like [`grow`], but each feature of the cutout (a strand, a wire, a frame one texel wide,
/// the stem of a sign) is grown by at most `frac` times its own local thickness, so that thin
/// features get a thin line, as small parts do, also where they are joined to a big shape
/// (which keeps its full line). The local thickness at a texel is the diameter of the largest
/// disc inside the kept texels that covers it (a strip's width, a disc's diameter), measured
/// with texels `radius[1] / radius[0]` as tall as they are wide, as on the surface.
///
/// Growth radii are quantised to levels: `radius` divided by powers of sqrt(2), down to the
/// nearest texel's distance (a feature that allows less is not grown). For each level g, the kept
/// texels that survive an opening (an erosion, then a dilation) by a disc of diameter g /
/// `frac` are grown by g; the result is the union of the levels and the kept texels. So a
/// texel's line is at most `frac` times its local thickness, and at most 29% less (one level)
/// than that where it is below `radius`; but never less than the widest level of at most
/// [`UNLIMITED_TEXELS`]. `frac` 0 grows every texel by `radius`.
///
/// Cost: exact distance transforms, O(texels) each: one of the cut texels, one per level in
/// use (at most about 2 log2 of the radius in texels, fewer where no feature has that
/// thickness) for its opening, and one for the growth of all levels at once (a distance
/// transform that starts each kept texel at minus its line squared): O(texels x levels) in
/// all, 8 bytes a texel.
pub fn grow_by_local_thickness(
    map: &AlphaMap,
    threshold: u8,
    radius: [f32; 2],
    repeat: [bool; 2],
    frac: f32,
) -> Vec<u8> {
    grow_limited(map, threshold, radius, repeat, frac, UNLIMITED_TEXELS)
}

/// The most a grown mask's contour may stray from the exact one, as a fraction of the line,
/// where [`grow_at_line_resolution`] coarsens it (half the coarse texel, less half a texel).
pub const COARSE_ERROR: f64 = 0.125;

/// A mask grown as [`grow_by_local_thickness`] does, at the resolution the line needs rather
/// than the image's own: on a grid `k` times coarser (`k` a power of two that divides both
/// sides), as coarse as keeps the contour within [`COARSE_ERROR`] of the line. A coarse texel
/// is kept where any texel of its block is (so the hull still covers the body) and grows by
/// the line less the half block its kept texels lie within, on average; the floor of
/// [`UNLIMITED_TEXELS`] stays in the image's own texels (one coarse texel where that is finer
/// than the grid). Returns the mask and its size.
///
/// Cost: one read of the image, then [`grow_by_local_thickness`] over k^2 fewer texels.
pub fn grow_at_line_resolution(
    map: &AlphaMap,
    threshold: u8,
    radius: [f32; 2],
    repeat: [bool; 2],
    frac: f32,
) -> AlphaMap {
    let k = coarsening(map.width, map.height, radius);
    if k == 1 {
        let alpha = grow_by_local_thickness(map, threshold, radius, repeat, frac);
        return AlphaMap { alpha, ..*map };
    }
    let coarse = pooled(map, k);
    let kf = k as f32;
    let radius = radius.map(|r| (r - (kf - 1.0) / 2.0) / kf);
    let unlimited = UNLIMITED_TEXELS / f64::from(k);
    let alpha = grow_limited(&coarse, threshold, radius, repeat, frac, unlimited);
    AlphaMap { alpha, ..coarse }
}

/// How much coarser than a `width` x `height` image a mask grown by `radius` texels may be:
/// the largest power of two `k` dividing both sides whose half block, less half a texel,
/// ((k - 1) / 2 texels, the most a kept texel lies from its block's centre) is within
/// [`COARSE_ERROR`] of the line (along its narrower axis).
fn coarsening(width: u32, height: u32, radius: [f32; 2]) -> u32 {
    let line = f64::from(radius[0].min(radius[1]));
    if !line.is_finite() || line <= 0.0 || width == 0 || height == 0 {
        return 1;
    }
    let mut k = 1u32;
    while k < 1 << 10
        && width.is_multiple_of(2 * k)
        && height.is_multiple_of(2 * k)
        && f64::from(2 * k - 1) / 2.0 <= COARSE_ERROR * line
    {
        k *= 2;
    }
    k
}

/// The image with each `k` x `k` block taken as one texel of its greatest alpha.
fn pooled(map: &AlphaMap, k: u32) -> AlphaMap {
    let (w, k) = (map.width as usize, k as usize);
    let (cw, ch) = (w / k, map.height as usize / k);
    let mut alpha = vec![0u8; cw * ch];
    for (y, row) in map.alpha.chunks_exact(w).enumerate() {
        let out = &mut alpha[(y / k) * cw..(y / k + 1) * cw];
        for (o, block) in out.iter_mut().zip(row.chunks_exact(k)) {
            *o = block.iter().fold(*o, |m, &a| m.max(a));
        }
    }
    AlphaMap {
        width: cw as u32,
        height: ch as u32,
        alpha,
    }
}

/// [`grow_by_local_thickness`] with the floor at `unlimited` texels of `map`.
fn grow_limited(
    map: &AlphaMap,
    threshold: u8,
    radius: [f32; 2],
    repeat: [bool; 2],
    frac: f32,
    unlimited: f64,
) -> Vec<u8> {
    if frac.is_nan() || frac <= 0.0 {
        return grow(map, threshold, radius, repeat);
    }
    let (w, h) = (map.width as usize, map.height as usize);
    let kept: Vec<bool> = map.alpha.iter().map(|&a| a >= threshold).collect();
    let mut out: Vec<u8> = kept.iter().map(|&k| if k { 255 } else { 0 }).collect();
    let rx = f64::from(radius[0]);
    if w == 0 || h == 0 || rx.is_nan() || rx <= 0.0 || radius[1].is_nan() || radius[1] <= 0.0 {
        return out;
    }
    // Distances are measured in texels along x; a texel is `sy` of those tall.
    let sy = rx / f64::from(radius[1]);
    // Texel centres meet a disc one texel wider than the shape it fits in (the centres of
    // a strip W texels wide lie within (W + 1) / 2 of a cut texel's centre): an opening by
    // a disc of diameter D keeps the features at least D - 1 texels thick; its radius is
    // widened by half a texel (along the coarser axis, so that no feature grows more).
    let levels = growth_levels(rx, sy, frac);
    let Some(&(_, widest)) = levels.first() else {
        return out;
    };
    if rx <= unlimited {
        return grow(map, threshold, radius, repeat);
    }
    // The squared distance of every texel to the nearest cut one, up to the widest disc.
    let reach = widest + 1.0;
    let mut scratch = Scratch::default();
    scratch.start.clear();
    scratch
        .start
        .extend(kept.iter().map(|&k| if k { FAR } else { 0.0 }));
    squared_distances(
        &mut scratch,
        map.width,
        map.height,
        [1.0, sy],
        [reach, reach / sy],
        repeat,
        None,
    );
    let to_cut = std::mem::take(&mut scratch.result);
    // Per kept texel, the line it allows: the radius of the widest level whose opening
    // covers it, and at least the widest level of at most `unlimited` (on a coarse grid,
    // where that can be under the least level, one texel: the finest line it can draw).
    let floor = levels
        .iter()
        .map(|l| l.0)
        .find(|&g| g <= unlimited * (1.0 + 1e-9))
        .unwrap_or(unlimited.max(1.0));
    let tolerance = 1e-9 * rx * rx; // texels exactly a line away are inside
    let line_reach = Reach {
        floor,
        sy,
        tolerance,
    };
    let (growth, lines) = allowed_growth(&mut scratch, map, &to_cut, &levels, line_reach, repeat);
    // Every texel within its line of a kept texel: the least of |x - c|^2 - growth(c)^2 over
    // kept texels c is at most 0, one distance transform for all levels (it takes any
    // values at the seeds).
    scratch.start.clear();
    scratch
        .start
        .extend(kept.iter().zip(&growth).map(|(&k, &g)| {
            if k {
                let g = lines[usize::from(g)];
                -g * g
            } else {
                FAR
            }
        }));
    squared_distances(
        &mut scratch,
        map.width,
        map.height,
        [1.0, sy],
        [rx, rx / sy],
        repeat,
        None,
    );
    for (o, &d) in out.iter_mut().zip(&scratch.result) {
        if d <= tolerance {
            *o = 255;
        }
    }
    out
}

/// The growth levels of [`grow_by_local_thickness`] for a line of `rx` texels along x, with
/// texels `sy` of those tall: each level's growth radius (`rx` over powers of sqrt(2), down to
/// the nearest texel's distance) and the radius of the disc whose opening allows it.
fn growth_levels(rx: f64, sy: f64, frac: f32) -> Vec<(f64, f64)> {
    // Texel centres meet a disc one texel wider than the shape it fits in (the centres of
    // a strip W texels wide lie within (W + 1) / 2 of a cut texel's centre): an opening by
    // a disc of diameter D keeps the features at least D - 1 texels thick; its radius is
    // widened by half a texel (along the coarser axis, so that no feature grows more).
    let half = 0.5 * sy.max(1.0);
    (0..)
        .map(|k| rx * std::f64::consts::FRAC_1_SQRT_2.powi(k))
        // A line shorter than the nearest texel grows nothing.
        .take_while(|&g| g >= sy.min(1.0))
        .take(64)
        .map(|g| (g, g / (2.0 * f64::from(frac)) + half))
        .collect()
}

/// Per texel, the growth its feature allows: the radius of the widest level (above `floor`,
/// which every texel keeps) whose opening covers it, as an index into the radii returned with
/// it (a byte a texel, not eight). `to_cut` is each texel's squared distance to the nearest
/// cut texel.
fn allowed_growth(
    scratch: &mut Scratch,
    map: &AlphaMap,
    to_cut: &[f64],
    levels: &[(f64, f64)],
    reach: Reach,
    repeat: [bool; 2],
) -> (Vec<u8>, Vec<f64>) {
    let Reach { floor, sy, .. } = reach;
    // Index 0 is the floor; levels (at most 64) follow, narrowest first, so that a wider
    // level's index is larger. A level that reaches the texels the floor does is left out: its
    // opening would change nothing.
    let above: Vec<(f64, f64)> = levels
        .iter()
        .copied()
        .filter(|l| l.0 > floor && !reach.same_as_floor(l.0))
        .collect();
    let lines: Vec<f64> = std::iter::once(floor)
        .chain(above.iter().rev().map(|l| l.0))
        .collect();
    let mut growth = vec![0u8; map.width as usize * map.height as usize];
    let mut previous: Option<Vec<bool>> = None;
    for (i, &(_, disc)) in above.iter().enumerate() {
        let g = (above.len() - i) as u8;
        // The centres of the discs that fit (a cut texel's centre lies further than the
        // disc's radius) ...
        let centres: Vec<bool> = to_cut.iter().map(|&d| d > disc * disc).collect();
        if !centres.contains(&true) || previous.as_ref() == Some(&centres) {
            // Nothing fits, or the same as at the level above, which allows more.
            previous = Some(centres);
            continue;
        }
        // ... and the texels they cover (the opening).
        let opened = grown(
            scratch,
            map.width,
            map.height,
            &centres,
            [disc as f32, (disc / sy) as f32],
            repeat,
        );
        for (t, o) in growth.iter_mut().zip(opened) {
            if o && *t < g {
                *t = g;
            }
        }
        previous = Some(centres);
    }
    (growth, lines)
}

/// How far a line reaches in the growth of all levels at once: its floor, the texels' height
/// `sy` (in texels along x) and the tolerance of that distance transform.
#[derive(Clone, Copy)]
struct Reach {
    floor: f64,
    sy: f64,
    tolerance: f64,
}

impl Reach {
    /// Whether a line `g` reaches exactly the texel offsets the floor does, by the growth
    /// transform's own arithmetic (the column pass's `(s2 dy) dy + start`, then the row's
    /// `(1 dx) dx + that`, start `-g * g`): on a coarse grid a level can be within a texel
    /// offset of the floor (1.15 against 1 texel).
    fn same_as_floor(self, g: f64) -> bool {
        let s2 = self.sy * self.sy;
        let reaches = |line: f64, dx: f64, dy: f64| {
            (1.0 * dx) * dx + ((s2 * dy) * dy + -line * line) <= self.tolerance
        };
        let (nx, ny) = (g.ceil() as i64 + 1, (g / self.sy).ceil() as i64 + 1);
        (-ny..=ny).all(|dy| {
            (-nx..=nx).all(|dx| {
                let (dx, dy) = (dx as f64, dy as f64);
                reaches(g, dx, dy) == reaches(self.floor, dx, dy)
            })
        })
    }
}

/// The texels within `radius` (an ellipse, in texels along x and y) of a seed.
fn grown(
    scratch: &mut Scratch,
    width: u32,
    height: u32,
    seeds: &[bool],
    radius: [f32; 2],
    repeat: [bool; 2],
) -> Vec<bool> {
    let [rx, ry] = radius.map(|r| f64::from(r.max(1e-3)));
    // Distances are in units of the radius: inside the ellipse is within 1.
    let r2 = 1.0 + 1e-9; // texels exactly a radius away are inside
    scratch.start.clear();
    scratch
        .start
        .extend(seeds.iter().map(|&s| if s { 0.0 } else { FAR }));
    squared_distances(
        scratch,
        width,
        height,
        [1.0 / rx, 1.0 / ry],
        [rx, ry],
        repeat,
        Some(r2),
    );
    scratch.result.iter().map(|&d| d <= r2).collect()
}

/// Into `scratch.result`: the least, over texels c, of `scratch.start[c]` plus the squared
/// distance to c, with one texel `unit[0]` long along x and `unit[1]` along y: with `start` 0
/// at seeds and [`FAR`] elsewhere, the squared distance to the nearest seed. Exact up to
/// `reach` texels along x and y. The image is padded by `reach` on every side (wrapped where
/// `repeat` says so, its edge texels repeated otherwise), so that distances cross the edges as
/// the sampler does; a reach beyond the image size adds nothing more.
///
/// Cost: two passes of [`edt_1d`], O(texels) time, over the padded image (the second only
/// over the image's own rows). Lines are taken [`LINES`] at a time, so that each pass reads
/// and writes whole cache lines, and blocks of lines run in parallel (each line is computed
/// alone, so the result does not depend on the threads). With `within` (a squared distance),
/// only whether each texel is within it is asked: the result is 0 there and [`FAR`]
/// elsewhere, and the second pass marks runs ([`within_1d`]) instead.
fn squared_distances(
    scratch: &mut Scratch,
    width: u32,
    height: u32,
    unit: [f64; 2],
    reach: [f64; 2],
    repeat: [bool; 2],
    within: Option<f64>,
) {
    use rayon::prelude::*;
    let (w, h) = (width as usize, height as usize);
    let Scratch {
        start,
        by_column,
        result,
    } = scratch;
    if w == 0 || h == 0 {
        result.clear();
        return;
    }
    let pad = |r: f64, n: usize| {
        if r.is_finite() && r > 0.0 {
            (r.ceil() as usize).min(n)
        } else {
            0
        }
    };
    let (px, py) = (pad(reach[0], w), pad(reach[1], h));
    let (pw, ph) = (w + 2 * px, h + 2 * py);
    let pick = |c: usize, pad: usize, n: usize, wrap: bool| -> usize {
        let c = c as isize - pad as isize;
        if wrap {
            c.rem_euclid(n as isize) as usize
        } else {
            c.clamp(0, n as isize - 1) as usize
        }
    };
    let rows: Vec<usize> = (0..ph).map(|y| pick(y, py, h, repeat[1])).collect();
    let columns: Vec<usize> = (0..pw).map(|x| pick(x, px, w, repeat[0])).collect();
    let line_scratch = |n: usize| (vec![0usize; n], vec![0.0f64; n + 1], vec![0.0f64; n]);
    // First pass, along y: the padded image by columns, LINES columns to a block.
    // Every value is written below: resizing only fills what the buffer has not held yet.
    by_column.resize(pw * ph, 0.0);
    by_column
        .par_chunks_mut(ph * LINES)
        .enumerate()
        .for_each(|(block, out)| {
            let x0 = block * LINES;
            let lines = out.len() / ph;
            // Whether each column holds only seeds and FAR (the common case: a mask).
            let mut binary = [true; LINES];
            for (y, &ys) in rows.iter().enumerate() {
                let row = &start[ys * w..(ys + 1) * w];
                for b in 0..lines {
                    let value = row[columns[x0 + b]];
                    binary[b] &= value == 0.0 || value == FAR;
                    out[b * ph + y] = value;
                }
            }
            let (mut v, mut z, mut tmp) = line_scratch(ph);
            for (b, column) in out.chunks_mut(ph).enumerate() {
                if binary[b] {
                    seed_distances_1d(column, &mut v, unit[1]);
                } else {
                    edt_1d(column, &mut v, &mut z, &mut tmp, unit[1]);
                }
            }
        });
    // Second pass, along x, over the image's own rows only (the padding rows were only
    // there for the first pass), LINES rows to a block.
    result.resize(w * h, 0.0);
    let by_column = &by_column[..];
    result
        .par_chunks_mut(w * LINES)
        .enumerate()
        .for_each(|(block, out)| {
            let y0 = py + block * LINES;
            let lines = out.len() / w;
            let mut line = vec![0.0f64; pw * lines];
            for x in 0..pw {
                let column = &by_column[x * ph + y0..x * ph + y0 + lines];
                for (b, &d) in column.iter().enumerate() {
                    line[b * pw + x] = d;
                }
            }
            if let Some(r2) = within {
                let mut marks = vec![0i32; pw + 1];
                for (b, row) in line.chunks(pw).enumerate() {
                    within_1d(row, &mut marks, unit[0], r2);
                    let mut run = 0;
                    for (x, m) in marks[..px + w].iter().enumerate() {
                        run += m;
                        if x >= px {
                            out[b * w + x - px] = if run > 0 { 0.0 } else { FAR };
                        }
                    }
                }
                return;
            }
            let (mut v, mut z, mut tmp) = line_scratch(pw);
            for (b, row) in line.chunks_mut(pw).enumerate() {
                edt_1d(row, &mut v, &mut z, &mut tmp, unit[0]);
                out[b * w..(b + 1) * w].copy_from_slice(&row[px..px + w]);
            }
        });
}

/// The second pass of [`squared_distances`] where only "within `r2`" is asked: every value `c`
/// of `row` at or under `r2` reaches the places `q` with `(s2 d) d + c <= r2` (d = q - its
/// place, s2 = `scale`^2: [`edt_1d`]'s arithmetic, so that the answer is the same), marked in
/// `marks` as +1 where its run starts and -1 past its end; `marks` is cleared first.
///
/// Cost: one square root per value within reach, instead of the parabola envelope.
fn within_1d(row: &[f64], marks: &mut [i32], scale: f64, r2: f64) {
    let s2 = scale * scale;
    marks.fill(0);
    let n = row.len();
    for (x, &c) in row.iter().enumerate() {
        if c.is_nan() || c > r2 {
            continue;
        }
        let inside = |d: f64| (s2 * d) * d + c <= r2;
        let mut d = ((r2 - c) / s2).max(0.0).sqrt().floor().min(n as f64);
        while d > 0.0 && !inside(d) {
            d -= 1.0;
        }
        while d < n as f64 && inside(d + 1.0) {
            d += 1.0;
        }
        let d = d as usize;
        marks[x.saturating_sub(d)] += 1;
        marks[(x + d + 1).min(n)] -= 1;
    }
}

/// The buffers of [`squared_distances`], kept across the transforms of one mask: reused,
/// their pages are touched once rather than mapped afresh for every transform.
#[derive(Default)]
struct Scratch {
    /// The values the transform starts from, one per texel.
    start: Vec<f64>,
    /// The first pass's result over the padded image, by columns.
    by_column: Vec<f64>,
    /// The transform, one value per texel.
    result: Vec<f64>,
}

/// Lines per block in [`squared_distances`]: 8 f64 are one 64-byte cache line.
const LINES: usize = 16;

#[cfg(test)]
mod tests {
    use super::*;

    fn disk_map(size: u32, r: f32) -> AlphaMap {
        let c = size as f32 / 2.0;
        let alpha = (0..size * size)
            .map(|i| {
                let (x, y) = ((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
                if (x - c).hypot(y - c) <= r { 255 } else { 0 }
            })
            .collect();
        AlphaMap {
            width: size,
            height: size,
            alpha,
        }
    }

    #[test]
    fn growing_a_disk_gives_a_bigger_disk() {
        let map = disk_map(64, 10.0);
        let grown = grow(&map, 128, [5.0; 2], [false; 2]);
        let area = grown.iter().filter(|&&a| a == 255).count() as f32;
        let expected = std::f32::consts::PI * 15.0 * 15.0;
        assert!(
            (area - expected).abs() / expected < 0.06,
            "{area} vs {expected}"
        );
        // Everything of the original is kept.
        for (g, a) in grown.iter().zip(&map.alpha) {
            assert!(*a == 0 || *g == 255);
        }
    }

    #[test]
    fn growth_is_elliptical_for_stretched_texels() {
        let mut map = AlphaMap {
            width: 32,
            height: 32,
            alpha: vec![0; 1024],
        };
        map.alpha[16 * 32 + 16] = 255;
        let grown = grow(&map, 128, [6.0, 2.0], [false; 2]);
        assert_eq!(grown[16 * 32 + 22], 255, "6 along x");
        assert_eq!(grown[16 * 32 + 23], 0);
        assert_eq!(grown[18 * 32 + 16], 255, "2 along y");
        assert_eq!(grown[19 * 32 + 16], 0);
    }

    #[test]
    fn growth_wraps_on_repeating_textures_only() {
        let mut map = AlphaMap {
            width: 16,
            height: 16,
            alpha: vec![0; 256],
        };
        map.alpha[8 * 16] = 255; // x = 0, y = 8
        let wrapped = grow(&map, 128, [2.0; 2], [true, true]);
        let clamped = grow(&map, 128, [2.0; 2], [false, false]);
        assert_eq!(wrapped[8 * 16 + 15], 255, "wraps to the right edge");
        assert_eq!(clamped[8 * 16 + 15], 0);
        assert_eq!(clamped[8 * 16 + 2], 255);
    }

    #[test]
    fn thin_shapes_grow_less_than_thick_ones() {
        // A disc of radius 10 and a wire one texel wide, 14 texels from it.
        let mut map = disk_map(64, 10.0);
        for y in 4..60 {
            map.alpha[y * 64 + 56] = 255;
        }
        let plain = grow(&map, 128, [7.0; 2], [false; 2]);
        let shaped = grow_by_local_thickness(&map, 128, [7.0; 2], [false; 2], 0.5);
        // The disc (20 across) keeps the full radius of 7 ...
        assert_eq!(shaped[32 * 64 + 32 + 16], 255);
        assert_eq!(plain[32 * 64 + 32 + 16], 255);
        assert_eq!(shaped[32 * 64 + 32 + 17], 0);
        // ... the wire (1 thick) grows by the least level, 3.5 (7 / sqrt(2)^2, the widest
        // of at most UNLIMITED_TEXELS), where the plain growth adds 7.
        assert_eq!(plain[30 * 64 + 50], 255);
        assert_eq!(shaped[30 * 64 + 50], 0);
        assert_eq!(shaped[30 * 64 + 53], 255);
        // frac 0: every shape by the radius; and a line of at most UNLIMITED_TEXELS is the
        // mask's own resolution, not limited.
        assert_eq!(
            grow_by_local_thickness(&map, 128, [7.0; 2], [false; 2], 0.0),
            plain
        );
        assert_eq!(
            grow_by_local_thickness(&map, 128, [3.5; 2], [false; 2], 0.5),
            grow(&map, 128, [3.5; 2], [false; 2])
        );
    }

    /// The kept texels of `grown` in row `y` (as x ranges).
    fn row(grown: &[u8], size: usize, y: usize) -> Vec<usize> {
        (0..size).filter(|&x| grown[y * size + x] == 255).collect()
    }

    #[test]
    fn a_wire_joined_to_a_square_grows_by_its_own_thickness() {
        // A square 48 texels across (x and y 8..56) with a wire one texel wide from its
        // right side to x = 120 along row 30, and a stem 14 texels wide hanging below it
        // (x 24..38, down to y = 120).
        let size = 128usize;
        let mut alpha = vec![0u8; size * size];
        for y in 8..56 {
            for x in 8..56 {
                alpha[y * size + x] = 255;
            }
        }
        for x in 56..120 {
            alpha[30 * size + x] = 255;
        }
        for y in 56..120 {
            for x in 24..38 {
                alpha[y * size + x] = 255;
            }
        }
        let map = AlphaMap {
            width: size as u32,
            height: size as u32,
            alpha,
        };
        let radius = 16.0;
        let shaped = grow_by_local_thickness(&map, 128, [radius; 2], [false; 2], 0.5);
        let plain = grow(&map, 128, [radius; 2], [false; 2]);
        // The square grows by the full radius, as in the plain growth: along row 36 (away
        // from the wire and from the corners, which the opening rounds) from the image's
        // edge to x = 71.
        assert_eq!(row(&shaped, size, 36), (0..72).collect::<Vec<_>>());
        assert!((0..72).all(|x| plain[36 * size + x] == 255));
        // The wire grows by far less than the radius: by the least level, 4 (16 / sqrt(2)^4),
        // away from the square (at x = 100, rows 26..35 only), where the plain growth adds 16.
        let column = |g: &[u8], x: usize| -> Vec<usize> {
            (0..size).filter(|&y| g[y * size + x] == 255).collect()
        };
        assert_eq!(column(&shaped, 100), (26..35).collect::<Vec<_>>());
        assert_eq!(column(&plain, 100), (14..47).collect::<Vec<_>>());
        // The stem (14 thick) by at most half its thickness, 7: its level is 5.66, where the
        // plain growth adds 16.
        assert_eq!(row(&shaped, size, 100), (19..43).collect::<Vec<_>>());
        assert_eq!(row(&plain, size, 100), (8..54).collect::<Vec<_>>());
    }
    #[test]
    fn the_sweep_gives_the_envelope_s_bits_on_seed_lines() {
        // Lines of seeds (0) and FAR, at a unit and a stretched scale: the same values.
        for (n, scale) in [(1usize, 1.0), (7, 1.0), (40, 0.37), (41, 2.5)] {
            for pattern in [0u64, 1, 0b1001, 0x8000_0000_0001, 0x5555_1234_0f0f_0101] {
                let line: Vec<f64> = (0..n)
                    .map(|i| {
                        if pattern >> (i % 64) & 1 == 1 {
                            0.0
                        } else {
                            FAR
                        }
                    })
                    .collect();
                let (mut a, mut b) = (line.clone(), line.clone());
                let (mut v, mut z, mut out) = (vec![0; n], vec![0.0; n + 1], vec![0.0; n]);
                edt_1d(&mut a, &mut v, &mut z, &mut out, scale);
                seed_distances_1d(&mut b, &mut v, scale);
                for (q, (x, y)) in a.iter().zip(&b).enumerate() {
                    if *x < FAR / 2.0 {
                        assert_eq!(x.to_bits(), y.to_bits(), "n {n} q {q} {pattern:x}");
                    } else {
                        assert!(*y >= FAR, "no seed: still far");
                    }
                }
            }
        }
    }

    #[test]
    fn marking_runs_answers_as_the_envelope_does() {
        // Seeds scattered over a 61 x 47 image, grown by ellipses of several radii, wrapped
        // and clamped: "within" by runs and by the values of the full transform agree.
        let (w, h) = (61u32, 47u32);
        let seeds: Vec<bool> = (0..u64::from(w * h))
            .map(|i| i * 2_654_435_761 % 97 < 3)
            .collect();
        for radius in [
            [0.5f32, 0.5],
            [1.0, 1.0],
            [1.2, 3.7],
            [2.9, 2.9],
            [6.3, 1.7],
        ] {
            for repeat in [[false; 2], [true, false], [true; 2]] {
                let mut scratch = Scratch::default();
                let by_runs = grown(&mut scratch, w, h, &seeds, radius, repeat);
                let [rx, ry] = radius.map(f64::from);
                scratch.start.clear();
                scratch
                    .start
                    .extend(seeds.iter().map(|&s| if s { 0.0 } else { FAR }));
                let unit = [1.0 / rx, 1.0 / ry];
                squared_distances(&mut scratch, w, h, unit, [rx, ry], repeat, None);
                let by_values: Vec<bool> =
                    scratch.result.iter().map(|&d| d <= 1.0 + 1e-9).collect();
                assert_eq!(by_runs, by_values, "{radius:?} {repeat:?}");
                assert!(by_runs.iter().any(|&g| !g) && by_runs.iter().filter(|&&g| g).count() > 30);
            }
        }
    }

    #[test]
    fn a_level_that_reaches_the_floor_s_texels_is_known() {
        let reach = |floor, sy| Reach {
            floor,
            sy,
            tolerance: 1e-9,
        };
        // Square texels: nothing lies between 1 and sqrt(2) texels away.
        assert!(reach(1.0, 1.0).same_as_floor(1.15));
        assert!(reach(1.0, 1.0).same_as_floor(1.41));
        assert!(
            !reach(1.0, 1.0).same_as_floor(1.42),
            "(1, 1) is sqrt(2) away"
        );
        // Texels twice as tall: the next offset up is (0, 1), 2 away; then (1, 1), sqrt(5).
        assert!(reach(1.0, 2.0).same_as_floor(1.99));
        assert!(
            !reach(1.0, 2.0).same_as_floor(2.0),
            "exactly a line away is inside"
        );
    }

    #[test]
    fn the_line_s_resolution_is_as_coarse_as_an_eighth_of_the_line_allows() {
        // (k - 1) / 2 <= line / 8, k a power of two dividing both sides.
        assert_eq!(coarsening(2048, 2048, [14.5; 2]), 4);
        assert_eq!(coarsening(2048, 2048, [23.0; 2]), 4);
        assert_eq!(coarsening(2048, 2048, [60.0; 2]), 16);
        assert_eq!(coarsening(2048, 2048, [3.9; 2]), 1);
        // The narrower axis decides, and the sides must divide.
        assert_eq!(coarsening(2048, 2048, [60.0, 14.5]), 4);
        assert_eq!(coarsening(2050, 2048, [60.0; 2]), 2);
        assert_eq!(coarsening(2047, 2048, [60.0; 2]), 1);
        assert_eq!(coarsening(64, 64, [f32::NAN; 2]), 1);
        assert_eq!(
            coarsening(0, 2048, [60.0; 2]),
            1,
            "an empty image is not pooled"
        );
    }

    #[test]
    fn a_coarse_mask_covers_the_body_and_keeps_the_line_within_its_error() {
        // A disc of radius 200 texels and a wire 2 texels wide in a 1024 image, the line
        // 40 texels: grown on a grid 8 times coarser.
        let size = 1024u32;
        let mut map = disk_map(size, 200.0);
        for y in 100..900 {
            for x in 800..802 {
                map.alpha[y * size as usize + x] = 255;
            }
        }
        let line = 40.0f32;
        let coarse = grow_at_line_resolution(&map, 128, [line; 2], [false; 2], 0.5);
        let k = size / coarse.width;
        assert_eq!((k, coarse.height), (8, size / 8));
        let at = |x: u32, y: u32| coarse.alpha[((y / k) * coarse.width + x / k) as usize];
        // Every kept texel is under the coarse mask.
        for y in 0..size {
            for x in 0..size {
                if map.alpha[(y * size + x) as usize] >= 128 {
                    assert_eq!(at(x, y), 255, "({x}, {y})");
                }
            }
        }
        // Along the disc's radius (the wire is far), the mask ends within the error of the
        // exact line: 200 + 40 from the centre, give or take an eighth of the line and the
        // sampling of the coarse texel.
        let c = size / 2;
        let reach = (c..size).take_while(|&x| at(x, c) == 255).count() as f32;
        let exact = 200.0 + line;
        let slack = COARSE_ERROR as f32 * line + k as f32 / 2.0;
        assert!(
            (reach - exact).abs() <= slack,
            "{reach} vs {exact} +- {slack}"
        );
        // The wire grows by far less than the line, but keeps a line of one coarse texel each
        // side (the floor of UNLIMITED_TEXELS of the image's texels is finer than the grid):
        // its coarse texel and one more each side, 3 coarse texels across.
        let across = (760..850).filter(|&x| at(x, 500) == 255).count() as u32;
        assert_eq!(across, 3 * k, "the wire's band");
        assert!((across as f32) < 2.0 * line);
    }
}
