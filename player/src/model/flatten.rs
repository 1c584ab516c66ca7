//! Flattening the default scene: the node walk that places each mesh's primitives as draws,
//! each glTF primitive read into an indexed triangle list, and bounds.

use std::collections::HashMap;

use celhull::Document;
use celhull::asset::accessor;
use celhull::asset::animation::default_weights;
use celhull::asset::document::{Role, role_of};
use celhull::asset::scene::Bounds;
use glam::Vec3;

use super::{Draw, Material, Model, MorphTarget, Primitive, Skinning, VertexAttrs};
use crate::error::Result;

/// Walks the nodes the default scene shows and pushes a draw for each triangle primitive of
/// their meshes, building each primitive once.
pub(super) fn draws(doc: &Document, typed: &gltf::Document, model: &mut Model) -> Result<()> {
    let default_material = model.materials.len() - 1;
    let mut built: HashMap<(usize, usize), Option<usize>> = HashMap::new();
    let mut seen = vec![false; typed.nodes().len()];
    let shown = model.rig.scene.shown.clone();
    for n in shown {
        if std::mem::replace(&mut seen[n], true) {
            continue;
        }
        let Some(node) = typed.nodes().nth(n) else {
            continue;
        };
        let Some(mesh) = node.mesh() else { continue };
        let world = model.rig.scene.world[n];
        for p in mesh.primitives() {
            let key = (mesh.index(), p.index());
            let index = match built.get(&key) {
                Some(&i) => i,
                None => {
                    let prim = primitive(doc, &mesh, &p, &model.materials, default_material)?;
                    let i = prim.map(|b| {
                        model.primitives.push(b);
                        model.primitives.len() - 1
                    });
                    built.insert(key, i);
                    i
                }
            };
            let Some(i) = index else { continue };
            if model.primitives[i]
                .line
                .as_ref()
                .is_some_and(|l| l.offsets.is_empty())
            {
                recover_offsets(model, i, n, node.skin().map(|s| s.index()));
            }
            let prim = &model.primitives[i];
            let skin = match (&prim.skinning, node.skin()) {
                (Some(s), Some(skin)) => {
                    let count = model.rig.skins[skin.index()].joints.len() as u32;
                    if let Some(bad) = s.joints.iter().flatten().find(|&&j| j >= count) {
                        return Err(doc
                            .error(format!(
                                "meshes[{}].primitives[{}]: JOINTS refers to joint {bad}, but skins[{}] has {count}",
                                mesh.index(),
                                p.index(),
                                skin.index()
                            ))
                            .into());
                    }
                    Some(skin.index())
                }
                _ => None,
            };
            let mut weights = default_weights(&node);
            weights.resize(prim.targets.len(), 0.0);
            model.draws.push(Draw {
                primitive: i,
                node: n,
                world,
                mirrored: world.determinant() < 0.0,
                skin,
                weights,
            });
        }
    }
    Ok(())
}

/// Builds one primitive as an indexed triangle list; `None` for points and lines.
fn primitive(
    doc: &Document,
    mesh: &gltf::Mesh,
    p: &gltf::Primitive,
    materials: &[Material],
    default_material: usize,
) -> Result<Option<Primitive>> {
    use gltf::mesh::Semantic;
    let at = format!("meshes[{}].primitives[{}]", mesh.index(), p.index());
    let material = p.material().index().unwrap_or(default_material);
    let mat = &materials[material];
    let pos_acc = p
        .get(&Semantic::Positions)
        .ok_or_else(|| doc.error(format!("{at} has no POSITION")))?;
    let positions: Vec<[f32; 3]> = accessor::read_vec3(doc, &pos_acc, &format!("{at} POSITION"))?
        .into_iter()
        .map(|v| v.to_array())
        .collect();
    let r = Reader {
        doc,
        at,
        vcount: positions.len(),
    };
    let Some(indices) = r.triangles(p)? else {
        return Ok(None);
    };

    let normals = match p.get(&Semantic::Normals) {
        Some(a) => Some(
            r.vec3s(&a, "NORMAL".into())?
                .into_iter()
                .map(|n| Vec3::from(n).normalize_or(Vec3::Z).to_array())
                .collect::<Vec<_>>(),
        ),
        None => None,
    };
    let attrs = r.vertex_attrs(p, mat.uv_set)?;
    let skinning = r.skinning(p)?;
    let mut targets = r.morph_targets(p)?;

    let prim_json = doc
        .array("meshes")
        .get(mesh.index())
        .and_then(|m| m.get("primitives"))
        .and_then(|ps| ps.get(p.index()));
    let hull = mat.outline || prim_json.and_then(role_of) == Some(Role::Hull);
    let line = if hull {
        super::offsets::read(doc, p, prim_json, &r.at, r.vcount, &mut targets)?
    } else {
        None
    };
    let body = Bounds::of(&positions.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>());
    let bounds = if body.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (body.min, body.max)
    };
    let joint_boxes = match &skinning {
        Some(s) => joint_boxes(s, &positions),
        None => Vec::new(),
    };
    let target_boxes = target_boxes(&targets);
    Ok(Some(Primitive {
        positions,
        normals,
        attrs,
        indices,
        material,
        hull,
        bounds,
        skinning,
        targets,
        joint_boxes,
        target_boxes,
        line,
    }))
}

/// Recover primitive `i`'s hull offsets from its own shape (its file has no
/// `_OUTLINE_OFFSET`), in world space as node `node` shows it in the rest pose (through its
/// skin `skin`, if any).
fn recover_offsets(model: &mut Model, i: usize, node: usize, skin: Option<usize>) {
    let world = model.rig.scene.world[node];
    let joints: Option<Vec<glam::Mat4>> = skin.and_then(|s| model.rig.skins.get(s)).map(|s| {
        s.joints
            .iter()
            .zip(&s.inverse_bind)
            .map(|(&j, ibm)| model.rig.scene.world.get(j).copied().unwrap_or(world) * *ibm)
            .collect()
    });
    let p = &mut model.primitives[i];
    let Some(line) = p.line.as_mut() else { return };
    let matrix = |v: usize| -> glam::Mat4 {
        match (&joints, &p.skinning) {
            (Some(joints), Some(s)) => {
                let mut m = glam::Mat4::ZERO;
                for k in v * s.sets..(v + 1) * s.sets {
                    for c in 0..4 {
                        let w = s.weights[k][c];
                        if let (true, Some(j)) = (w != 0.0, joints.get(s.joints[k][c] as usize)) {
                            m += *j * w;
                        }
                    }
                }
                m
            }
            _ => world,
        }
    };
    line.offsets = super::offsets::recover(
        &p.positions,
        &p.indices,
        &mut p.targets,
        line.width,
        &matrix,
    );
}

/// Reads one primitive's accessors: names them in errors (`meshes[m].primitives[p] NAME`) and
/// checks their element counts against POSITION's.
struct Reader<'a> {
    doc: &'a Document,
    /// `meshes[m].primitives[p]`.
    at: String,
    /// POSITION's element count.
    vcount: usize,
}

impl Reader<'_> {
    /// The attribute `s` of this primitive, as errors name it.
    fn what(&self, s: &str) -> String {
        let at = &self.at;
        format!("{at} {s}")
    }

    /// An error unless `n`, the element count of attribute `name`, is POSITION's.
    fn same_count(&self, name: String, n: usize) -> Result<()> {
        let (at, vcount) = (&self.at, self.vcount);
        if n == vcount {
            Ok(())
        } else {
            Err(self
                .doc
                .error(format!(
                    "{at} {name} has {n} elements, POSITION has {vcount}"
                ))
                .into())
        }
    }

    /// A VEC3 attribute with one element per vertex.
    fn vec3s(&self, acc: &gltf::Accessor, name: String) -> Result<Vec<[f32; 3]>> {
        let v: Vec<[f32; 3]> = accessor::read_vec3(self.doc, acc, &self.what(&name))?
            .into_iter()
            .map(|v| v.to_array())
            .collect();
        self.same_count(name, v.len())?;
        Ok(v)
    }

    /// The triangle list (indices checked against the vertex count, strips and fans
    /// unrolled); `None` for points and lines.
    fn triangles(&self, p: &gltf::Primitive) -> Result<Option<Vec<u32>>> {
        use gltf::mesh::Mode;
        let (doc, at, vcount) = (self.doc, &self.at, self.vcount);
        let raw_idx = match p.indices() {
            Some(a) => accessor::read_indices(doc, &a, &self.what("indices"))?,
            None => (0..vcount as u32).collect(),
        };
        if let Some(&bad) = raw_idx.iter().find(|&&i| i as usize >= vcount) {
            return Err(doc
                .error(format!(
                    "{at}: index {bad} is beyond the vertex count {vcount}"
                ))
                .into());
        }
        let indices: Vec<u32> = match p.mode() {
            Mode::Triangles => raw_idx[..raw_idx.len() / 3 * 3].to_vec(),
            Mode::TriangleStrip => (0..raw_idx.len().saturating_sub(2))
                .flat_map(|i| {
                    if i % 2 == 0 {
                        [raw_idx[i], raw_idx[i + 1], raw_idx[i + 2]]
                    } else {
                        [raw_idx[i + 1], raw_idx[i], raw_idx[i + 2]]
                    }
                })
                .collect(),
            Mode::TriangleFan => (1..raw_idx.len().saturating_sub(1))
                .flat_map(|i| [raw_idx[0], raw_idx[i], raw_idx[i + 1]])
                .collect(),
            _ => return Ok(None),
        };
        Ok(Some(indices))
    }

    /// UVs of TEXCOORD_`uv_set` and colours of COLOR_0 (zero UVs and white when absent).
    fn vertex_attrs(&self, p: &gltf::Primitive, uv_set: u32) -> Result<Vec<VertexAttrs>> {
        use gltf::mesh::Semantic;
        let mut attrs = vec![
            VertexAttrs {
                uv: [0.0, 0.0],
                color: [255; 4],
            };
            self.vcount
        ];
        if let Some(a) = p.get(&Semantic::TexCoords(uv_set)) {
            let name = format!("TEXCOORD_{}", uv_set);
            let uvs = accessor::read_vec2(self.doc, &a, &self.what(&name))?;
            self.same_count(name, uvs.len())?;
            for (v, uv) in attrs.iter_mut().zip(uvs) {
                v.uv = uv;
            }
        }
        if let Some(a) = p.get(&Semantic::Colors(0)) {
            let colors = accessor::read_vec4(self.doc, &a, &self.what("COLOR_0"))?;
            self.same_count("COLOR_0".into(), colors.len())?;
            let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            for (v, c) in attrs.iter_mut().zip(colors) {
                v.color = c.map(q);
            }
        }
        Ok(attrs)
    }

    /// Every JOINTS_n / WEIGHTS_n pair, from set 0 up to the first missing one; `None` without
    /// JOINTS_0 and WEIGHTS_0.
    fn skinning(&self, p: &gltf::Primitive) -> Result<Option<Skinning>> {
        use gltf::mesh::Semantic;
        type Set = (Vec<[u16; 4]>, Vec<[f32; 4]>);
        let mut sets: Vec<Set> = Vec::new();
        loop {
            let s = sets.len() as u32;
            let (Some(j), Some(w)) = (p.get(&Semantic::Joints(s)), p.get(&Semantic::Weights(s)))
            else {
                break;
            };
            let joints = accessor::read_joints(self.doc, &j, &self.what(&format!("JOINTS_{s}")))?;
            let weights = accessor::read_vec4(self.doc, &w, &self.what(&format!("WEIGHTS_{s}")))?;
            self.same_count(format!("JOINTS_{s}"), joints.len())?;
            self.same_count(format!("WEIGHTS_{s}"), weights.len())?;
            sets.push((joints, weights));
        }
        let vcount = self.vcount;
        Ok((!sets.is_empty()).then(|| {
            let mut s = Skinning {
                sets: sets.len(),
                joints: Vec::with_capacity(vcount * sets.len()),
                weights: Vec::with_capacity(vcount * sets.len()),
            };
            for v in 0..vcount {
                for (j, w) in &sets {
                    s.joints.push(j[v].map(u32::from));
                    s.weights.push(w[v]);
                }
            }
            s
        }))
    }

    /// The morph targets' POSITION and NORMAL deltas.
    fn morph_targets(&self, p: &gltf::Primitive) -> Result<Vec<MorphTarget>> {
        let mut targets = Vec::new();
        for (t, target) in p.morph_targets().enumerate() {
            let positions = match target.positions() {
                Some(a) => Some(self.vec3s(&a, format!("targets[{t}].POSITION"))?),
                None => None,
            };
            let normals = match target.normals() {
                Some(a) => Some(self.vec3s(&a, format!("targets[{t}].NORMAL"))?),
                None => None,
            };
            targets.push(MorphTarget {
                positions,
                normals,
                offsets: None,
            });
        }
        Ok(targets)
    }
}

/// For each joint that moves a vertex of `positions`, the box of the vertices it moves.
fn joint_boxes(s: &Skinning, positions: &[[f32; 3]]) -> Vec<(u32, Bounds)> {
    let mut boxes: HashMap<u32, Bounds> = HashMap::new();
    for (k, (j, w)) in s.joints.iter().zip(&s.weights).enumerate() {
        let pos = Vec3::from(positions[k / s.sets]);
        for c in 0..4 {
            if w[c] != 0.0 {
                boxes.entry(j[c]).or_insert(Bounds::EMPTY).add(pos);
            }
        }
    }
    let mut v: Vec<(u32, Bounds)> = boxes.into_iter().collect();
    v.sort_by_key(|(j, _)| *j);
    v
}

/// Per target, the box of its POSITION deltas (empty without them).
fn target_boxes(targets: &[MorphTarget]) -> Vec<Bounds> {
    targets
        .iter()
        .map(|t| match &t.positions {
            Some(d) => Bounds::of(&d.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>()),
            None => Bounds::EMPTY,
        })
        .collect()
}

/// Min and max of a point set (a zero box at the origin when empty).
pub fn bounds_of(points: &[[f32; 3]]) -> (Vec3, Vec3) {
    let b = Bounds::of(&points.iter().map(|&p| Vec3::from(p)).collect::<Vec<_>>());
    if b.is_empty() {
        (Vec3::ZERO, Vec3::ZERO)
    } else {
        (b.min, b.max)
    }
}
