//! What a cut-out part shows: the visible thickness of the shape its triangles cut out of the
//! mask, for the part-size limit.

use super::Cutout;

/// Texels sampled at most when measuring one part's visible shape (a larger part is sampled
/// on a coarser grid).
pub const MAX_SHAPE_SAMPLES: u64 = 1 << 16;

/// The visible thickness of a cut-out part, in world units: twice the area of what its
/// triangles show of the cutout (texels at or above the threshold) over that shape's
/// perimeter, the alpha contour. That is the width of a strip (a hair strand, a grass blade, a
/// chain-link wire), the radius of a disc, half the side of a square: the size of what the
/// line is drawn around, as a part's thickness is for the part-size limit.
///
/// `triangles` are the part's triangles in texture coordinates (before the texture
/// transform); `texel_world` is the world size of one texel along x and y. `None` when the
/// part shows no contour (nothing cut inside it, or nothing kept).
///
/// Cost: one test per texel its triangles cover (at most [`MAX_SHAPE_SAMPLES`], on a coarser
/// grid beyond), four neighbour reads per kept texel; `seen` (one slot per sampled texel, reused
/// across parts with a new `stamp`) keeps overlapping triangles from counting twice.
pub fn visible_thickness(
    cutout: &Cutout,
    triangles: &[[[f32; 2]; 3]],
    texel_world: [f64; 2],
    seen: &mut Vec<u32>,
    stamp: u32,
) -> Option<f32> {
    let alpha = cutout.alpha.as_ref()?;
    let (w, h) = (alpha.width as i64, alpha.height as i64);
    if w == 0 || h == 0 || !(texel_world[0] > 0.0 && texel_world[1] > 0.0) {
        return None;
    }
    let threshold = cutout.threshold();
    let wrap = |c: i64, n: i64, repeat: bool| -> Option<i64> {
        if repeat {
            Some(c.rem_euclid(n))
        } else {
            (0..n).contains(&c).then_some(c)
        }
    };
    let at = |x: i64, y: i64| -> Option<usize> {
        Some((wrap(y, h, cutout.repeat[1])? * w + wrap(x, w, cutout.repeat[0])?) as usize)
    };
    let kept = |i: usize| alpha.alpha[i] >= threshold;
    let tris: Vec<[[f64; 2]; 3]> = triangles
        .iter()
        .map(|t| t.map(|uv| cutout.texel_of(uv, [alpha.width, alpha.height])))
        .filter(|t| t.iter().flatten().all(|c| c.is_finite() && c.abs() < 1e7))
        .collect();
    // The grid step: one texel, or coarser for parts covering more than the samples allowed.
    let covered: f64 = tris
        .iter()
        .map(|[a, b, c]| {
            ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs() / 2.0
        })
        .sum();
    let step = ((covered / MAX_SHAPE_SAMPLES as f64).sqrt().ceil() as i64).max(1);
    // One slot per sampled texel (a step x step block), not per texel of the image.
    let grid_w = (w + step - 1) / step;
    seen.resize((grid_w * ((h + step - 1) / step)) as usize, 0);
    let slot = |i: usize| {
        let (x, y) = (i as i64 % w, i as i64 / w);
        ((y / step) * grid_w + x / step) as usize
    };
    let (mut area, mut perimeter) = (0.0f64, 0.0f64);
    for [a, b, c] in &tris {
        let d = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if d.abs() < 1e-12 {
            continue;
        }
        let lo = |k: usize| ((a[k].min(b[k]).min(c[k]) / step as f64).floor() as i64) * step;
        let hi = |k: usize| a[k].max(b[k]).max(c[k]).ceil() as i64;
        let mut y = lo(1);
        while y < hi(1) {
            let mut x = lo(0);
            while x < hi(0) {
                let p = [x as f64 + 0.5, y as f64 + 0.5];
                let edge = |q: &[f64; 2], r: &[f64; 2]| {
                    ((r[0] - q[0]) * (p[1] - q[1]) - (p[0] - q[0]) * (r[1] - q[1])) * d.signum()
                };
                if edge(a, b) >= 0.0
                    && edge(b, c) >= 0.0
                    && edge(c, a) >= 0.0
                    && let Some((i, s)) = at(x, y)
                        .map(|i| (i, slot(i)))
                        .filter(|&(_, s)| seen[s] != stamp)
                {
                    seen[s] = stamp;
                    if kept(i) {
                        area += texel_world[0] * texel_world[1];
                        // An edge to a cut-away neighbour is the alpha contour (one
                        // beyond a clamped image's border is not).
                        for (dx, dy, length) in [
                            (1, 0, texel_world[1]),
                            (-1, 0, texel_world[1]),
                            (0, 1, texel_world[0]),
                            (0, -1, texel_world[0]),
                        ] {
                            if at(x + dx, y + dy).is_some_and(|j| !kept(j)) {
                                perimeter += length;
                            }
                        }
                    }
                }
                x += step;
            }
            y += step;
        }
    }
    (area > 0.0 && perimeter > 0.0).then(|| (2.0 * area / perimeter) as f32)
}
