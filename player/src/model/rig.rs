//! The rig: skins, the rest pose and node animations, and the [`Model`] methods that pose the
//! scene (node matrices, morph weights, joint matrices, posed positions and bounds).

use celhull::Document;
use celhull::asset::accessor;
use celhull::asset::animation::{Animation, Pose};
use celhull::asset::scene::{Bounds, Scene};
use glam::{Mat4, Vec3};

use super::{Draw, Model};
use crate::error::{Error, Result};

/// A skin: joint nodes and their inverse bind matrices.
#[derive(Clone, Debug)]
pub struct Skin {
    /// Joint node indices.
    pub joints: Vec<usize>,
    /// One inverse bind matrix per joint.
    pub inverse_bind: Vec<Mat4>,
}

/// What poses the scene: the node hierarchy, its rest pose, skins and animations.
#[derive(Clone, Debug)]
pub struct Rig {
    /// Parents and rest world matrices.
    pub scene: Scene,
    /// Local transforms as the file has them.
    pub rest: Pose,
    /// Skins.
    pub skins: Vec<Skin>,
    /// Node animations.
    pub animations: Vec<Animation>,
}

/// The nodes at one moment: world matrices and animated morph weights.
#[derive(Clone, Debug)]
pub struct Posed {
    /// World matrix per node.
    pub world: Vec<Mat4>,
    /// Animated morph weights per node (`None`: the draw's own).
    pub weights: Vec<Option<Vec<f32>>>,
}

impl Model {
    /// The animation named `key`, or at index `key`.
    pub fn find_animation(&self, key: &str) -> Result<usize> {
        let animations = &self.rig.animations;
        if let Some(i) = animations
            .iter()
            .position(|a| a.name.as_deref() == Some(key))
        {
            return Ok(i);
        }
        if let Ok(i) = key.parse::<usize>()
            && i < animations.len()
        {
            return Ok(i);
        }
        let known: Vec<String> = animations
            .iter()
            .enumerate()
            .map(|(i, a)| match &a.name {
                Some(n) => format!("{i} {n:?}"),
                None => i.to_string(),
            })
            .collect();
        Err(Error::msg(if known.is_empty() {
            format!("no animation {key:?}: the file has no animations")
        } else {
            format!("no animation {key:?} (the file has {})", known.join(", "))
        }))
    }

    /// A display name for animation `i`.
    pub fn animation_name(&self, i: usize) -> String {
        match self.rig.animations.get(i).and_then(|a| a.name.clone()) {
            Some(n) => n,
            None => format!("animation {i}"),
        }
    }

    /// The nodes at time `t` (seconds) of `animation`, or in the rest pose for `None`.
    pub fn pose(&self, animation: Option<usize>, t: f32) -> Posed {
        let mut pose = self.rig.rest.clone();
        if let Some(a) = animation.and_then(|a| self.rig.animations.get(a)) {
            a.apply(t, &mut pose);
        }
        Posed {
            world: pose.world(&self.rig.scene),
            weights: pose.weights,
        }
    }

    /// The morph weights of draw `d` in `posed`, one per target of its primitive.
    pub fn weights(&self, d: &Draw, posed: &Posed) -> Vec<f32> {
        let n = self.primitives[d.primitive].targets.len();
        let mut w = posed.weights[d.node]
            .clone()
            .unwrap_or_else(|| d.weights.clone());
        w.resize(n, 0.0);
        w
    }

    /// The joint matrices (joint world times inverse bind) of draw `d`'s skin in `posed`.
    pub fn joint_matrices(&self, d: &Draw, posed: &Posed) -> Option<Vec<Mat4>> {
        let skin = &self.rig.skins[d.skin?];
        Some(
            skin.joints
                .iter()
                .zip(&skin.inverse_bind)
                .map(|(&j, ibm)| posed.world[j] * *ibm)
                .collect(),
        )
    }

    /// World-space points whose convex hull holds every vertex of draw `d` in `posed`: the
    /// corners of its joints' boxes as the joints place them (skins), or of its box (rigid),
    /// grown by the largest displacement its morph weights allow.
    pub fn hull_points(&self, d: &Draw, posed: &Posed) -> Vec<Vec3> {
        let p = &self.primitives[d.primitive];
        let (mut grow_lo, mut grow_hi) = (Vec3::ZERO, Vec3::ZERO);
        for (w, b) in self.weights(d, posed).iter().zip(&p.target_boxes) {
            if *w != 0.0 && !b.is_empty() {
                let (a, c) = (b.min * *w, b.max * *w);
                grow_lo += a.min(c);
                grow_hi += a.max(c);
            }
        }
        let grown = |b: &Bounds| Bounds {
            min: b.min + grow_lo,
            max: b.max + grow_hi,
        };
        let mut out = Vec::new();
        match self.joint_matrices(d, posed) {
            Some(joints) => {
                for (j, b) in &p.joint_boxes {
                    if let Some(m) = joints.get(*j as usize) {
                        out.extend(corners(&grown(b)).map(|c| m.transform_point3(c)));
                    }
                }
            }
            None => {
                let b = grown(&Bounds {
                    min: p.bounds.0,
                    max: p.bounds.1,
                });
                let m = posed.world[d.node];
                out.extend(corners(&b).map(|c| m.transform_point3(c)));
            }
        }
        out
    }

    /// The world positions of draw `d`'s vertices in `posed`, morphed and skinned on the CPU
    /// (the GPU's pose pass computes the same for drawing).
    pub fn posed_positions(&self, d: &Draw, posed: &Posed) -> Vec<Vec3> {
        let p = &self.primitives[d.primitive];
        let mut pos: Vec<Vec3> = p.positions.iter().map(|&q| Vec3::from(q)).collect();
        for (t, w) in p.targets.iter().zip(self.weights(d, posed)) {
            if let (Some(deltas), true) = (&t.positions, w != 0.0) {
                for (q, delta) in pos.iter_mut().zip(deltas) {
                    *q += Vec3::from(*delta) * w;
                }
            }
        }
        match (self.joint_matrices(d, posed), &p.skinning) {
            (Some(joints), Some(s)) => pos
                .iter()
                .enumerate()
                .map(|(v, q)| {
                    let mut m = Mat4::ZERO;
                    for k in v * s.sets..(v + 1) * s.sets {
                        for c in 0..4 {
                            let w = s.weights[k][c];
                            if w != 0.0 {
                                m += joints[s.joints[k][c] as usize] * w;
                            }
                        }
                    }
                    m.transform_point3(*q)
                })
                .collect(),
            _ => {
                let m = posed.world[d.node];
                pos.iter().map(|q| m.transform_point3(*q)).collect()
            }
        }
    }

    /// World bounds of the body in `posed` (of the hulls when there is no body): exact for
    /// deforming draws (their vertices posed on the CPU), the box's corners for rigid ones.
    pub fn bounds_in(&self, posed: &Posed) -> (Vec3, Vec3) {
        for hulls in [false, true] {
            let mut b = Bounds::EMPTY;
            for d in &self.draws {
                let p = &self.primitives[d.primitive];
                if p.hull != hulls || p.positions.is_empty() {
                    continue;
                }
                let points = if d.deforms(self) {
                    self.posed_positions(d, posed)
                } else {
                    self.hull_points(d, posed)
                };
                for c in points {
                    b.add(c);
                }
            }
            if !b.is_empty() {
                return (b.min, b.max);
            }
        }
        (Vec3::ZERO, Vec3::ZERO)
    }

    /// Bounds that hold the body through the whole of `animation` (sampled at 32 times and
    /// at its keyframe ends), for a camera that stays put while it plays; the rest pose for
    /// `None`.
    pub fn animation_bounds(&self, animation: Option<usize>) -> (Vec3, Vec3) {
        let Some(a) = animation.and_then(|a| self.rig.animations.get(a)) else {
            return self.bounds;
        };
        let mut b = Bounds {
            min: self.bounds.0,
            max: self.bounds.1,
        };
        for k in 0..=32 {
            let (lo, hi) = self.bounds_in(&self.pose(animation, a.end * k as f32 / 32.0));
            b = b.union(&Bounds { min: lo, max: hi });
        }
        (b.min, b.max)
    }
}

fn corners(b: &Bounds) -> impl Iterator<Item = Vec3> + '_ {
    (0..8).map(move |i| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

/// Reads every skin: its joint nodes and inverse bind matrices (identities when absent).
pub(super) fn skins(doc: &Document, typed: &gltf::Document) -> Result<Vec<Skin>> {
    let mut skins = Vec::new();
    for skin in typed.skins() {
        let joints: Vec<usize> = skin.joints().map(|j| j.index()).collect();
        let inverse_bind = match skin.inverse_bind_matrices() {
            Some(acc) => accessor::read_mat4(
                doc,
                &acc,
                &format!("skins[{}].inverseBindMatrices", skin.index()),
            )?,
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if inverse_bind.len() < joints.len() {
            return Err(doc
                .error(format!(
                    "skins[{}] has {} inverse bind matrices for {} joints",
                    skin.index(),
                    inverse_bind.len(),
                    joints.len()
                ))
                .into());
        }
        skins.push(Skin {
            joints,
            inverse_bind,
        });
    }
    Ok(skins)
}
