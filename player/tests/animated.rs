//! Animated characters on the GPU (lavapipe in CI): models baked by the real `celhull` library
//! are posed by the player (node animations, skins and morph targets, skinned and morphed by
//! the pose pass) at several times, and each shot is checked against the CPU posing in
//! tests/common (independent of celhull and of the player):
//! - the posed body's silhouette (outlines off) matches the CPU-posed reference within 1 px;
//! - the outline ring around the posed silhouette is closed: the pixels just outside it are
//!   outline in the shot with outlines (coverage >= 0.95, no gap of 3 pixels or more);
//! - the silhouette at two times of an animation really differs.

mod common;

use std::path::{Path, PathBuf};

use celhull::{BakeOptions, Document, Width};
use celhull_player::camera::Camera;
use celhull_player::gpu::Gpu;
use celhull_player::model::{self, Model};
use celhull_player::{Bands, DEFAULT_VIEW, Settings, Shots, synth};
use common::gltf::{Gltf, read_gltf};
use common::pose::{self, Pose};
use common::*;
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

/// Shot size: small (CI time), large enough for a 2-3 pixel outline.
const S: u32 = 128;
/// Outline width as a fraction of the scene's diagonal: about 2.5 pixels at this size.
const WIDTH: f32 = 0.02;

fn plain(hulls: bool) -> Settings {
    Settings {
        bands: Bands::Off,
        hulls,
        ..Settings::default()
    }
}

/// Bakes `doc` (outline `width` of the diagonal) into `dir` as GLB; returns the file.
fn bake_into(doc: Document, dir: &Path, name: &str, width: f32) -> PathBuf {
    bake_with(
        doc,
        dir,
        name,
        BakeOptions {
            width: Width::Fraction(width),
            ..Default::default()
        },
    )
}

/// Bakes `doc` with `options` into `dir` as GLB; returns the file.
fn bake_with(mut doc: Document, dir: &Path, name: &str, options: BakeOptions) -> PathBuf {
    celhull::bake(&mut doc, &options).unwrap_or_else(|e| panic!("bake {name}: {e}"));
    let out = dir.join(format!("{name}.glb"));
    std::fs::write(&out, doc.to_glb().expect("GLB")).expect("write");
    out
}

/// The nodes of the default scene (else the first), depth first.
fn drawn_nodes(json: &Value) -> Vec<usize> {
    let scene = json["scene"].as_u64().unwrap_or(0) as usize;
    let mut stack: Vec<usize> = json["scenes"][scene]["nodes"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_u64)
        .map(|n| n as usize)
        .rev()
        .collect();
    let mut out = Vec::new();
    while let Some(n) = stack.pop() {
        out.push(n);
        let children = json["nodes"][n]["children"].as_array().cloned();
        for c in children.into_iter().flatten().rev() {
            stack.push(c.as_u64().unwrap() as usize);
        }
    }
    out
}

/// The body's triangles (and the hulls' with `hulls`) as the CPU posing places them in `pose`.
fn cpu_triangles(g: &Gltf, pose: &Pose, hulls: bool) -> Vec<Tri> {
    let json = &g.json;
    let worlds = pose::world(json, pose);
    let mut tris = Vec::new();
    for node in drawn_nodes(json) {
        let Some(m) = json["nodes"][node]["mesh"].as_u64().map(|m| m as usize) else {
            continue;
        };
        let prims = json["meshes"][m]["primitives"].as_array().unwrap();
        for (p, prim) in prims.iter().enumerate() {
            let hull = prim.pointer("/extras/celhull/role").is_some();
            if (hull && !hulls) || prim.get("mode").is_some_and(|m| m != 4) {
                continue;
            }
            let material = prim["material"]
                .as_u64()
                .map(|i| &json["materials"][i as usize]);
            let cull = !material.is_some_and(|m| m["doubleSided"] == json!(true));
            let cw = worlds[node].determinant() < 0.0;
            let posed = pose::posed(g, node, m, p, pose, &worlds);
            for t in g.triangles(m, p) {
                tris.push(Tri {
                    p: t.map(|i| posed[i as usize]),
                    cull,
                    cw,
                });
            }
        }
    }
    tris
}

/// What one posed shot showed.
struct Checked {
    silhouette: Mask,
    coverage: f64,
    largest_gap: usize,
}

/// Renders `model` posed at `t` of `animation` with and without outlines and checks the
/// silhouette against the CPU posing of `g` (`cpu` is its pose); returns the silhouette and
/// the outline ring's figures, or the failures.
#[allow(clippy::too_many_arguments)]
fn check_shot(
    gpu: &Gpu,
    shots: &mut Shots,
    model: &Model,
    g: &Gltf,
    cam: &Camera,
    animation: Option<usize>,
    t: f32,
    cpu: &Pose,
    failures: &mut Vec<String>,
    label: &str,
) -> Checked {
    shots.pose(gpu, model, animation, t);
    let off = keep_as(
        Img {
            w: S,
            h: S,
            px: shots
                .render(gpu, cam, &plain(false), false)
                .expect("render"),
        },
        &format!("{label}-off"),
    );
    let on = keep_as(
        Img {
            w: S,
            h: S,
            px: shots.render(gpu, cam, &plain(true), false).expect("render"),
        },
        &format!("{label}-on"),
    );
    let silhouette = off.silhouette();
    let view_proj = cam.proj(1.0) * cam.view();
    let reference = rasterize(&cpu_triangles(g, cpu, false), view_proj, S, S);
    let extra = silhouette.beyond(&reference, 1);
    let missing = reference.beyond(&silhouette, 1);
    if silhouette.count() < 100 {
        failures.push(format!("{label}: only {} pixels drawn", silhouette.count()));
    }
    if !extra.is_empty() || !missing.is_empty() {
        failures.push(format!(
            "{label}: silhouette off the CPU-posed one by more than 1 px: {} pixels drawn \
             outside it (first {:?}), {} of its pixels not drawn (first {:?}); {} drawn, {} expected",
            extra.len(),
            extra.first(),
            missing.len(),
            missing.first(),
            silhouette.count(),
            reference.count()
        ));
    }
    // The hull moves with the body: the silhouette with outlines is the CPU-posed body and
    // hull's too.
    let outlined = rasterize(&cpu_triangles(g, cpu, true), view_proj, S, S);
    let (extra, missing) = (
        on.silhouette().beyond(&outlined, 1).len(),
        outlined.beyond(&on.silhouette(), 1).len(),
    );
    if extra + missing > 0 {
        failures.push(format!(
            "{label}: with outlines, {extra} pixels drawn outside the CPU-posed body and hull, {missing} of theirs not drawn"
        ));
    }
    let ring = ring_around(&silhouette);
    let uncovered: Vec<(u32, u32)> = ring
        .iter()
        .copied()
        .filter(|&(x, y)| on.class(x, y) != Class::Dark)
        .collect();
    let coverage = 1.0 - uncovered.len() as f64 / ring.len().max(1) as f64;
    let largest_gap = clusters(&uncovered).first().copied().unwrap_or(0);
    if coverage < 0.95 || largest_gap >= 3 {
        failures.push(format!(
            "{label}: outline ring not closed: {:.1}% of {} ring pixels covered, largest gap {largest_gap} pixels",
            coverage * 100.0,
            ring.len()
        ));
    }
    Checked {
        silhouette,
        coverage,
        largest_gap,
    }
}

/// How a model is checked.
#[derive(Clone, Copy)]
struct Case {
    /// File under the corpus.
    file: &'static str,
    /// Some animation must move the silhouette.
    must_move: bool,
    /// View direction (target to eye).
    view: Vec3,
    /// A card (an open sheet): its outline is a rim in its own plane, which the bake makes
    /// exact in the bind pose and at each morph target alone and blends linearly in between
    /// (README, Known limits), so it thins where the sheet bends or stretches. Its ring is
    /// reported for animated poses, and must be closed in the rest pose when `exact_rest`.
    card: bool,
    /// The rest pose is one the bake makes exact (no blend of morph targets).
    exact_rest: bool,
}

/// Checks the rest pose and every animation of the baked file `path` at three times.
fn check_model(gpu: &Gpu, path: &Path, case: Case, failures: &mut Vec<String>) -> String {
    let name = path.file_stem().unwrap().to_string_lossy().into_owned();
    let model = model::load(path).unwrap_or_else(|e| panic!("{e}"));
    let g = read_gltf(path);
    let mut shots = Shots::new(gpu, &model, (S, S)).unwrap();
    let animations = g.json["animations"].as_array().cloned().unwrap_or_default();
    let mut rows = Vec::new();
    let mut cases: Vec<Option<usize>> = vec![None];
    cases.extend((0..animations.len()).map(Some));
    let mut moved_most = 0;
    for animation in cases {
        let cam = Camera::framing(model.animation_bounds(animation), case.view);
        let (times, label) = match animation {
            Some(a) => {
                let end = model.rig.animations[a].end;
                (
                    vec![0.2 * end, 0.5 * end, 0.8 * end],
                    model.animation_name(a),
                )
            }
            None => (vec![0.0], "rest".to_string()),
        };
        let mut silhouettes = Vec::new();
        let (mut worst_cover, mut worst_gap) = (1.0f64, 0usize);
        let mut ring_failures = Vec::new();
        for &t in &times {
            let cpu = match animation {
                Some(a) => pose::at_time(&g, &animations[a], t, ""),
                None => Pose::default(),
            };
            let c = check_shot(
                gpu,
                &mut shots,
                &model,
                &g,
                &cam,
                animation,
                t,
                &cpu,
                &mut ring_failures,
                &format!("{name} {label} t={t:.3}"),
            );
            worst_cover = worst_cover.min(c.coverage);
            worst_gap = worst_gap.max(c.largest_gap);
            silhouettes.push(c.silhouette);
        }
        // Cards' rims are held to the ring only where the bake makes them exact.
        let lenient = case.card && (animation.is_some() || !case.exact_rest);
        failures.extend(
            ring_failures
                .into_iter()
                .filter(|f| !(lenient && f.contains("outline ring"))),
        );
        let moved = silhouettes
            .windows(2)
            .map(|w| w[0].differing(&w[1]))
            .max()
            .unwrap_or(0);
        moved_most = moved_most.max(moved);
        rows.push(format!(
            "| {name} | {label} | {} | {:.1}%{} | {worst_gap} | {moved} |",
            times.len(),
            worst_cover * 100.0,
            if lenient { " (card, reported)" } else { "" }
        ));
    }
    if case.must_move && moved_most < 20 {
        failures.push(format!(
            "{name}: no animation changes the silhouette ({moved_most} pixels at most)"
        ));
    }
    rows.join("\n")
}

const fn solid(file: &'static str, must_move: bool) -> Case {
    Case {
        file,
        must_move,
        view: DEFAULT_VIEW,
        card: false,
        exact_rest: true,
    }
}

const fn card(file: &'static str, must_move: bool, view: Vec3, exact_rest: bool) -> Case {
    Case {
        file,
        must_move,
        view,
        card: true,
        exact_rest,
    }
}

/// The corpus's skinned, morphing and node-animated models. Cards are seen face on (a rim in
/// the card's plane is foreshortened at grazing angles). Left out: AnimationPointerCutout
/// (its only animation is KHR_animation_pointer channels, which the player does not play, and
/// its MASK and BLEND materials make the silhouette depend on texture alpha, which the CPU
/// reference does not sample).
const CORPUS: &[Case] = &[
    solid("Fox/Fox.glb", true),
    card(
        "SimpleSkin/SimpleSkin.gltf",
        true,
        Vec3::new(0.1, 0.1, 1.0),
        true,
    ),
    solid("AnimatedMorphCube/AnimatedMorphCube.gltf", true),
    solid(
        "AnimatedMorphCubeQuantized/AnimatedMorphCubeQuantized.gltf",
        true,
    ),
    solid("MorphStressTest/MorphStressTest.gltf", true),
    // Its rest pose blends its two targets at 0.5 each.
    card(
        "SimpleMorph/SimpleMorph.gltf",
        true,
        Vec3::new(0.1, 0.1, 1.0),
        false,
    ),
    // No animation: drawn at its default morph weights (0.5), which bend it only gently.
    card(
        "MorphPrimitivesTest/MorphPrimitivesTest.gltf",
        false,
        Vec3::new(0.2, 1.0, 0.4),
        true,
    ),
    solid("KenneyPlatformerCharacter/character.glb", true),
    // The wheels turn: round, so the silhouette barely changes.
    solid(
        "CesiumMilkTruckQuantized/CesiumMilkTruckQuantized.gltf",
        false,
    ),
];

#[test]
fn corpus_animations_match_the_cpu_posing_with_closed_outlines() {
    let Some(corpus) = corpus() else { return };
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for case in CORPUS {
        let input = corpus.join(case.file);
        let doc = Document::load(&input).unwrap_or_else(|e| panic!("{e}"));
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        let baked = bake_into(doc, dir.path(), &stem, WIDTH);
        rows.push(check_model(&gpu, &baked, *case, &mut failures));
    }
    eprintln!(
        "| model | animation | times | worst ring coverage | largest gap | most pixels changed |\n|---|---|---:|---:|---:|---:|\n{}",
        rows.join("\n")
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_generated_walker_walks_with_its_outline() {
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let baked = bake_into(
        synth::walker(4_000, "walker.glb"),
        dir.path(),
        "walker",
        WIDTH,
    );
    let m = model::load(&baked).expect("load");
    assert_eq!(m.deformed_vertices().0, m.counts().0.1 + m.counts().1.1);
    let mut failures = Vec::new();
    let row = check_model(&gpu, &baked, solid("walker", true), &mut failures);
    eprintln!("{row}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_avatar_sample_waves_with_its_outline() {
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/avatar.vrm");
    let doc = Document::load(&input).expect("the avatar sample loads");
    // Its MToon materials draw their own outline in VRM viewers; here celhull's hull draws it.
    let options = BakeOptions {
        width: Width::Fraction(WIDTH),
        vrm_outline: celhull::settings::options::VrmOutline::Bake,
        ..Default::default()
    };
    let baked = bake_with(doc, dir.path(), "avatar", options);
    let m = model::load(&baked).expect("load");
    assert!(m.deformed_vertices().0 > 0, "the avatar is skinned");
    let mut failures = Vec::new();
    let row = check_model(&gpu, &baked, solid("avatar", true), &mut failures);
    eprintln!("{row}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// An ellipsoid (long along x) on a node whose translation is CUBICSPLINE, rotation STEP and
/// scale LINEAR, under a parent that turns (LINEAR, slerped), and whose morph target (fatter
/// towards +x) follows a CUBICSPLINE weight.
fn interpolation_document() -> Document {
    let mut body = synth::uv_sphere(1.0, 24, 12);
    for p in &mut body.positions {
        *p = [p[0], p[1] * 0.3, p[2] * 0.3];
    }
    body.normals = synth::smooth_normals(&body.positions, &body.indices);
    let mut doc = synth::document("interpolation.glb");
    let material = doc.push("materials", synth::lit_material([0.8, 0.7, 0.6, 1.0]));
    let mut prim = synth::primitive(&mut doc, &body, material);
    let bulge: Vec<[f32; 3]> = body
        .positions
        .iter()
        .map(|p| {
            let f = 0.5 + 0.5 * p[0];
            [0.0, p[1] * f, p[2] * f]
        })
        .collect();
    prim["targets"] = json!([{"POSITION": doc.push_vec3(&bulge, None)}]);
    let mesh = doc.push("meshes", json!({ "primitives": [prim], "weights": [0.0] }));
    let child = doc.push("nodes", json!({ "mesh": mesh }));
    let parent = doc.push("nodes", json!({ "children": [child] }));
    synth::scene(&mut doc, &[parent]);
    let times = doc.push_keyframe_times(&[0.0, 0.4, 1.0]);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add = |output: usize, how: &str, node: usize, path: &str| {
        samplers.push(json!({"input": times, "output": output, "interpolation": how}));
        channels
            .push(json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": path}}));
    };
    // CUBICSPLINE: in-tangent, value, out-tangent per keyframe.
    let translation = doc.push_floats(
        &[
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 3.0, 0.0],
            [-2.0, 0.0, 0.0],
            [0.6, 0.2, 0.0],
            [2.0, -1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -0.3, 0.0],
            [0.0, 0.0, 0.0],
        ],
        None,
    );
    add(translation, "CUBICSPLINE", child, "translation");
    let q = |deg: f32| Quat::from_rotation_z(deg.to_radians()).to_array();
    let rotation = doc.push_floats(&[q(0.0), q(50.0), q(-30.0)], None);
    add(rotation, "STEP", child, "rotation");
    // Scale stays at 1 or more: a baked outline scales with its node, so shrinking thins it.
    let scale = doc.push_floats(&[[1.0; 3], [1.3, 1.0, 1.0], [1.0, 1.2, 1.0]], None);
    add(scale, "LINEAR", child, "scale");
    let turn = doc.push_floats(
        &[
            Quat::IDENTITY.to_array(),
            Quat::from_rotation_y(1.2).to_array(),
            Quat::from_rotation_x(-0.8).to_array(),
        ],
        None,
    );
    add(turn, "LINEAR", parent, "rotation");
    let weights = doc.push_floats(
        &[
            [0.0],
            [0.0],
            [2.0],
            [1.0],
            [1.0],
            [0.0],
            [0.0],
            [0.3],
            [0.0],
        ],
        None,
    );
    add(weights, "CUBICSPLINE", child, "weights");
    doc.push(
        "animations",
        json!({"name": "everything", "samplers": samplers, "channels": channels}),
    );
    doc
}

#[test]
fn step_linear_and_cubic_spline_pose_like_the_spec() {
    let Some(gpu) = gpu() else { return };
    let dir = tempfile::tempdir().unwrap();
    // The camera frames the whole animation, which moves far: a wider line keeps it at 2-3 px.
    let baked = bake_into(
        interpolation_document(),
        dir.path(),
        "interpolation",
        2.5 * WIDTH,
    );
    let mut failures = Vec::new();
    let m = model::load(&baked).expect("load");
    let g = read_gltf(&baked);
    let mut shots = Shots::new(&gpu, &m, (S, S)).unwrap();
    let cam = Camera::framing(m.animation_bounds(Some(0)), DEFAULT_VIEW);
    let mut silhouettes = Vec::new();
    // Between keyframes, just before and after the STEP, and past the end.
    for t in [0.1, 0.25, 0.39, 0.41, 0.7, 0.95, 1.5] {
        let cpu = pose::at_time(&g, &g.json["animations"][0], t, "");
        let c = check_shot(
            &gpu,
            &mut shots,
            &m,
            &g,
            &cam,
            Some(0),
            t,
            &cpu,
            &mut failures,
            &format!("t={t}"),
        );
        silhouettes.push(c.silhouette);
    }
    // The STEP at 0.4 changes the rotation at once.
    let step = silhouettes[2].differing(&silhouettes[3]);
    assert!(
        step > 100,
        "the STEP rotation did not switch: {step} pixels"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Rewrites the walker's one JOINTS/WEIGHTS set into two sets with the same joints and half
/// the weights each: the same skin, for a player that reads every set.
fn split_into_two_sets(doc: &mut Document) {
    let typed = doc.typed().unwrap();
    let prim = typed.meshes().next().unwrap().primitives().next().unwrap();
    let w = prim.get(&::gltf::mesh::Semantic::Weights(0)).unwrap();
    let weights = celhull::asset::accessor::read_vec4(doc, &w, "WEIGHTS_0").unwrap();
    let half: Vec<[f32; 4]> = weights.iter().map(|w| w.map(|c| c * 0.5)).collect();
    let a = doc.push_vec4(&half, celhull::asset::document::component::F32, false, None);
    let b = doc.push_vec4(&half, celhull::asset::document::component::F32, false, None);
    let attributes = &mut doc.array_mut("meshes")[0]["primitives"][0]["attributes"];
    attributes["JOINTS_1"] = attributes["JOINTS_0"].clone();
    attributes["WEIGHTS_0"] = json!(a);
    attributes["WEIGHTS_1"] = json!(b);
}

#[test]
fn a_second_joints_and_weights_set_is_skinned_too() {
    let Some(gpu) = gpu() else { return };
    let one = load_doc(&synth::walker(3_000, "one.glb"));
    let mut doc = synth::walker(3_000, "two.glb");
    split_into_two_sets(&mut doc);
    let two = load_doc(&doc);
    assert_eq!(two.primitives[0].skinning.as_ref().unwrap().sets, 2);
    let cam = Camera::framing(one.animation_bounds(Some(0)), DEFAULT_VIEW);
    for t in [0.3, 0.7] {
        let mut a = Shots::new(&gpu, &one, (S, S)).unwrap();
        let mut b = Shots::new(&gpu, &two, (S, S)).unwrap();
        a.pose(&gpu, &one, Some(0), t);
        b.pose(&gpu, &two, Some(0), t);
        let pa = a.render(&gpu, &cam, &plain(false), false).unwrap();
        let pb = b.render(&gpu, &cam, &plain(false), false).unwrap();
        let (ia, ib) = (Img { w: S, h: S, px: pa }, Img { w: S, h: S, px: pb });
        let differing = ia.silhouette().differing(&ib.silhouette());
        assert!(ia.silhouette().count() > 500);
        assert!(differing <= 4, "t={t}: {differing} pixels differ");
    }
}

/// A sphere with one morph target whose NORMAL deltas turn every normal around (-2n) and a
/// small POSITION delta; and the same sphere skinned to one joint.
fn sphere_rigs() -> (Document, Document) {
    let sphere = synth::uv_sphere(1.0, 32, 16);
    let mut morph = synth::document("morph.glb");
    let material = morph.push("materials", synth::lit_material([0.8, 0.8, 0.8, 1.0]));
    let mut prim = synth::primitive(&mut morph, &sphere, material);
    let flip: Vec<[f32; 3]> = sphere.normals.iter().map(|n| n.map(|c| -2.0 * c)).collect();
    let shrink: Vec<[f32; 3]> = sphere
        .positions
        .iter()
        .map(|p| p.map(|c| -0.2 * c))
        .collect();
    prim["targets"] = json!([{
        "POSITION": morph.push_vec3(&shrink, None),
        "NORMAL": morph.push_vec3(&flip, None)
    }]);
    let mesh = morph.push("meshes", json!({ "primitives": [prim], "weights": [1.0] }));
    let node = morph.push("nodes", json!({ "mesh": mesh }));
    synth::scene(&mut morph, &[node]);

    let mut skin = synth::document("skin.glb");
    let material = skin.push("materials", synth::lit_material([0.8, 0.8, 0.8, 1.0]));
    let mut prim = synth::primitive(&mut skin, &sphere, material);
    let n = sphere.positions.len();
    let joints = skin.push_vec4(
        &vec![[0.0; 4]; n],
        celhull::asset::document::component::U8,
        false,
        None,
    );
    let weights = skin.push_vec4(
        &vec![[1.0, 0.0, 0.0, 0.0]; n],
        celhull::asset::document::component::F32,
        false,
        None,
    );
    prim["attributes"]["JOINTS_0"] = json!(joints);
    prim["attributes"]["WEIGHTS_0"] = json!(weights);
    let mesh = skin.push("meshes", json!({ "primitives": [prim] }));
    // The joint turns the sphere over and squashes it; its bind pose is a translation.
    let joint = skin.push(
        "nodes",
        json!({"translation": [0.0, 0.5, 0.0], "rotation": Quat::from_rotation_x(2.5).to_array(),
               "scale": [1.0, 0.5, 1.0]}),
    );
    let ibm = skin.push_mat4(
        &[Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0))
            .inverse()
            .to_cols_array()],
        None,
    );
    skin.push(
        "skins",
        json!({"joints": [joint], "inverseBindMatrices": ibm}),
    );
    let node = skin.push("nodes", json!({ "mesh": mesh, "skin": 0 }));
    synth::scene(&mut skin, &[joint, node]);
    (morph, skin)
}

#[test]
fn morphed_and_skinned_normals_shade_like_the_shape_they_give() {
    let Some(gpu) = gpu() else { return };
    let (morph, skin) = sphere_rigs();
    let view = Vec3::new(0.3, 0.4, 1.0);
    // Morph: the normals turned around by the target light the sphere from behind; the same
    // shrunken sphere with inverted normals, unmorphed, must look the same.
    let morphed = load_doc(&morph);
    let mut inverted = synth::uv_sphere(0.8, 32, 16);
    for n in &mut inverted.normals {
        *n = n.map(|c| -c);
    }
    let reference = load_doc(&synth::body(&inverted, [0.8, 0.8, 0.8, 1.0], "ref.glb"));
    let cam = Camera::framing(reference.bounds, view);
    let render = |m: &Model| Img {
        w: 96,
        h: 96,
        px: celhull_player::render_model_with(&gpu, m, (96, 96), &cam, &plain(false), false)
            .unwrap(),
    };
    let (a, b) = (render(&morphed), render(&reference));
    assert_eq!(morphed.bounds, reference.bounds, "exact posed bounds");
    let off = a.differing(&b, 3);
    assert!(a.count(Class::Lit) > 1000);
    assert!(off < 40, "morphed normals: {off} pixels differ");

    // Skin: one joint places the sphere as a node with the same transform would.
    let skinned = load_doc(&skin);
    let m = Mat4::from_scale_rotation_translation(
        Vec3::new(1.0, 0.5, 1.0),
        Quat::from_rotation_x(2.5),
        Vec3::new(0.0, 0.5, 0.0),
    ) * Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)).inverse();
    let (scale, rotation, translation) = m.to_scale_rotation_translation();
    let mut rigid = synth::document("rigid.glb");
    let material = rigid.push("materials", synth::lit_material([0.8, 0.8, 0.8, 1.0]));
    let prim = synth::primitive(&mut rigid, &synth::uv_sphere(1.0, 32, 16), material);
    let mesh = rigid.push("meshes", json!({ "primitives": [prim] }));
    let node = rigid.push(
        "nodes",
        json!({"mesh": mesh, "translation": translation.to_array(), "rotation": rotation.to_array(), "scale": scale.to_array()}),
    );
    synth::scene(&mut rigid, &[node]);
    let rigid = load_doc(&rigid);
    let cam = Camera::framing(rigid.bounds, view);
    let render = |m: &Model| Img {
        w: 96,
        h: 96,
        px: celhull_player::render_model_with(&gpu, m, (96, 96), &cam, &plain(false), false)
            .unwrap(),
    };
    let (a, b) = (render(&skinned), render(&rigid));
    let off = a.differing(&b, 3);
    assert!(a.count(Class::Lit) > 1000);
    assert!(off < 40, "skinned normals: {off} pixels differ");
}

fn player(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_celhull-player"))
        .args(args)
        .output()
        .expect("the player runs")
}

fn png_img(path: &Path) -> Img {
    let img = image::open(path).expect("PNG").to_rgba8();
    Img {
        w: img.width(),
        h: img.height(),
        px: img.into_raw(),
    }
}

#[test]
fn the_command_line_poses_shots_and_benches_animations() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let baked = bake_into(
        synth::walker(2_000, "walker.glb"),
        dir.path(),
        "walker",
        WIDTH,
    );
    let file = baked.to_str().unwrap();
    let shot = |name: &str, extra: &[&str]| -> Img {
        let out = dir.path().join(name);
        let mut args = vec![
            file,
            "--shot",
            out.to_str().unwrap(),
            "--size",
            "96x96",
            "--bands",
            "off",
        ];
        args.extend_from_slice(extra);
        let o = player(&args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        png_img(&out)
    };
    let early = shot("early.png", &["--animation", "walk", "--time", "0.25"]);
    let by_index = shot("index.png", &["--animation", "0", "--time", "0.25"]);
    let late = shot("late.png", &["--animation", "walk", "--time", "0.75"]);
    // --time alone poses the first animation.
    let first = shot("first.png", &["--time", "0.25"]);
    let bare = shot(
        "bare.png",
        &["--animation", "walk", "--time", "0.25", "--outlines", "off"],
    );
    assert_eq!(early.px, by_index.px, "a name and its index pose alike");
    assert_eq!(early.px, first.px);
    assert!(
        early.silhouette().differing(&late.silhouette()) > 20,
        "two times of the walk look alike"
    );
    assert!(early.count(Class::Dark) > 50, "the outline is drawn");
    assert_eq!(bare.count(Class::Dark), 0, "--outlines off draws no hull");
    assert!(bare.count(Class::Lit) > 300);

    // Bad animation arguments: one line naming the file, exit 1.
    let o = player(&[file, "--shot", "x.png", "--animation", "dance"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("walker.glb") && err.contains("\"walk\"") && err.trim().lines().count() == 1,
        "{err}"
    );
    let still = dir.path().join("still.glb");
    std::fs::write(
        &still,
        synth::body(&synth::uv_sphere(1.0, 8, 4), [1.0; 4], "still.glb")
            .to_glb()
            .unwrap(),
    )
    .unwrap();
    let o = player(&[still.to_str().unwrap(), "--shot", "x.png", "--time", "1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("still.glb") && err.contains("animation"),
        "{err}"
    );

    // The bench plays the animation and times the pose pass.
    let o = player(&[
        "bench",
        file,
        "--animation",
        "walk",
        "--frames",
        "3",
        "--size",
        "64x64",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let r = &v["results"][0];
    assert_eq!(r["animation"], "walk");
    assert!(r["skinned_vertices"].as_u64().unwrap() > 1000);
    assert_eq!(r["morphed_vertices"], 0);
    if v["device"].as_str().is_some_and(|d| d.contains("llvmpipe")) {
        // lavapipe has timestamp queries: the pose pass has a GPU time in both modes.
        assert!(r["gpu_ms"]["plain_pose"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["gpu_ms"]["cel_pose"].as_f64().unwrap() > 0.0, "{r}");
    }
}
