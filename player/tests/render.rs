//! Rendering tests on the real adapter (lavapipe in CI): they render and check pixels.

mod common;

use celhull_player::synth::{self, GlbBuilder};
use celhull_player::{Bands, Settings};
use common::*;
use glam::Vec3;
use serde_json::json;

const S: u32 = 96;

fn plain() -> Settings {
    Settings {
        bands: Bands::Off,
        ..Settings::default()
    }
}

fn sphere() -> synth::Mesh {
    synth::uv_sphere(1.0, 32, 16)
}

/// Body + hull built in the test, with the hull's winding as given.
fn sphere_with_hull(reverse: bool) -> Vec<u8> {
    let body = sphere();
    let mut b = GlbBuilder::default();
    let m = b.add_material(synth::lit_material([0.8, 0.8, 0.8, 1.0]));
    let om = b.outline_material();
    let p0 = b.primitive(&body, m);
    let p1 = b.primitive(&synth::hull_of(&body, 0.06, reverse), om);
    let mesh = b.add_mesh(vec![p0, p1]);
    let n = b.add_node(json!({ "mesh": mesh }));
    b.finish(&[n], json!({}))
}

#[test]
fn hand_built_hull_gives_a_rim_and_wrong_winding_covers() {
    let Some(gpu) = gpu() else { return };
    let good = load(&sphere_with_hull(true), "good.glb");
    let img = shot(&gpu, &good, S, Vec3::Z, &plain());
    let (rim, interior) = img.rim_and_interior_dark(3);
    assert!(rim > 100, "expected a dark rim, got {rim} rim pixels");
    assert_eq!(interior, 0, "dark pixels inside the silhouette");
    assert!(
        img.ring_dark_fraction() > 0.95,
        "rim not closed: {}",
        img.ring_dark_fraction()
    );
    assert_eq!(img.class(S / 2, S / 2), Class::Lit);

    // Same hull with the winding not reversed: its near side faces the viewer and hides the body.
    let bad = load(&sphere_with_hull(false), "bad.glb");
    let img = shot(&gpu, &bad, S, Vec3::Z, &plain());
    assert_eq!(
        img.class(S / 2, S / 2),
        Class::Dark,
        "a wrong hull must cover the model"
    );
    assert!(img.count(Class::Lit) < 20);
}
