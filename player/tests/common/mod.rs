//! Shared helpers for the rendering tests: device, shots, pixel classes.
#![allow(dead_code)]

use std::path::Path;

use celhull_player::gpu::Gpu;
use celhull_player::model::{self, Model};
use celhull_player::{Settings, render_model};
use glam::Vec3;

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

/// Renders and returns an image.
pub fn shot(gpu: &Gpu, m: &Model, size: u32, view: Vec3, s: &Settings) -> Img {
    let px = render_model(gpu, m, (size, size), view, s).expect("render");
    if let Some(dir) = std::env::var_os("CELHULL_TEST_SHOTS") {
        // Debug aid: CELHULL_TEST_SHOTS=/tmp/shots keeps every image the tests look at.
        let n = SHOT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let p = Path::new(&dir).join(format!("shot-{n:03}.png"));
        celhull_player::write_png(&p, &px, (size, size)).ok();
    }
    Img {
        w: size,
        h: size,
        px,
    }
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
