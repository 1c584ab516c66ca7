//! The line in pixels (`--line-px`, and hulls whose material asks for a share of the screen
//! height): rendered on the adapter (lavapipe in CI) and measured in the shots. A hull baked
//! by the real `celhull` library is redrawn from its offsets (`_OUTLINE_OFFSET`, or recovered
//! from its own shape) so that its line keeps its width in pixels at every zoom, rigid,
//! skinned and morphed; the baked line's width in pixels changes with the zoom instead.

mod common;

use celhull::{BakeOptions, Document, Width};
use celhull_player::camera::Camera;
use celhull_player::gpu::Gpu;
use celhull_player::model::Model;
use celhull_player::{Bands, DEFAULT_VIEW, Settings, Shots, synth};
use common::*;
use serde_json::json;

/// Shot size.
const S: u32 = 160;

fn settings(hulls: bool, line_px: f32) -> Settings {
    Settings {
        bands: Bands::Off,
        hulls,
        line_px,
        ..Settings::default()
    }
}

/// `doc` baked with `options`, loaded as the player loads a file.
fn baked(mut doc: Document, options: BakeOptions) -> Model {
    celhull::bake(&mut doc, &options).expect("bake");
    load(&doc.to_glb().expect("GLB"), "baked.glb")
}

/// A lit unit sphere on a node scaled by `scale`.
fn sphere(scale: f32) -> Document {
    let mut doc = synth::body(
        &synth::uv_sphere(1.0, 48, 24),
        [0.8, 0.8, 0.8, 1.0],
        "sphere.glb",
    );
    doc.array_mut("nodes")[0]["scale"] = json!([scale, scale, scale]);
    doc
}

/// What one shot shows: the body without outlines and the shot with them.
struct Shot {
    body: Mask,
    on: Img,
}

fn shot(gpu: &Gpu, shots: &mut Shots, cam: &Camera, line_px: f32, label: &str) -> Shot {
    let render = |s: &mut Shots, hulls: bool, tag: &str| {
        keep_as(
            Img {
                w: S,
                h: S,
                px: s
                    .render(gpu, cam, &settings(hulls, line_px), false)
                    .expect("render"),
            },
            &format!("{label}-{tag}"),
        )
    };
    let off = render(shots, false, "off");
    let on = render(shots, true, "on");
    Shot {
        body: off.silhouette(),
        on,
    }
}

/// (coverage, largest gap, median width, 10th and 90th percentile widths) of a shot's ring.
fn figures(s: &Shot) -> (f64, usize, f32, f32, f32) {
    let (coverage, gap) = ring_closure(&s.on, &s.body);
    let w = outline_widths(&s.on, &s.body);
    (
        coverage,
        gap,
        quantile(&w, 0.5),
        quantile(&w, 0.1),
        quantile(&w, 0.9),
    )
}

/// The checks of a line asked for `px` pixels wide: a closed ring whose width is within a
/// pixel of `px`; failures go to `failures`.
fn check_line(s: &Shot, px: f32, label: &str, failures: &mut Vec<String>) -> String {
    let (coverage, gap, median, p10, p90) = figures(s);
    let row = format!(
        "{label}: coverage {coverage:.3}, largest gap {gap}, width median {median:.2} px (10%-90%: {p10:.2}-{p90:.2})"
    );
    if coverage < 0.95 || gap >= 3 {
        failures.push(format!("{row}: the ring is not closed"));
    }
    if !((px - 1.0)..=(px + 1.0)).contains(&median) || p10 < px - 1.5 || p90 > px + 1.5 {
        failures.push(format!("{row}: not {px} px wide"));
    }
    row
}

#[test]
fn a_line_in_pixels_keeps_its_width_at_every_zoom_while_the_baked_one_does_not() {
    let Some(gpu) = gpu() else { return };
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    // World width 0.15 under a node scaled by 2: about 3 px at zoom 1 at this size. With the
    // offsets the bake wrote, and with offsets the player recovers from the hull's shape.
    for attribute in [true, false] {
        let m = baked(
            sphere(2.0),
            BakeOptions {
                width: Width::Absolute(0.15),
                offset_attribute: attribute,
                ..Default::default()
            },
        );
        let hull = m.primitives.iter().find(|p| p.hull).expect("a hull");
        assert_eq!(
            hull.line.as_ref().map(|l| l.from_attribute),
            Some(attribute),
            "the offsets come from _OUTLINE_OFFSET exactly when the bake wrote it"
        );
        let mut shots = Shots::new(&gpu, &m, (S, S)).expect("renderer");
        let framing = Camera::framing(m.bounds, DEFAULT_VIEW);
        let mut baked_median = Vec::new();
        for zoom in [1.0, 3.0] {
            let cam = framing.zoomed(zoom);
            let tag = format!("sphere-attribute-{attribute}-zoom-{zoom}");
            let baked = shot(&gpu, &mut shots, &cam, 0.0, &format!("{tag}-baked"));
            let (_, _, median, ..) = figures(&baked);
            baked_median.push(median);
            rows.push(format!("{tag}, baked: width median {median:.2} px"));
            let px = shot(&gpu, &mut shots, &cam, 3.0, &format!("{tag}-px"));
            rows.push(check_line(
                &px,
                3.0,
                &format!("{tag}, --line-px 3"),
                &mut failures,
            ));
        }
        // The baked line is a world width: from three times as far it is a third as wide (in
        // pixels), so the 3 px line's world width tripled.
        if !(baked_median[0] >= 2.5 && baked_median[1] <= 1.5) {
            failures.push(format!(
                "attribute {attribute}: the baked line does not thin with the zoom: {baked_median:?} px"
            ));
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_skinned_walker_keeps_its_line_in_pixels_while_it_walks() {
    let Some(gpu) = gpu() else { return };
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for attribute in [true, false] {
        let m = baked(
            synth::walker(4_000, "walker.glb"),
            BakeOptions {
                offset_attribute: attribute,
                ..Default::default()
            },
        );
        assert!(m.deformed_vertices().0 > 0, "skinned");
        let mut shots = Shots::new(&gpu, &m, (S, S)).expect("renderer");
        let framing = Camera::framing(m.animation_bounds(Some(0)), DEFAULT_VIEW);
        for (zoom, t) in [(1.0, 0.0), (1.0, 0.3), (2.0, 0.6)] {
            shots.pose(&gpu, &m, Some(0), t);
            let label = format!("walker-attribute-{attribute}-zoom-{zoom}-t-{t}");
            let s = shot(&gpu, &mut shots, &framing.zoomed(zoom), 2.0, &label);
            rows.push(check_line(&s, 2.0, &label, &mut failures));
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A sphere with one morph target (a bulge along x and a squash along y) whose weight an
/// animation takes from 0 to 1 and back over two seconds.
fn morphing_sphere() -> Document {
    let sphere = synth::uv_sphere(1.0, 32, 16);
    let mut doc = synth::document("morphing-sphere.glb");
    let material = doc.push("materials", synth::lit_material([0.8, 0.8, 0.8, 1.0]));
    let mut prim = synth::primitive(&mut doc, &sphere, material);
    let bulge: Vec<[f32; 3]> = sphere
        .positions
        .iter()
        .map(|p| [0.6 * p[0] * p[0].abs(), -0.3 * p[1], 0.0])
        .collect();
    prim["targets"] = json!([{ "POSITION": doc.push_vec3(&bulge, None) }]);
    let mesh = doc.push("meshes", json!({ "primitives": [prim], "weights": [0.0] }));
    let node = doc.push("nodes", json!({ "mesh": mesh }));
    synth::scene(&mut doc, &[node]);
    let input = doc.push_keyframe_times(&[0.0, 1.0, 2.0]);
    let output = doc.push_keyframe_values(&[[0.0f32], [1.0], [0.0]]);
    doc.push(
        "animations",
        json!({"samplers": [{"input": input, "output": output}],
               "channels": [{"sampler": 0, "target": {"node": node, "path": "weights"}}]}),
    );
    doc
}

#[test]
fn a_morphing_sphere_keeps_a_closed_ring_at_every_time() {
    let Some(gpu) = gpu() else { return };
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for attribute in [true, false] {
        // celhull's default width: under a pixel at this size.
        let m = baked(
            morphing_sphere(),
            BakeOptions {
                offset_attribute: attribute,
                ..Default::default()
            },
        );
        let mut shots = Shots::new(&gpu, &m, (S, S)).expect("renderer");
        let cam = Camera::framing(m.animation_bounds(Some(0)), DEFAULT_VIEW);
        let mut baked_open = 0;
        for k in 0..=8 {
            let t = k as f32 * 0.25;
            shots.pose(&gpu, &m, Some(0), t);
            let label = format!("morph-attribute-{attribute}-t-{t}");
            let baked = shot(&gpu, &mut shots, &cam, 0.0, &format!("{label}-baked"));
            let (coverage, gap, ..) = figures(&baked);
            if coverage < 0.95 || gap >= 3 {
                baked_open += 1;
            }
            let px = shot(&gpu, &mut shots, &cam, 2.0, &label);
            rows.push(format!(
                "{} (the baked line: coverage {coverage:.3}, largest gap {gap})",
                check_line(&px, 2.0, &label, &mut failures)
            ));
        }
        // The test can fail: at this size the baked line is open.
        assert!(
            baked_open > 0,
            "the baked line was closed: the size is wrong"
        );
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_share_of_the_screen_height_is_kept_without_being_asked() {
    let Some(gpu) = gpu() else { return };
    // A sphere whose MToon outline is screenCoordinates, 2% of the screen height (3.2 px at
    // this size), baked as authored: the player draws it at that share at every zoom.
    let mut doc = sphere(1.0);
    doc.array_mut("materials")[0]["extensions"] = json!({"VRMC_materials_mtoon": {
        "specVersion": "1.0", "outlineWidthMode": "screenCoordinates",
        "outlineWidthFactor": 0.02, "outlineLightingMixFactor": 0.0}});
    let m = baked(
        doc,
        BakeOptions {
            vrm_outline: celhull::settings::options::VrmOutline::Follow,
            ..Default::default()
        },
    );
    let hull = m.primitives.iter().find(|p| p.hull).expect("a hull");
    assert_eq!(hull.line.as_ref().and_then(|l| l.screen_width), Some(0.02));
    let mut shots = Shots::new(&gpu, &m, (S, S)).expect("renderer");
    let framing = Camera::framing(m.bounds, DEFAULT_VIEW);
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for zoom in [1.0, 3.0] {
        let label = format!("screen-share-zoom-{zoom}");
        let s = shot(&gpu, &mut shots, &framing.zoomed(zoom), 0.0, &label);
        rows.push(check_line(&s, 0.02 * S as f32, &label, &mut failures));
    }
    eprintln!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
