//! A small VRM 1.0 avatar: a humanoid skeleton in T-pose, a skinned body of tubes, a face mesh
//! with two morph targets (`aa`, `blink`) bound to VRM expressions, MToon materials whose own
//! outlines vary (the skin's in world units with a width texture and the lighting mix, the
//! hair's in screen units, the cloth and eyes without), a spring-bone ponytail and a wave
//! animation. It exercises what a real VRoid export does to celhull: VRM extensions pointing at
//! nodes, meshes, morph targets and materials, skins, morphs, and MToon outlines. The same
//! avatar as VRM 0.x ([`avatar_vrm0_document`]) carries its outlines in UniVRM's
//! `materialProperties`.

use crate::asset::document::{Container, Document};
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};
use std::f32::consts::TAU;
use std::path::Path;

/// The skeleton: name, parent, offset from the parent (metres; the avatar faces +Z, its left
/// is +X, as VRM 1.0 asks).
const BONES: &[(&str, Option<usize>, [f32; 3])] = &[
    ("hips", None, [0.0, 0.95, 0.0]),
    ("spine", Some(0), [0.0, 0.1, 0.0]),
    ("chest", Some(1), [0.0, 0.15, 0.0]),
    ("neck", Some(2), [0.0, 0.2, 0.0]),
    ("head", Some(3), [0.0, 0.08, 0.0]),
    ("leftUpperArm", Some(2), [0.18, 0.15, 0.0]),
    ("leftLowerArm", Some(5), [0.26, 0.0, 0.0]),
    ("leftHand", Some(6), [0.24, 0.0, 0.0]),
    ("rightUpperArm", Some(2), [-0.18, 0.15, 0.0]),
    ("rightLowerArm", Some(8), [-0.26, 0.0, 0.0]),
    ("rightHand", Some(9), [-0.24, 0.0, 0.0]),
    ("leftUpperLeg", Some(0), [0.09, -0.05, 0.0]),
    ("leftLowerLeg", Some(11), [0.0, -0.42, 0.0]),
    ("leftFoot", Some(12), [0.0, -0.4, 0.0]),
    ("rightUpperLeg", Some(0), [-0.09, -0.05, 0.0]),
    ("rightLowerLeg", Some(14), [0.0, -0.42, 0.0]),
    ("rightFoot", Some(15), [0.0, -0.4, 0.0]),
    ("hair1", Some(4), [0.0, 0.14, -0.1]),
    ("hair2", Some(17), [0.0, -0.12, -0.06]),
];

/// MToon's own outline of a material (VRM 1.0's terms).
#[derive(Clone, Copy)]
enum Outline {
    /// No outline.
    None,
    /// worldCoordinates: width (metres), colour (linear), lighting mix, and the width texture
    /// (its G channel: the full width above the middle of each part's UVs, 3/8 of it below).
    World(f32, [f32; 3], f32),
    /// screenCoordinates: width (a share of the screen height), colour, lighting mix.
    Screen(f32, [f32; 3], f32),
}

/// Materials: name, base colour, MToon shade colour, MToon's own outline.
const MATERIALS: &[(&str, [f32; 3], [f32; 3], Outline)] = &[
    (
        "Skin",
        [1.0, 0.8, 0.7],
        [0.9, 0.6, 0.55],
        Outline::World(0.004, [0.25, 0.1, 0.1], 1.0),
    ),
    ("Cloth", [0.2, 0.35, 0.8], [0.1, 0.18, 0.5], Outline::None),
    (
        "Hair",
        [0.35, 0.2, 0.1],
        [0.2, 0.1, 0.05],
        Outline::Screen(0.003, [0.06, 0.02, 0.01], 0.5),
    ),
    ("Eye", [0.08, 0.08, 0.1], [0.05, 0.05, 0.08], Outline::None),
];
/// The width texture's G channel below the middle of the UVs (of 255).
const THIN_G: u8 = 96;
const SKIN: usize = 0;
const CLOTH: usize = 1;
const HAIR: usize = 2;
const EYE: usize = 3;

/// Vertex data of one primitive being built.
#[derive(Default)]
struct Part {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    joints: Vec<[f32; 4]>,
    weights: Vec<[f32; 4]>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
}

impl Part {
    fn vertex(&mut self, p: Vec3, n: Vec3, uv: [f32; 2], skin: [(usize, f32); 2]) -> u32 {
        self.uvs.push(uv.map(|c| (c * 1e6).round() / 1e6));
        self.positions.push(round(p));
        self.normals.push(n.normalize_or(Vec3::Y).to_array());
        // A joint with no weight is joint 0, as validators ask.
        let second = if skin[1].1 > 0.0 { skin[1].0 } else { 0 };
        self.joints
            .push([skin[0].0 as f32, second as f32, 0.0, 0.0]);
        self.weights.push([skin[0].1, skin[1].1, 0.0, 0.0]);
        self.positions.len() as u32 - 1
    }

    /// A closed tube from `a` to `b` (radii `ra`, `rb`), skinned to `bone`, blending into
    /// `next` (the bone at `b`) over its last third and into `prev` over its first.
    fn tube(&mut self, (a, ra): (Vec3, f32), (b, rb): (Vec3, f32), bones: [Option<usize>; 3]) {
        const SIDES: usize = 8;
        const RINGS: usize = 4;
        let [prev, bone, next] = bones;
        let bone = bone.unwrap_or(0);
        let axis = (b - a).normalize();
        let side = axis.any_orthonormal_vector();
        let up = axis.cross(side);
        let skin_at = |t: f32| -> [(usize, f32); 2] {
            let to_next = next.map_or(0.0, |_| 0.5 * ((t - 0.67) / 0.33).clamp(0.0, 1.0));
            let to_prev = prev.map_or(0.0, |_| 0.5 * ((0.33 - t) / 0.33).clamp(0.0, 1.0));
            match (to_next > 0.0, to_prev > 0.0) {
                (true, _) => [(bone, 1.0 - to_next), (next.unwrap_or(bone), to_next)],
                (_, true) => [(bone, 1.0 - to_prev), (prev.unwrap_or(bone), to_prev)],
                _ => [(bone, 1.0), (bone, 0.0)],
            }
        };
        let base = self.positions.len() as u32;
        for r in 0..RINGS {
            let t = r as f32 / (RINGS - 1) as f32;
            let centre = a.lerp(b, t);
            let radius = ra + (rb - ra) * t;
            for s in 0..SIDES {
                let angle = TAU * s as f32 / SIDES as f32;
                let n = side * angle.cos() + up * angle.sin();
                let uv = [s as f32 / SIDES as f32, t];
                self.vertex(centre + n * radius, n, uv, skin_at(t));
            }
        }
        let ring = |r: usize, s: usize| base + (r * SIDES + s % SIDES) as u32;
        for r in 0..RINGS - 1 {
            for s in 0..SIDES {
                let (p, q) = (ring(r, s), ring(r, s + 1));
                let (p2, q2) = (ring(r + 1, s), ring(r + 1, s + 1));
                self.indices.extend([p, q, q2, p, q2, p2]);
            }
        }
        // Flat caps (their own vertices: a hard edge the weld must close).
        for (end, centre, t, dir) in [(0, a, 0.0, -axis), (RINGS - 1, b, 1.0, axis)] {
            let hub = self.vertex(centre, dir, [0.5, t], skin_at(t));
            let first = self.positions.len() as u32;
            for s in 0..SIDES {
                let p = Vec3::from_array(self.positions[ring(end, s) as usize]);
                let uv = self.uvs[ring(end, s) as usize];
                self.vertex(p, dir, uv, skin_at(t));
            }
            for s in 0..SIDES as u32 {
                let (p, q) = (first + s, first + (s + 1) % SIDES as u32);
                if end == 0 {
                    self.indices.extend([hub, q, p]);
                } else {
                    self.indices.extend([hub, p, q]);
                }
            }
        }
    }

    /// A UV sphere of `radius` at `centre`, squashed by `scale`, skinned to `bone`.
    fn sphere(&mut self, centre: Vec3, radius: f32, scale: Vec3, bone: usize) {
        const SEGS: usize = 12;
        const RINGS: usize = 8;
        let base = self.positions.len() as u32;
        for r in 0..=RINGS {
            let phi = std::f32::consts::PI * r as f32 / RINGS as f32;
            for s in 0..=SEGS {
                let theta = TAU * s as f32 / SEGS as f32;
                let n = Vec3::new(phi.sin() * theta.sin(), phi.cos(), phi.sin() * theta.cos());
                let p = centre + n * radius * scale;
                let uv = [s as f32 / SEGS as f32, r as f32 / RINGS as f32];
                self.vertex(p, n / scale, uv, [(bone, 1.0), (bone, 0.0)]);
            }
        }
        let at = |r: usize, s: usize| base + (r * (SEGS + 1) + s) as u32;
        for r in 0..RINGS {
            for s in 0..SEGS {
                let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
                if r > 0 {
                    self.indices.extend([a, c, b]);
                }
                if r < RINGS - 1 {
                    self.indices.extend([b, c, d]);
                }
            }
        }
    }
}

/// Positions on a 1e-6 grid: the same file whatever the libm.
fn round(p: Vec3) -> [f32; 3] {
    (p * 1e6).round().to_array().map(|c| c / 1e6)
}

/// The bind-pose world positions of the bones.
fn bone_positions() -> Vec<Vec3> {
    let mut out: Vec<Vec3> = Vec::with_capacity(BONES.len());
    for &(_, parent, offset) in BONES {
        let base = parent.map_or(Vec3::ZERO, |p| out[p]);
        out.push(base + Vec3::from_array(offset));
    }
    out
}

fn bone(name: &str) -> usize {
    BONES.iter().position(|b| b.0 == name).unwrap_or(0)
}

/// The index of the width texture (the only texture).
const WIDTH_TEXTURE: usize = 0;

fn mtoon(name: &str, base: [f32; 3], shade: [f32; 3], outline: Outline) -> Value {
    let mut ext = json!({
        "specVersion": "1.0",
        "shadeColorFactor": shade,
        "shadingToonyFactor": 0.9,
        "shadingShiftFactor": 0.0,
    });
    match outline {
        Outline::None => ext["outlineWidthMode"] = json!("none"),
        Outline::World(width, color, mix) => {
            ext["outlineWidthMode"] = json!("worldCoordinates");
            ext["outlineWidthFactor"] = json!(width);
            ext["outlineColorFactor"] = json!(color);
            ext["outlineLightingMixFactor"] = json!(mix);
            ext["outlineWidthMultiplyTexture"] = json!({"index": WIDTH_TEXTURE});
        }
        Outline::Screen(width, color, mix) => {
            ext["outlineWidthMode"] = json!("screenCoordinates");
            ext["outlineWidthFactor"] = json!(width);
            ext["outlineColorFactor"] = json!(color);
            ext["outlineLightingMixFactor"] = json!(mix);
        }
    }
    json!({
        "name": name,
        "pbrMetallicRoughness": {
            "baseColorFactor": [base[0], base[1], base[2], 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": 1.0
        },
        "extensions": {"VRMC_materials_mtoon": ext}
    })
}

fn push_part(doc: &mut Document, part: &Part, material: usize, targets: &[Vec<[f32; 3]>]) -> Value {
    let mut attributes = serde_json::Map::new();
    attributes.insert(
        "POSITION".into(),
        json!(doc.push_vec3(&part.positions, None)),
    );
    attributes.insert("NORMAL".into(), json!(doc.push_vec3(&part.normals, None)));
    attributes.insert(
        "JOINTS_0".into(),
        json!(doc.push_vec4(
            &part.joints,
            crate::asset::document::component::U8,
            false,
            None
        )),
    );
    attributes.insert(
        "WEIGHTS_0".into(),
        json!(doc.push_floats(&part.weights, None)),
    );
    attributes.insert("TEXCOORD_0".into(), json!(doc.push_floats(&part.uvs, None)));
    let indices = doc.push_indices(&part.indices, part.positions.len(), None);
    let mut p = json!({"attributes": attributes, "indices": indices, "material": material});
    if !targets.is_empty() {
        let list: Vec<Value> = targets
            .iter()
            .map(|t| json!({"POSITION": doc.push_vec3(t, None)}))
            .collect();
        p["targets"] = Value::Array(list);
    }
    p
}

/// The avatar as a document (VRM 1.0, written as GLB under the name `avatar.vrm`).
///
/// Long because it is one generated model written out as data: its tubes, nodes, skin,
/// animation and VRM extension name the same bones, nodes and materials by index, and are
/// easiest to check against one another read together.
pub fn avatar_document() -> Document {
    let mut doc = Document::new(
        Path::new("avatar.vrm"),
        concat!("celhull samples ", env!("CARGO_PKG_VERSION")),
    );
    doc.container = Container::Glb;
    let at = bone_positions();
    for &(name, base, shade, outline) in MATERIALS {
        doc.push("materials", mtoon(name, base, shade, outline));
    }
    // MToon's width texture (linear; the G channel multiplies the skin's outline width).
    let width_png = super::art::png(4, 4, |_, v| [0, if v < 0.5 { 255 } else { THIN_G }, 0, 255]);
    let t = super::art::texture(
        &mut doc,
        "outline width",
        &width_png,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    debug_assert_eq!(t, WIDTH_TEXTURE);

    // The body: tubes along the bones (sleeves and trousers in cloth, forearms and hands in
    // skin), and the ponytail.
    let (mut cloth, mut skin, mut hair) = (Part::default(), Part::default(), Part::default());
    let b = |n: &str| Some(bone(n));
    cloth.tube(
        (at[0] - Vec3::Y * 0.08, 0.13),
        (at[1], 0.12),
        [None, b("hips"), b("spine")],
    );
    cloth.tube(
        (at[1], 0.12),
        (at[2], 0.13),
        [b("hips"), b("spine"), b("chest")],
    );
    // (each tube of the shirt starts as wide as the one below ends: no ledge at its seams)
    cloth.tube(
        (at[2], 0.13),
        (at[3], 0.1),
        [b("spine"), b("chest"), b("neck")],
    );
    skin.tube(
        (at[3], 0.04),
        (at[4], 0.04),
        [b("chest"), b("neck"), b("head")],
    );
    for side in ["left", "right"] {
        let (upper, lower, hand) = (
            bone(&format!("{side}UpperArm")),
            bone(&format!("{side}LowerArm")),
            bone(&format!("{side}Hand")),
        );
        let dir = (at[hand] - at[lower]).normalize();
        cloth.tube(
            (at[upper] - dir * 0.04, 0.045),
            (at[lower], 0.04),
            [b("chest"), Some(upper), Some(lower)],
        );
        skin.tube(
            (at[lower], 0.038),
            (at[hand], 0.032),
            [Some(upper), Some(lower), Some(hand)],
        );
        skin.tube(
            (at[hand], 0.03),
            (at[hand] + dir * 0.12, 0.026),
            [Some(lower), Some(hand), None],
        );
        let (thigh, shin, foot) = (
            bone(&format!("{side}UpperLeg")),
            bone(&format!("{side}LowerLeg")),
            bone(&format!("{side}Foot")),
        );
        cloth.tube(
            (at[thigh], 0.07),
            (at[shin], 0.055),
            [b("hips"), Some(thigh), Some(shin)],
        );
        cloth.tube(
            (at[shin], 0.05),
            (at[foot], 0.04),
            [Some(thigh), Some(shin), Some(foot)],
        );
        cloth.tube(
            (at[foot], 0.04),
            (at[foot] + Vec3::new(0.0, -0.04, 0.15), 0.035),
            [Some(shin), Some(foot), None],
        );
    }
    hair.tube(
        (at[17], 0.035),
        (at[18], 0.02),
        [b("head"), b("hair1"), b("hair2")],
    );
    hair.tube(
        (at[18], 0.02),
        (at[18] + Vec3::new(0.0, -0.1, -0.03), 0.01),
        [b("hair1"), b("hair2"), None],
    );

    // The face: a head and two eyes; `aa` opens the mouth region, `blink` closes the eyes.
    let head_centre = at[4] + Vec3::new(0.0, 0.1, 0.0);
    let (mut head, mut eyes) = (Part::default(), Part::default());
    head.sphere(head_centre, 0.12, Vec3::new(1.0, 1.05, 1.0), bone("head"));
    let eye_at = [0.045f32, -0.045].map(|x| head_centre + Vec3::new(x, 0.01, 0.105));
    for centre in eye_at {
        eyes.sphere(centre, 0.022, Vec3::new(1.0, 1.0, 0.5), bone("head"));
    }
    let aa = |p: &[f32; 3]| {
        let d = Vec3::from_array(*p) - head_centre;
        let mouth = ((d.z - 0.04) / 0.08).clamp(0.0, 1.0) * ((-d.y - 0.01) / 0.08).clamp(0.0, 1.0);
        round(Vec3::new(0.0, -0.03 * mouth, 0.0))
    };
    let blink = |p: &[f32; 3]| {
        let q = Vec3::from_array(*p);
        let centre = if q.x > head_centre.x {
            eye_at[0]
        } else {
            eye_at[1]
        };
        round(Vec3::new(0.0, (centre.y - q.y) * 0.9, 0.0))
    };
    let zero = |part: &Part| vec![[0.0f32; 3]; part.positions.len()];
    let head_targets = vec![head.positions.iter().map(aa).collect(), zero(&head)];
    let eye_targets = vec![zero(&eyes), eyes.positions.iter().map(blink).collect()];

    let body_prims = vec![
        push_part(&mut doc, &cloth, CLOTH, &[]),
        push_part(&mut doc, &skin, SKIN, &[]),
        push_part(&mut doc, &hair, HAIR, &[]),
    ];
    let face_prims = vec![
        push_part(&mut doc, &head, SKIN, &head_targets),
        push_part(&mut doc, &eyes, EYE, &eye_targets),
    ];
    doc.push("meshes", json!({"name": "Body", "primitives": body_prims}));
    doc.push(
        "meshes",
        json!({"name": "Face", "primitives": face_prims, "weights": [0.0, 0.0],
               "extras": {"targetNames": ["aa", "blink"]}}),
    );

    // Nodes: the bones (in order, so that node i is bone i), then the two mesh nodes.
    for (i, &(name, _, offset)) in BONES.iter().enumerate() {
        let children: Vec<usize> = (0..BONES.len())
            .filter(|&c| BONES[c].1 == Some(i))
            .collect();
        let mut node = json!({"name": name, "translation": offset});
        if !children.is_empty() {
            node["children"] = json!(children);
        }
        doc.push("nodes", node);
    }
    let ibm: Vec<[f32; 16]> = at
        .iter()
        .map(|p| Mat4::from_translation(-*p).to_cols_array())
        .collect();
    let ibm_view = doc.push_view(
        &ibm.as_flattened()
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect::<Vec<u8>>(),
        None,
        None,
    );
    let ibm_accessor = doc.push(
        "accessors",
        json!({"bufferView": ibm_view, "componentType": 5126, "count": BONES.len(), "type": "MAT4"}),
    );
    doc.push(
        "skins",
        json!({"name": "Armature", "inverseBindMatrices": ibm_accessor, "joints": (0..BONES.len()).collect::<Vec<_>>(), "skeleton": 0}),
    );
    let body = doc.push("nodes", json!({"name": "Body", "mesh": 0, "skin": 0}));
    let face = doc.push("nodes", json!({"name": "Face", "mesh": 1, "skin": 0}));
    doc.push(
        "scenes",
        json!({"name": "avatar", "nodes": [0, body, face]}),
    );
    doc.json.insert("scene".into(), json!(0));

    // A wave: the right arm up and down, the mouth open and shut.
    let times: Vec<f32> = (0..5).map(|k| k as f32 * 0.5).collect();
    let arm: Vec<[f32; 4]> = [0.0f32, 1.0, 0.4, 1.0, 0.0]
        .iter()
        .map(|&a| Quat::from_rotation_z(-a).to_array())
        .collect();
    let mouth: Vec<[f32; 1]> = [0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        .iter()
        .map(|&w| [w])
        .collect();
    let input = doc.push_keyframe_times(&times);
    let rotation = doc.push_keyframe_values(&arm);
    let weights = doc.push_keyframe_values(&mouth);
    doc.push(
        "animations",
        json!({"name": "wave", "samplers": [
            {"input": input, "output": rotation, "interpolation": "LINEAR"},
            {"input": input, "output": weights, "interpolation": "LINEAR"}
        ], "channels": [
            {"sampler": 0, "target": {"node": bone("rightUpperArm"), "path": "rotation"}},
            {"sampler": 1, "target": {"node": face, "path": "weights"}}
        ]}),
    );

    let human_bones: serde_json::Map<String, Value> = BONES
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.0.starts_with("hair"))
        .map(|(i, b)| (b.0.to_string(), json!({"node": i})))
        .collect();
    doc.json.insert(
        "extensions".into(),
        json!({
            "VRMC_vrm": {
                "specVersion": "1.0",
                "meta": {
                    "name": "celhull sample avatar",
                    "version": "1.0",
                    "authors": ["celhull"],
                    "licenseUrl": "https://vrm.dev/licenses/1.0/",
                    "avatarPermission": "everyone",
                    "commercialUsage": "corporation",
                    "creditNotation": "unnecessary",
                    "allowRedistribution": true,
                    "modification": "allowModificationRedistribution"
                },
                "humanoid": {"humanBones": human_bones},
                "firstPerson": {"meshAnnotations": [
                    {"node": body, "type": "auto"},
                    {"node": face, "type": "thirdPersonOnly"}
                ]},
                "lookAt": {"type": "bone", "offsetFromHeadBone": [0.0, 0.11, 0.1]},
                "expressions": {"preset": {
                    "aa": {"morphTargetBinds": [{"node": face, "index": 0, "weight": 1.0}]},
                    "blink": {"morphTargetBinds": [{"node": face, "index": 1, "weight": 1.0}]},
                    "angry": {"materialColorBinds": [{"material": SKIN, "type": "color", "targetValue": [1.0, 0.5, 0.45, 1.0]}]}
                }}
            },
            "VRMC_springBone": {
                "specVersion": "1.0",
                "colliders": [{"node": bone("head"), "shape": {"sphere": {"offset": [0.0, 0.1, 0.0], "radius": 0.12}}}],
                "colliderGroups": [{"name": "head", "colliders": [0]}],
                "springs": [{
                    "name": "ponytail",
                    "joints": [
                        {"node": bone("hair1"), "hitRadius": 0.02, "stiffness": 1.0, "gravityPower": 0.2, "gravityDir": [0.0, -1.0, 0.0], "dragForce": 0.4},
                        {"node": bone("hair2"), "hitRadius": 0.015, "stiffness": 1.0, "gravityPower": 0.2, "gravityDir": [0.0, -1.0, 0.0], "dragForce": 0.4}
                    ],
                    "colliderGroups": [0],
                    "center": 0
                }]
            }
        }),
    );
    for name in ["VRMC_vrm", "VRMC_springBone", "VRMC_materials_mtoon"] {
        doc.use_extension(name, false);
    }
    doc
}

/// The avatar as VRM 0.x (written as GLB under the name `avatar-vrm0.vrm`): the same geometry,
/// skin, animation and texture, with UniVRM's `VRM` extension in place of VRM 1.0's (its
/// humanoid, first person, blend shapes on the face mesh, secondary animation) and MToon 0.x's
/// `materialProperties`: the skin's outline in centimetres (`_OutlineWidthMode` 1) with its
/// width texture (R channel) and the mixed colour mode, the hair's as a share of the screen
/// (mode 2; UniVRM's unit is 0.5% of the height), sRGB colours.
///
/// Long because, like [`avatar_document`], it is one generated model written out as data: the
/// 0.x extension names the same bones, meshes and materials by index as the 1.0 one.
pub fn avatar_vrm0_document() -> Document {
    let mut doc = avatar_document();
    doc.path = Path::new("avatar-vrm0.vrm").to_path_buf();
    let v1 = doc
        .json
        .get("extensions")
        .and_then(|e| e.get("VRMC_vrm"))
        .cloned()
        .unwrap_or(Value::Null);
    let bones: Vec<Value> = v1
        .pointer("/humanoid/humanBones")
        .and_then(Value::as_object)
        .map(|b| {
            b.iter()
                .map(|(bone, n)| json!({"bone": bone, "node": n["node"], "useDefaultValues": true}))
                .collect()
        })
        .unwrap_or_default();
    let srgb = |c: [f32; 3]| {
        let e = c.map(|x| (crate::settings::color::linear_to_srgb(x) * 1e4).round() / 1e4);
        json!([e[0], e[1], e[2], 1.0])
    };
    let properties: Vec<Value> = MATERIALS
        .iter()
        .map(|&(name, base, shade, outline)| {
            let (mode, width, color, mix) = match outline {
                Outline::None => (0, 0.0, [0.0; 3], 0.0),
                // Centimetres in world mode; in screen mode, units of half a percent of the
                // screen height.
                Outline::World(w, c, m) => (1, w / 0.01, c, m),
                Outline::Screen(w, c, m) => (2, w / 0.005, c, m),
            };
            let mut p = json!({
                "name": name,
                "shader": "VRM/MToon",
                "renderQueue": 2000,
                "floatProperties": {
                    "_OutlineWidthMode": mode,
                    "_OutlineWidth": (width * 1e4f32).round() / 1e4,
                    "_OutlineColorMode": if mix > 0.0 { 1 } else { 0 },
                    "_OutlineLightingMix": mix,
                    "_ShadeToony": 0.9
                },
                "vectorProperties": {
                    "_Color": srgb(base),
                    "_ShadeColor": srgb(shade),
                    "_OutlineColor": srgb(color),
                    "_MainTex": [1.0, 1.0, 0.0, 0.0]
                },
                "textureProperties": {},
                "keywordMap": {},
                "tagMap": {"RenderType": "Opaque"}
            });
            if matches!(outline, Outline::World(..)) {
                // MToon 0.x reads its R channel, which this texture leaves at 0: a 0.x avatar
                // whose width texture is the 1.0 one's would lose its outline. So the 0.x file
                // reads a texture of its own (appended below), the same values in R.
                p["textureProperties"] = json!({"_OutlineWidthTexture": WIDTH_TEXTURE + 1});
            }
            p
        })
        .collect();
    let red_png = super::art::png(4, 4, |_, v| [if v < 0.5 { 255 } else { THIN_G }, 0, 0, 255]);
    let t = super::art::texture(
        &mut doc,
        "outline width (R)",
        &red_png,
        json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}),
    );
    debug_assert_eq!(t, WIDTH_TEXTURE + 1);
    let face_mesh = 1;
    let head = bone("head");
    doc.json.insert(
        "extensions".into(),
        json!({"VRM": {
            "exporterVersion": "celhull samples",
            "specVersion": "0.0",
            "meta": {"title": "celhull sample avatar (VRM 0.x)", "version": "1", "author": "celhull",
                     "allowedUserName": "Everyone", "commercialUssageName": "Allow",
                     "licenseName": "CC0"},
            "humanoid": {"humanBones": bones},
            "firstPerson": {"firstPersonBone": head, "firstPersonBoneOffset": {"x": 0, "y": 0.11, "z": 0.1},
                            "meshAnnotations": [{"mesh": 0, "firstPersonFlag": "Auto"},
                                                {"mesh": face_mesh, "firstPersonFlag": "ThirdPersonOnly"}]},
            "blendShapeMaster": {"blendShapeGroups": [
                {"name": "A", "presetName": "a", "binds": [{"mesh": face_mesh, "index": 0, "weight": 100}], "materialValues": []},
                {"name": "Blink", "presetName": "blink", "binds": [{"mesh": face_mesh, "index": 1, "weight": 100}], "materialValues": []}
            ]},
            "secondaryAnimation": {"boneGroups": [{"comment": "ponytail", "stiffiness": 1.0, "gravityPower": 0.2,
                                                    "gravityDir": {"x": 0, "y": -1, "z": 0}, "dragForce": 0.4,
                                                    "center": -1, "hitRadius": 0.02, "bones": [bone("hair1")],
                                                    "colliderGroups": [0]}],
                                   "colliderGroups": [{"node": head, "colliders": [{"offset": {"x": 0, "y": 0.1, "z": 0}, "radius": 0.12}]}]},
            "materialProperties": properties
        }}),
    );
    if let Some(Value::Array(materials)) = doc.json.get_mut("materials") {
        for m in materials.iter_mut().filter_map(Value::as_object_mut) {
            m.remove("extensions");
        }
    }
    doc.json.insert("extensionsUsed".into(), json!(["VRM"]));
    doc
}
