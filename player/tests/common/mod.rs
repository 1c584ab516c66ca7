//! Shared helpers for the rendering tests: device, shots, pixel classes, silhouettes, and (from
//! celhull's tests) the independent glTF reader and CPU posing that the animated shots are
//! checked against.
#![allow(dead_code)]

use std::path::Path;

use celhull_player::gpu::Gpu;
use celhull_player::model::{self, Model};
use celhull_player::{Settings, render_model};
use glam::{Mat4, Vec3};

#[path = "../../../tests/common/corpus.rs"]
mod corpus;
#[path = "../../../tests/common/gltf.rs"]
pub mod gltf;
#[path = "../../../tests/common/pose.rs"]
pub mod pose;
#[allow(unused_imports)] // not every test binary reads the corpus
pub use corpus::corpus;

/// A headless device, or `None` (with a loud message) outside CI when there is no adapter.
/// Under CI a missing adapter fails the test.
pub fn gpu() -> Option<Gpu> {
    match Gpu::headless() {
        Ok(g) => Some(g),
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("no GPU adapter under CI (a failure, not a skip): {e}")
        }
        Err(e) => {
            eprintln!("\n!!!!! SKIPPING RENDER TEST: {e} !!!!!\n");
            None
        }
    }
}

/// Loads GLB bytes.
pub fn load(glb: &[u8], name: &str) -> Model {
    model::from_slice(glb, Path::new(name)).expect("test model loads")
}

/// A document built in code, written as GLB and loaded as a file would be.
pub fn load_doc(doc: &celhull::Document) -> Model {
    let name = doc.path.display().to_string();
    load(&doc.to_glb().expect("GLB"), &name)
}

/// Renders and returns an image.
pub fn shot(gpu: &Gpu, m: &Model, size: u32, view: Vec3, s: &Settings) -> Img {
    let px = render_model(gpu, m, (size, size), view, s).expect("render");
    keep(Img {
        w: size,
        h: size,
        px,
    })
}

/// Debug aid: `CELHULL_TEST_SHOTS=/tmp/shots` keeps every image the tests look at.
pub fn keep(img: Img) -> Img {
    keep_as(img, "shot")
}

/// [`keep`], with `label` in the file name.
pub fn keep_as(img: Img, label: &str) -> Img {
    if let Some(dir) = std::env::var_os("CELHULL_TEST_SHOTS") {
        let n = SHOT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let label: String = label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' {
                    c
                } else {
                    '-'
                }
            })
            .collect();
        let p = Path::new(&dir).join(format!("{label}-{n:03}.png"));
        celhull_player::write_png(&p, &img.px, (img.w, img.h)).ok();
    }
    img
}

static SHOT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// An RGBA8 sRGB image.
pub struct Img {
    pub w: u32,
    pub h: u32,
    pub px: Vec<u8>,
}

/// sRGB byte to linear.
pub fn lin(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear to sRGB byte.
pub fn srgb(l: f32) -> u8 {
    let l = l.clamp(0.0, 1.0);
    let c = if l <= 0.0031308 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0 + 0.5) as u8
}

/// Linear Rec. 709 luminance of an sRGB pixel.
pub fn luma(p: [u8; 3]) -> f32 {
    0.2126 * lin(p[0]) + 0.7152 * lin(p[1]) + 0.0722 * lin(p[2])
}

/// Pixel classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    Background,
    Dark,
    Lit,
}

/// The background colour the player clears to, as sRGB bytes.
pub fn background() -> [u8; 3] {
    let b = celhull_player::render::BACKGROUND;
    [srgb(b.r as f32), srgb(b.g as f32), srgb(b.b as f32)]
}

impl Img {
    pub fn at(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.w + x) * 4) as usize;
        [self.px[i], self.px[i + 1], self.px[i + 2]]
    }

    pub fn class(&self, x: u32, y: u32) -> Class {
        let p = self.at(x, y);
        let bg = background();
        if p.iter()
            .zip(bg)
            .all(|(a, b)| (*a as i32 - b as i32).abs() <= 1)
        {
            Class::Background
        } else if luma(p) < 0.02 {
            Class::Dark
        } else {
            Class::Lit
        }
    }

    pub fn count(&self, c: Class) -> usize {
        (0..self.h)
            .flat_map(|y| (0..self.w).map(move |x| (x, y)))
            .filter(|&(x, y)| self.class(x, y) == c)
            .count()
    }

    /// How many pixels differ from `other`'s (same size) by more than `tolerance` in some
    /// channel.
    pub fn differing(&self, other: &Img, tolerance: i32) -> usize {
        (0..self.h)
            .flat_map(|y| (0..self.w).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                self.at(x, y)
                    .iter()
                    .zip(other.at(x, y))
                    .any(|(p, q)| (*p as i32 - q as i32).abs() > tolerance)
            })
            .count()
    }

    /// Is there a background pixel within `r` pixels (Chebyshev) of (x, y)?
    pub fn near_background(&self, x: u32, y: u32, r: i32) -> bool {
        for dy in -r..=r {
            for dx in -r..=r {
                let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                if nx < 0 || ny < 0 || nx >= self.w as i32 || ny >= self.h as i32 {
                    return true;
                }
                if self.class(nx as u32, ny as u32) == Class::Background {
                    return true;
                }
            }
        }
        false
    }

    /// (dark pixels next to the background, dark pixels away from it) with reach `r`.
    pub fn rim_and_interior_dark(&self, r: i32) -> (usize, usize) {
        let mut rim = 0;
        let mut interior = 0;
        for y in 0..self.h {
            for x in 0..self.w {
                if self.class(x, y) == Class::Dark {
                    if self.near_background(x, y, r) {
                        rim += 1;
                    } else {
                        interior += 1;
                    }
                }
            }
        }
        (rim, interior)
    }

    /// Non-background pixels that touch the background (the silhouette's outer ring).
    pub fn silhouette_ring(&self) -> usize {
        let mut n = 0;
        for y in 0..self.h {
            for x in 0..self.w {
                if self.class(x, y) != Class::Background && self.near_background(x, y, 1) {
                    n += 1;
                }
            }
        }
        n
    }

    /// Fraction of the silhouette ring that is dark.
    pub fn ring_dark_fraction(&self) -> f64 {
        let mut ring = 0;
        let mut dark = 0;
        for y in 0..self.h {
            for x in 0..self.w {
                let c = self.class(x, y);
                if c != Class::Background && self.near_background(x, y, 1) {
                    ring += 1;
                    if c == Class::Dark {
                        dark += 1;
                    }
                }
            }
        }
        if ring == 0 {
            0.0
        } else {
            dark as f64 / ring as f64
        }
    }
}

/// A pixel mask, row-major.
#[derive(Clone, PartialEq, Eq)]
pub struct Mask {
    pub w: u32,
    pub h: u32,
    pub on: Vec<bool>,
}

impl Mask {
    pub fn get(&self, x: i32, y: i32) -> bool {
        x >= 0
            && y >= 0
            && (x as u32) < self.w
            && (y as u32) < self.h
            && self.on[(y as u32 * self.w + x as u32) as usize]
    }

    pub fn count(&self) -> usize {
        self.on.iter().filter(|&&b| b).count()
    }

    /// Pixels set here with no pixel of `other` within `r` pixels (Chebyshev).
    pub fn beyond(&self, other: &Mask, r: i32) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for y in 0..self.h as i32 {
            for x in 0..self.w as i32 {
                if self.get(x, y)
                    && !(-r..=r).any(|dy| (-r..=r).any(|dx| other.get(x + dx, y + dy)))
                {
                    out.push((x as u32, y as u32));
                }
            }
        }
        out
    }

    /// Pixels set in exactly one of the two masks.
    pub fn differing(&self, other: &Mask) -> usize {
        self.on
            .iter()
            .zip(&other.on)
            .filter(|(a, b)| a != b)
            .count()
    }
}

impl Img {
    /// Everything that is not background.
    pub fn silhouette(&self) -> Mask {
        Mask {
            w: self.w,
            h: self.h,
            on: (0..self.h)
                .flat_map(|y| (0..self.w).map(move |x| (x, y)))
                .map(|(x, y)| self.class(x, y) != Class::Background)
                .collect(),
        }
    }
}

/// The ring just outside a silhouette: pixels not in it with a silhouette pixel next to them.
pub fn ring_around(s: &Mask) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..s.h as i32 {
        for x in 0..s.w as i32 {
            if !s.get(x, y) && (-1..=1).any(|dy| (-1..=1).any(|dx| s.get(x + dx, y + dy))) {
                out.push((x as u32, y as u32));
            }
        }
    }
    out
}

/// Groups of 8-connected pixels among `pixels`, largest first (sizes).
pub fn clusters(pixels: &[(u32, u32)]) -> Vec<usize> {
    let set: std::collections::HashSet<(i64, i64)> =
        pixels.iter().map(|&(x, y)| (x as i64, y as i64)).collect();
    let mut seen = std::collections::HashSet::new();
    let mut sizes = Vec::new();
    for &p in &set {
        if !seen.insert(p) {
            continue;
        }
        let mut stack = vec![p];
        let mut n = 0;
        while let Some((x, y)) = stack.pop() {
            n += 1;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = (x + dx, y + dy);
                    if set.contains(&q) && seen.insert(q) {
                        stack.push(q);
                    }
                }
            }
        }
        sizes.push(n);
    }
    sizes.sort_unstable_by(|a, b| b.cmp(a));
    sizes
}

/// A world-space triangle and whether its back face is culled (not doubleSided) and its
/// front winds clockwise (a mirroring node).
pub struct Tri {
    pub p: [Vec3; 3],
    pub cull: bool,
    pub cw: bool,
}

/// The pixels whose centres the triangles cover under `view_proj` in a `w` x `h` target
/// (wgpu's conventions: NDC y up, pixel rows down), culled as glTF says.
pub fn rasterize(tris: &[Tri], view_proj: Mat4, w: u32, h: u32) -> Mask {
    let mut on = vec![false; (w * h) as usize];
    for t in tris {
        let s = t.p.map(|p| {
            let c = view_proj * p.extend(1.0);
            glam::Vec2::new(
                (c.x / c.w * 0.5 + 0.5) * w as f32,
                (0.5 - c.y / c.w * 0.5) * h as f32,
            )
        });
        let area = (s[1] - s[0]).perp_dot(s[2] - s[0]);
        if area == 0.0 {
            continue;
        }
        // Rows go down, so a counter-clockwise triangle in NDC has negative area here.
        let front = (area < 0.0) != t.cw;
        if t.cull && !front {
            continue;
        }
        let lo = s[0].min(s[1]).min(s[2]).max(glam::Vec2::ZERO);
        let hi = s[0]
            .max(s[1])
            .max(s[2])
            .min(glam::Vec2::new(w as f32, h as f32));
        for y in lo.y.floor() as u32..(hi.y.ceil() as u32).min(h) {
            for x in lo.x.floor() as u32..(hi.x.ceil() as u32).min(w) {
                let q = glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let e = |a: glam::Vec2, b: glam::Vec2| (b - a).perp_dot(q - a) * area.signum();
                if e(s[0], s[1]) >= 0.0 && e(s[1], s[2]) >= 0.0 && e(s[2], s[0]) >= 0.0 {
                    on[(y * w + x) as usize] = true;
                }
            }
        }
    }
    Mask { w, h, on }
}

/// The outline ring of `on` around `body` (the same shot with outlines off): the share of the
/// pixels just outside the body that are dark, and the largest run of those that are not (in
/// pixels, 8-connected), as the animated tests measure a closed ring.
pub fn ring_closure(on: &Img, body: &Mask) -> (f64, usize) {
    let ring = ring_around(body);
    let uncovered: Vec<(u32, u32)> = ring
        .iter()
        .copied()
        .filter(|&(x, y)| on.class(x, y) != Class::Dark)
        .collect();
    let coverage = 1.0 - uncovered.len() as f64 / ring.len().max(1) as f64;
    (coverage, clusters(&uncovered).first().copied().unwrap_or(0))
}

/// The outline's width in pixels around `body`, sampled along its outer edge: for every dark
/// pixel outside the body that touches the background (4-neighbours), its distance to the
/// nearest body pixel (centre to centre; a band of w pixels gives w). Dark pixels farther than
/// 16 pixels from the body are not outline and are left out.
pub fn outline_widths(on: &Img, body: &Mask) -> Vec<f32> {
    const REACH: i32 = 16;
    let mut out = Vec::new();
    for y in 0..on.h as i32 {
        for x in 0..on.w as i32 {
            if body.get(x, y) || on.class(x as u32, y as u32) != Class::Dark {
                continue;
            }
            let outer = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
                let (nx, ny) = (x + dx, y + dy);
                nx < 0
                    || ny < 0
                    || nx >= on.w as i32
                    || ny >= on.h as i32
                    || on.class(nx as u32, ny as u32) == Class::Background
            });
            if !outer {
                continue;
            }
            let mut best = f32::INFINITY;
            for dy in -REACH..=REACH {
                for dx in -REACH..=REACH {
                    if body.get(x + dx, y + dy) {
                        best = best.min(((dx * dx + dy * dy) as f32).sqrt());
                    }
                }
            }
            if best.is_finite() {
                out.push(best);
            }
        }
    }
    out.sort_by(f32::total_cmp);
    out
}

/// The value at fraction `q` (0..=1) of a sorted list (0 when empty).
pub fn quantile(sorted: &[f32], q: f64) -> f32 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}
