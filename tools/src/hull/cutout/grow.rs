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
    grown(map.width, map.height, &seeds, radius, repeat)
        .into_iter()
        .map(|g| if g { 255 } else { 0 })
        .collect()
}

/// The resolution a grown mask is made at: the line is at least this many texels wide there
/// (masks whose line is wider are pooled down by powers of two), so the work is in proportion
/// to the texels the line needs, not to the image's own: a 2048² mask with a 100-texel line is
/// grown at 256², where the line is 12.5 texels (its outer edge within half of one of those,
/// a 16th of the line, of where it would be at full resolution; bilinear filtering smooths it).
pub const LINE_TEXELS: f64 = 8.0;

/// The thinnest line a feature is grown by, in texels of the working resolution (see
/// [`LINE_TEXELS`]): at least one texel, the finest detail the mask can draw, and at least
/// [`FLOOR_SHARE`] of the line. A stem thinner than the line allows thins with its own size
/// down to it; a strand's tip, which tapers to nothing, keeps this line to its end.
pub const FLOOR_TEXELS: f64 = 1.0;

/// The floor as a share of the line (see [`FLOOR_TEXELS`]). One texel alone is a sixteenth of a
/// line pooled to 16 texels: a hair strand's tip then loses its line to the eye. A quarter keeps
/// a line there, and still lets a stem half a line wide (4 texels under a line of 8) thin to
/// its own size (half its width, with the default share of 0.5); only stems thinner than that
/// keep a quarter of the line.
pub const FLOOR_SHARE: f64 = 0.25;

/// A grown cutout mask, at its working resolution (see [`LINE_TEXELS`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrownMask {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// 255 inside, 0 outside, rows top first.
    pub mask: Vec<u8>,
}

/// The power of two (dividing both sides) a mask of `width` x `height` with a line of
/// `radius` texels is pooled down by, so that the line stays at least [`LINE_TEXELS`] wide.
pub fn working_scale(width: u32, height: u32, radius: [f32; 2]) -> u32 {
    let least = f64::from(radius[0].min(radius[1]));
    let mut k = 1u32;
    while least.is_finite()
        && f64::from(k * 2) * LINE_TEXELS <= least
        && width.is_multiple_of(k * 2)
        && height.is_multiple_of(k * 2)
    {
        k *= 2;
    }
    k
}

/// The kept texels (alpha at least `threshold`) of `map`, pooled by `k`: a working texel is
/// kept where any of its k x k texels is, so the pooled mask holds all of the body's.
fn pooled(map: &AlphaMap, threshold: u8, k: u32) -> (u32, u32, Vec<bool>) {
    let (w, h) = (map.width / k, map.height / k);
    let mut kept = vec![false; (w * h) as usize];
    for y in 0..map.height {
        let row = &map.alpha[(y * map.width) as usize..((y + 1) * map.width) as usize];
        let out = ((y / k) * w) as usize;
        for (x, &a) in row.iter().enumerate() {
            if a >= threshold {
                kept[out + x / k as usize] = true;
            }
        }
    }
    (w, h, kept)
}

/// The mask of `map`'s kept texels grown by the line of `radius` texels (x and y), each
/// feature by at most `frac` of its own local thickness (see [`grow_by_local_thickness`]), at
/// the resolution the line needs ([`working_scale`]). `frac` 0: every texel by `radius`.
pub fn grow_mask(
    map: &AlphaMap,
    threshold: u8,
    radius: [f32; 2],
    repeat: [bool; 2],
    frac: f32,
) -> GrownMask {
    let k = working_scale(map.width, map.height, radius);
    let (width, height, kept) = pooled(map, threshold, k);
    let radius = radius.map(|r| r / k as f32);
    let alpha: Vec<u8> = kept.iter().map(|&k| if k { 255 } else { 0 }).collect();
    let working = AlphaMap {
        width,
        height,
        alpha,
    };
    GrownMask {
        width,
        height,
        mask: grow_by_local_thickness(&working, 255, radius, repeat, frac),
    }
}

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
/// than that where it is below `radius`; but never less than the narrowest level of at least
/// the floor ([`FLOOR_TEXELS`], [`FLOOR_SHARE`]). `frac` 0 grows every texel by `radius`.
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
    let levels = growth_levels(rx, sy, frac);
    let Some(&(_, widest)) = levels.first() else {
        return out;
    };
    // The squared distance of every texel to the nearest cut one, up to the widest disc.
    let cut: Vec<bool> = kept.iter().map(|&k| !k).collect();
    let reach = widest + 1.0;
    let to_cut = squared_distances(
        map.width,
        map.height,
        &cut.iter()
            .map(|&c| if c { 0.0 } else { FAR })
            .collect::<Vec<_>>(),
        [1.0, sy],
        [reach, reach / sy],
        repeat,
    );
    // Per kept texel, the line it allows: the radius of the widest level whose opening
    // covers it, and at least the narrowest level of at least the floor.
    let least = FLOOR_TEXELS.max(FLOOR_SHARE * rx);
    let floor = levels
        .iter()
        .rev()
        .map(|l| l.0)
        .find(|&g| g >= least * (1.0 - 1e-9))
        .unwrap_or(rx);
    let growth = allowed_growth(map, &to_cut, &levels, floor, sy, repeat);
    // Every texel within its line of a kept texel: the least of |x - c|^2 - growth(c)^2 over
    // kept texels c is at most 0, one distance transform for all levels (it takes any
    // values at the seeds).
    let start: Vec<f64> = kept
        .iter()
        .zip(&growth)
        .map(|(&k, &g)| if k { -g * g } else { FAR })
        .collect();
    let power = squared_distances(
        map.width,
        map.height,
        &start,
        [1.0, sy],
        [rx, rx / sy],
        repeat,
    );
    let tolerance = 1e-9 * rx * rx; // texels exactly a line away are inside
    for (o, d) in out.iter_mut().zip(power) {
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
/// which every texel keeps) whose opening covers it. `to_cut` is each texel's squared
/// distance to the nearest cut texel.
fn allowed_growth(
    map: &AlphaMap,
    to_cut: &[f64],
    levels: &[(f64, f64)],
    floor: f64,
    sy: f64,
    repeat: [bool; 2],
) -> Vec<f64> {
    let mut growth = vec![floor; map.width as usize * map.height as usize];
    let mut previous: Option<Vec<bool>> = None;
    for &(g, disc) in levels.iter().filter(|l| l.0 > floor) {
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
    growth
}

/// The texels within `radius` (an ellipse, in texels along x and y) of a seed.
fn grown(
    width: u32,
    height: u32,
    seeds: &[bool],
    radius: [f32; 2],
    repeat: [bool; 2],
) -> Vec<bool> {
    let [rx, ry] = radius.map(|r| f64::from(r.max(1e-3)));
    // Distances are in units of the radius: inside the ellipse is within 1.
    let r2 = 1.0 + 1e-9; // texels exactly a radius away are inside
    let start: Vec<f64> = seeds.iter().map(|&s| if s { 0.0 } else { FAR }).collect();
    squared_distances(
        width,
        height,
        &start,
        [1.0 / rx, 1.0 / ry],
        [rx, ry],
        repeat,
    )
    .into_iter()
    .map(|d| d <= r2)
    .collect()
}

/// The least, over texels c, of `start[c]` plus the squared distance to c, with one texel
/// `unit[0]` long along x and `unit[1]` along y: with `start` 0 at seeds and [`FAR`]
/// elsewhere, the squared distance to the nearest seed. Exact up to `reach` texels along x
/// and y. The image is padded by `reach` on every side (wrapped where `repeat`
/// says so, its edge texels repeated otherwise), so that distances cross the edges as the
/// sampler does; a reach beyond the image size adds nothing more.
///
/// Cost: two passes of [`edt_1d`], O(texels) time, over the padded image.
fn squared_distances(
    width: u32,
    height: u32,
    start: &[f64],
    unit: [f64; 2],
    reach: [f64; 2],
    repeat: [bool; 2],
) -> Vec<f64> {
    let (w, h) = (width as usize, height as usize);
    let pad = |r: f64, n: usize| {
        if r.is_finite() && r > 0.0 {
            (r.ceil() as usize).min(n)
        } else {
            0
        }
    };
    let (px, py) = (pad(reach[0], w), pad(reach[1], h));
    let (pw, ph) = (w + 2 * px, h + 2 * py);
    let src = |x: isize, y: isize| -> f64 {
        let pick = |c: isize, n: usize, wrap: bool| -> usize {
            if wrap {
                c.rem_euclid(n as isize) as usize
            } else {
                c.clamp(0, n as isize - 1) as usize
            }
        };
        let xs = pick(x, w, repeat[0]);
        let ys = pick(y, h, repeat[1]);
        start[ys * w + xs]
    };
    let mut grid = vec![FAR; pw * ph];
    for y in 0..ph {
        for x in 0..pw {
            grid[y * pw + x] = src(x as isize - px as isize, y as isize - py as isize);
        }
    }
    let n = pw.max(ph);
    let (mut f, mut v, mut z, mut out) = (
        vec![0.0f64; n],
        vec![0usize; n],
        vec![0.0f64; n + 1],
        vec![0.0f64; n],
    );
    for x in 0..pw {
        for y in 0..ph {
            f[y] = grid[y * pw + x];
        }
        edt_1d(
            &mut f[..ph],
            &mut v[..ph],
            &mut z[..=ph],
            &mut out[..ph],
            unit[1],
        );
        for y in 0..ph {
            grid[y * pw + x] = f[y];
        }
    }
    for y in 0..ph {
        let row = &mut grid[y * pw..(y + 1) * pw];
        f[..pw].copy_from_slice(row);
        edt_1d(
            &mut f[..pw],
            &mut v[..pw],
            &mut z[..=pw],
            &mut out[..pw],
            unit[0],
        );
        row.copy_from_slice(&f[..pw]);
    }
    let mut cropped = Vec::with_capacity(w * h);
    for y in 0..h {
        cropped.extend_from_slice(&grid[(y + py) * pw + px..(y + py) * pw + px + w]);
    }
    cropped
}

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
        // ... the wire (1 thick) grows by the floor, a quarter of the line, 1.75 (7 /
        // sqrt(2)^4), where the plain growth adds 7.
        assert_eq!(plain[30 * 64 + 50], 255);
        assert_eq!(shaped[30 * 64 + 54], 0);
        assert_eq!(shaped[30 * 64 + 55], 255);
        // frac 0: every shape by the radius.
        assert_eq!(
            grow_by_local_thickness(&map, 128, [7.0; 2], [false; 2], 0.0),
            plain
        );
        // A line of a few texels is limited too (the old rule left lines of 4 texels or less
        // alone, and a potted plant's stems came out black): the wire still grows by the
        // floor, 1.24, where the plain growth adds 3.5.
        let narrow = grow_by_local_thickness(&map, 128, [3.5; 2], [false; 2], 0.5);
        assert_eq!(narrow[30 * 64 + 54], 0);
        assert_eq!(narrow[30 * 64 + 55], 255);
        assert_eq!(grow(&map, 128, [3.5; 2], [false; 2])[30 * 64 + 53], 255);
    }

    #[test]
    fn a_wide_line_is_grown_at_the_resolution_it_needs() {
        // A disc of radius 100 in a 512 x 512 mask, grown by 40: pooled by 4 (a line of 10
        // texels there), to a disc of radius about 140 / 4.
        let map = disk_map(512, 100.0);
        assert_eq!(working_scale(512, 512, [40.0; 2]), 4);
        assert_eq!(working_scale(512, 512, [12.0; 2]), 1);
        assert_eq!(
            working_scale(510, 512, [40.0; 2]),
            2,
            "a power of two of both sides"
        );
        let g = grow_mask(&map, 128, [40.0; 2], [false; 2], 0.5);
        assert_eq!((g.width, g.height), (128, 128));
        let area = g.mask.iter().filter(|&&a| a == 255).count() as f32;
        let expected = std::f32::consts::PI * 35.0 * 35.0;
        assert!(
            (area - expected).abs() / expected < 0.06,
            "{area} vs {expected}"
        );
        // Every kept texel of the original is inside the pooled, grown mask.
        for (i, &a) in map.alpha.iter().enumerate() {
            let (x, y) = (i % 512 / 4, i / 512 / 4);
            assert!(a == 0 || g.mask[y * 128 + x] == 255);
        }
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
        // The wire grows by far less than the radius: by the floor, a quarter of the line, 4
        // (16 / sqrt(2)^4), away from the square (at x = 100, rows 26..35 only), where the
        // plain growth adds 16.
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
    fn a_stem_thins_with_its_own_size_and_a_strands_tip_keeps_a_line() {
        // A line of 8 texels (frac 0.5). A stem 4 texels wide (x 10..14, rows 8..120) allows
        // half its width, 2 texels a side: that is the floor, a quarter of the line, so it
        // thins with its own size. A strand tapering from 12 texels at its root (y = 8) to one
        // at its tip (y = 120, x about 96) keeps at least the floor to its end.
        let size = 128usize;
        let mut alpha = vec![0u8; size * size];
        for y in 8..120 {
            for x in 10..14 {
                alpha[y * size + x] = 255;
            }
            let half = 6.0 - 5.5 * (y - 8) as f64 / 111.0;
            for x in 0..size {
                if ((x as f64 + 0.5) - 96.0).abs() <= half {
                    alpha[y * size + x] = 255;
                }
            }
        }
        let map = AlphaMap {
            width: size as u32,
            height: size as u32,
            alpha,
        };
        let shaped = grow_by_local_thickness(&map, 128, [8.0; 2], [false; 2], 0.5);
        let plain = grow(&map, 128, [8.0; 2], [false; 2]);
        let stem = |g: &[u8]| {
            row(g, size, 64)
                .into_iter()
                .filter(|&x| x < 48)
                .collect::<Vec<_>>()
        };
        assert_eq!(stem(&shaped), (8..16).collect::<Vec<_>>(), "4 + 2 x 2");
        assert_eq!(stem(&plain), (2..22).collect::<Vec<_>>(), "4 + 2 x 8");
        // The tip's last row (two texels, x 95..97) is grown by the floor of 2 on each side and
        // below it, where the plain growth adds 8 (a floor of one texel, a line of 1 + 2 x 1
        // at most in the tip's last rows, left it none to the eye).
        let tip = |g: &[u8], y: usize| {
            row(g, size, y)
                .into_iter()
                .filter(|&x| x >= 48)
                .collect::<Vec<_>>()
        };
        assert_eq!(tip(&map.alpha, 119), vec![95, 96]);
        assert_eq!(
            tip(&shaped, 119),
            (93..99).collect::<Vec<_>>(),
            "the tip keeps a line"
        );
        assert_eq!(tip(&shaped, 121), vec![95, 96], "2 below the tip");
        assert!(tip(&shaped, 122).is_empty());
        assert_eq!(tip(&plain, 119), (87..105).collect::<Vec<_>>());
    }
}
