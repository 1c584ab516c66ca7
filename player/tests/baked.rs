//! The real bake (the `celhull` library) on a sphere, rendered by the player.

mod common;

use std::path::Path;

use celhull_player::{Bands, Settings, synth};
use common::*;
use glam::Vec3;

const S: u32 = 96;

fn plain() -> Settings {
    Settings {
        bands: Bands::Off,
        ..Settings::default()
    }
}

/// A plain sphere GLB, baked by celhull; returns (baked, stripped).
fn baked_sphere() -> (Vec<u8>, Vec<u8>) {
    let sphere = synth::body(
        &synth::uv_sphere(1.0, 32, 16),
        [0.8, 0.8, 0.8, 1.0],
        "sphere.glb",
    );
    let mut doc =
        celhull::Document::from_slice(&sphere.to_glb().expect("glb"), Path::new("sphere.glb"))
            .expect("load");
    celhull::bake(
        &mut doc,
        &celhull::BakeOptions {
            width: celhull::Width::Absolute(0.05),
            ..Default::default()
        },
    )
    .expect("bake");
    let baked = doc.to_glb().expect("glb");
    celhull::strip(&mut doc).expect("strip");
    (baked, doc.to_glb().expect("glb"))
}

#[test]
fn baked_sphere_has_a_rim_stripped_has_none_and_a_flipped_hull_covers() {
    let Some(gpu) = gpu() else { return };
    let (baked, stripped) = baked_sphere();
    let baked = load(&baked, "sphere.outlined.glb");
    assert!(
        baked.primitives.iter().any(|p| p.hull),
        "the bake's outline material is recognised"
    );
    let img = shot(&gpu, &baked, S, Vec3::Z, &plain());
    let (rim, interior) = img.rim_and_interior_dark(3);
    assert!(rim > 100, "baked: expected a dark rim, got {rim}");
    assert_eq!(interior, 0, "baked: dark pixels inside the silhouette");
    assert!(img.ring_dark_fraction() > 0.95, "rim not closed");

    // Toggling outline primitives off is the same as the stripped file.
    let no_hull = shot(
        &gpu,
        &baked,
        S,
        Vec3::Z,
        &Settings {
            hulls: false,
            ..plain()
        },
    );
    assert_eq!(no_hull.count(Class::Dark), 0);

    let stripped = load(&stripped, "sphere.stripped.glb");
    assert!(stripped.primitives.iter().all(|p| !p.hull));
    let img = shot(&gpu, &stripped, S, Vec3::Z, &plain());
    assert_eq!(img.count(Class::Dark), 0, "stripped: no rim");
    assert!(img.count(Class::Lit) > 1000);
    assert_eq!(
        img.px, no_hull.px,
        "same framing and pixels as the baked file without hulls"
    );

    // The baked hull with its winding undone would cover the model: culling decides it.
    let mut flipped = baked.clone();
    for p in flipped.primitives.iter_mut().filter(|p| p.hull) {
        for t in p.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
    let img = shot(&gpu, &flipped, S, Vec3::Z, &plain());
    assert_eq!(
        img.class(S / 2, S / 2),
        Class::Dark,
        "a wrong-winding hull covers the model"
    );
    assert!(img.count(Class::Lit) < 20);
}

#[test]
fn baked_sphere_bands_keep_the_outline_black() {
    let Some(gpu) = gpu() else { return };
    let (baked, _) = baked_sphere();
    let m = load(&baked, "sphere.outlined.glb");
    let a = shot(&gpu, &m, S, Vec3::Z, &plain());
    let b = shot(&gpu, &m, S, Vec3::Z, &Settings::default());
    let mut lit_levels = std::collections::BTreeSet::new();
    for y in 0..S {
        for x in 0..S {
            match a.class(x, y) {
                Class::Lit => {
                    lit_levels.insert(b.at(x, y));
                }
                _ => assert_eq!(a.at(x, y), b.at(x, y), "outline/background changed"),
            }
        }
    }
    assert!(a.count(Class::Dark) > 100);
    assert_eq!(lit_levels.len(), 3, "{lit_levels:?}");
}
