//! Node animations: keyframe samplers read from the document (bounds-checked, through
//! [`crate::asset::accessor`]) and sampled exactly as the glTF spec says (LINEAR, with spherical linear
//! interpolation for rotations; STEP; CUBICSPLINE, Hermite with the tangents scaled by the
//! keyframe interval), and the pose they give the node hierarchy: every node's local
//! transform, animated morph weights, and world matrices.
//!
//! Only node channels are read (`translation`, `rotation`, `scale`, `weights`): the typed view
//! leaves `KHR_animation_pointer` channels out.

use crate::asset::accessor;
use crate::asset::document::Document;
use crate::asset::scene::Scene;
use crate::error::Result;
use glam::{Mat4, Quat, Vec3};
use gltf::accessor::Dimensions;

/// How a sampler interpolates between keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear; rotations with spherical linear interpolation (the shorter arc).
    Linear,
    /// The value of the keyframe at or before the time.
    Step,
    /// Cubic Hermite spline with an in-tangent, a value and an out-tangent per keyframe.
    CubicSpline,
}

/// The node property a channel animates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    /// `translation` (3 floats).
    Translation,
    /// `rotation` (a unit quaternion x, y, z, w).
    Rotation,
    /// `scale` (3 floats).
    Scale,
    /// `weights` (one float per morph target).
    Weights,
}

/// Keyframes: times and the values at them.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    /// Keyframe times in seconds, finite and non-decreasing.
    pub times: Vec<f32>,
    /// `width` floats per keyframe; for CUBICSPLINE three groups per keyframe (in-tangent,
    /// value, out-tangent).
    pub values: Vec<f32>,
    /// Floats per value (3 translation/scale, 4 rotation, the target count for weights).
    pub width: usize,
    /// Interpolation.
    pub interpolation: Interpolation,
}

/// One animated node property.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    /// The node animated.
    pub node: usize,
    /// Which of its properties.
    pub property: Property,
    /// Index into [`Animation::samplers`].
    pub sampler: usize,
}

/// One glTF animation's node channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// Its name, if the file gives one.
    pub name: Option<String>,
    /// Node channels.
    pub channels: Vec<Channel>,
    /// Samplers (all of the animation's, so channel indices hold).
    pub samplers: Vec<Sampler>,
    /// The last keyframe time of any channel's sampler (0 for an animation without channels).
    pub end: f32,
}

impl Sampler {
    fn keys(&self) -> usize {
        self.times.len()
    }

    /// The value group `g` (0 in-tangent, 1 value, 2 out-tangent for cubic) of keyframe `k`.
    fn group(&self, k: usize, g: usize) -> &[f32] {
        let w = self.width;
        let at = match self.interpolation {
            Interpolation::CubicSpline => (3 * k + g) * w,
            _ => k * w,
        };
        &self.values[at..at + w]
    }

    /// The value at time `t`, written into `out` (`width` floats). `rotation` selects spherical
    /// interpolation and normalization for quaternions. Times before the first keyframe give
    /// the first value, times after the last the last.
    pub fn sample(&self, t: f32, rotation: bool, out: &mut [f32]) {
        let n = self.keys();
        let middle = usize::from(self.interpolation == Interpolation::CubicSpline);
        let value = |k: usize| self.group(k, middle);
        if n == 0 || out.len() < self.width {
            return;
        }
        let out = &mut out[..self.width];
        if n == 1 || t.is_nan() || t <= self.times[0] {
            out.copy_from_slice(value(0));
            return;
        }
        if t >= self.times[n - 1] {
            out.copy_from_slice(value(n - 1));
            return;
        }
        // The last keyframe at or before t (times are non-decreasing).
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        if dt <= 0.0 {
            out.copy_from_slice(value(k + 1));
            return;
        }
        let u = (t - t0) / dt;
        match self.interpolation {
            Interpolation::Step => out.copy_from_slice(value(k)),
            Interpolation::Linear if rotation && self.width == 4 => {
                let a = Quat::from_slice(value(k));
                let b = Quat::from_slice(value(k + 1));
                out.copy_from_slice(&slerp(a, b, u).to_array());
            }
            Interpolation::Linear => {
                for ((o, a), b) in out.iter_mut().zip(value(k)).zip(value(k + 1)) {
                    *o = a + (b - a) * u;
                }
            }
            Interpolation::CubicSpline => {
                let (u2, u3) = (u * u, u * u * u);
                let (h00, h10) = (2.0 * u3 - 3.0 * u2 + 1.0, (u3 - 2.0 * u2 + u) * dt);
                let (h01, h11) = (-2.0 * u3 + 3.0 * u2, (u3 - u2) * dt);
                let (v0, b0) = (self.group(k, 1), self.group(k, 2));
                let (v1, a1) = (self.group(k + 1, 1), self.group(k + 1, 0));
                for (i, o) in out.iter_mut().enumerate() {
                    *o = h00 * v0[i] + h10 * b0[i] + h01 * v1[i] + h11 * a1[i];
                }
                if rotation && self.width == 4 {
                    let q = Quat::from_slice(out).normalize();
                    out.copy_from_slice(&q.to_array());
                }
            }
        }
    }
}

/// Spherical linear interpolation along the shorter arc, as the glTF spec's appendix writes it
/// (linear interpolation, normalized, where the two are too close for the sine to be exact).
pub fn slerp(a: Quat, b: Quat, u: f32) -> Quat {
    let mut d = a.dot(b);
    let b = if d < 0.0 {
        d = -d;
        -b
    } else {
        b
    };
    if d > 0.9995 {
        return a.lerp(b, u).normalize();
    }
    let angle = d.clamp(-1.0, 1.0).acos();
    let s = angle.sin();
    (a * ((1.0 - u) * angle).sin() / s + b * (u * angle).sin() / s).normalize()
}

impl Animation {
    /// Sample every channel at time `t` (seconds, clamped to the keyframes) into `pose`.
    pub fn apply(&self, t: f32, pose: &mut Pose) {
        let mut value = Vec::new();
        for c in &self.channels {
            let Some(s) = self.samplers.get(c.sampler) else {
                continue;
            };
            value.clear();
            value.resize(s.width, 0.0);
            s.sample(t, c.property == Property::Rotation, &mut value);
            let Some(local) = pose.nodes.get_mut(c.node) else {
                continue;
            };
            if c.property == Property::Weights {
                pose.weights[c.node] = Some(value.clone());
                continue;
            }
            // Animated nodes may not have a matrix (spec); if one does, animate its TRS.
            let (mut translation, mut rotation, mut scale) = local.trs();
            match c.property {
                Property::Translation => translation = Vec3::from_slice(&value),
                Property::Rotation => rotation = Quat::from_slice(&value).normalize(),
                Property::Scale => scale = Vec3::from_slice(&value),
                Property::Weights => {}
            }
            *local = Local::Trs {
                translation,
                rotation,
                scale,
            };
        }
    }

    /// Every animation of `typed` (its node channels), read and checked: keyframe times finite
    /// and non-decreasing, as many output values as the interpolation needs, rotations VEC4.
    pub fn read_all(doc: &Document, typed: &gltf::Document) -> Result<Vec<Animation>> {
        typed.animations().map(|a| read(doc, &a)).collect()
    }
}

/// One animation: its samplers and node channels, read and checked.
fn read(doc: &Document, a: &gltf::Animation) -> Result<Animation> {
    let at = |s: usize| format!("animations[{}].samplers[{s}]", a.index());
    let mut samplers = Vec::new();
    for s in a.samplers() {
        let what = at(samplers.len());
        samplers.push(read_sampler(doc, &s, &what)?);
    }
    let mut channels = Vec::new();
    for (i, c) in a.channels().enumerate() {
        channels.push(read_channel(doc, a, i, &c, &samplers)?);
    }
    let end = channels
        .iter()
        .filter_map(|c| samplers[c.sampler].times.last().copied())
        .fold(0.0f32, f32::max);
    Ok(Animation {
        name: a.name().map(str::to_string),
        channels,
        samplers,
        end,
    })
}

/// One sampler (`what` names it in errors): keyframe times finite and non-decreasing, output
/// values finite and as many as the interpolation needs.
fn read_sampler(doc: &Document, s: &gltf::animation::Sampler, what: &str) -> Result<Sampler> {
    let input = s.input();
    let times = accessor::read_scalars(doc, &input, &format!("{what}.input"))?;
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(doc.error(format!("{what}.input: keyframe {k} is not finite")));
    }
    if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
        return Err(doc.error(format!(
            "{what}.input: keyframe times decrease at keyframe {}",
            k + 1
        )));
    }
    let output = s.output();
    let out_what = format!("{what}.output");
    let values: Vec<f32> = match output.dimensions() {
        Dimensions::Scalar => accessor::read_scalars(doc, &output, &out_what)?,
        Dimensions::Vec3 => accessor::read_vec3(doc, &output, &out_what)?
            .into_iter()
            .flat_map(|v| v.to_array())
            .collect(),
        Dimensions::Vec4 => accessor::read_vec4(doc, &output, &out_what)?.concat(),
        other => {
            return Err(doc.error(format!(
                "{out_what}: accessors[{}] is {other:?}, expected SCALAR, VEC3 or VEC4",
                output.index()
            )));
        }
    };
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(doc.error(format!("{out_what}: value {k} is not finite")));
    }
    let interpolation = match s.interpolation() {
        gltf::animation::Interpolation::Linear => Interpolation::Linear,
        gltf::animation::Interpolation::Step => Interpolation::Step,
        gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    };
    let groups = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    let slots = times.len() * groups;
    if slots == 0 || values.is_empty() || !values.len().is_multiple_of(slots) {
        return Err(doc.error(format!(
            "{out_what}: {} values do not divide into {} keyframes{}",
            values.len(),
            times.len(),
            if groups == 3 {
                " of three (in-tangent, value, out-tangent)"
            } else {
                ""
            }
        )));
    }
    let width = values.len() / slots;
    Ok(Sampler {
        times,
        values,
        width,
        interpolation,
    })
}

/// Channel `i` of animation `a`, checked against its sampler's values per keyframe.
fn read_channel(
    doc: &Document,
    a: &gltf::Animation,
    i: usize,
    c: &gltf::animation::Channel,
    samplers: &[Sampler],
) -> Result<Channel> {
    use gltf::animation::Property as P;
    let property = match c.target().property() {
        P::Translation => Property::Translation,
        P::Rotation => Property::Rotation,
        P::Scale => Property::Scale,
        P::MorphTargetWeights => Property::Weights,
    };
    let sampler = c.sampler().index();
    let width = samplers[sampler].width;
    let expected = match property {
        Property::Translation | Property::Scale => Some(3),
        Property::Rotation => Some(4),
        Property::Weights => None,
    };
    if expected.is_some_and(|e| e != width) {
        return Err(doc.error(format!(
            "animations[{}].channels[{i}]: a {property:?} sampler has {width} values per keyframe",
            a.index()
        )));
    }
    Ok(Channel {
        node: c.target().node().index(),
        property,
        sampler,
    })
}

/// A node's local transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Local {
    /// A `matrix`.
    Matrix(Mat4),
    /// Translation, rotation, scale.
    Trs {
        /// Translation.
        translation: Vec3,
        /// Rotation (unit quaternion).
        rotation: Quat,
        /// Scale.
        scale: Vec3,
    },
}

impl Local {
    /// As a matrix (T * R * S).
    pub fn matrix(&self) -> Mat4 {
        match *self {
            Local::Matrix(m) => m,
            Local::Trs {
                translation,
                rotation,
                scale,
            } => Mat4::from_scale_rotation_translation(scale, rotation, translation),
        }
    }

    /// As translation, rotation and scale (a matrix decomposed).
    pub fn trs(&self) -> (Vec3, Quat, Vec3) {
        match *self {
            Local::Matrix(m) => {
                let (s, r, t) = m.to_scale_rotation_translation();
                (t, r, s)
            }
            Local::Trs {
                translation,
                rotation,
                scale,
            } => (translation, rotation, scale),
        }
    }
}

/// The state of the node hierarchy at one time: every node's local transform and the morph
/// weights animations set.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Local transform per node.
    pub nodes: Vec<Local>,
    /// Animated morph weights per node (`None`: the node's or its mesh's own weights).
    pub weights: Vec<Option<Vec<f32>>>,
}

impl Pose {
    /// The nodes as the file places them.
    pub fn rest(typed: &gltf::Document) -> Pose {
        let nodes: Vec<Local> = typed
            .nodes()
            .map(|n| match n.transform() {
                gltf::scene::Transform::Matrix { matrix } => {
                    Local::Matrix(Mat4::from_cols_array_2d(&matrix))
                }
                gltf::scene::Transform::Decomposed {
                    translation,
                    rotation,
                    scale,
                } => Local::Trs {
                    translation: Vec3::from_array(translation),
                    rotation: Quat::from_array(rotation),
                    scale: Vec3::from_array(scale),
                },
            })
            .collect();
        let weights = vec![None; nodes.len()];
        Pose { nodes, weights }
    }

    /// World matrix of every node (parents from `scene`, which refused cycles).
    pub fn world(&self, scene: &Scene) -> Vec<Mat4> {
        let n = self.nodes.len();
        let mut world: Vec<Option<Mat4>> = vec![None; n];
        let mut chain = Vec::new();
        for i in 0..n {
            // Walk up to the first node already done (or a root), then fill in downwards.
            let mut at = Some(i);
            while let Some(j) = at {
                if world[j].is_some() {
                    break;
                }
                chain.push(j);
                at = scene.parent.get(j).copied().flatten();
            }
            let mut above = at.and_then(|j| world[j]).unwrap_or(Mat4::IDENTITY);
            while let Some(j) = chain.pop() {
                above *= self.nodes[j].matrix();
                world[j] = Some(above);
            }
        }
        world.into_iter().map(|m| m.unwrap_or_default()).collect()
    }
}

/// The morph weights a node shows without animation: its own `weights`, else its mesh's.
pub fn default_weights(node: &gltf::Node) -> Vec<f32> {
    node.weights()
        .or_else(|| node.mesh().and_then(|m| m.weights()))
        .map(<[f32]>::to_vec)
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;
    use std::path::Path;

    fn sampler(times: &[f32], values: &[f32], width: usize, i: Interpolation) -> Sampler {
        Sampler {
            times: times.to_vec(),
            values: values.to_vec(),
            width,
            interpolation: i,
        }
    }

    fn at(s: &Sampler, t: f32, rotation: bool) -> Vec<f32> {
        let mut out = vec![0.0; s.width];
        s.sample(t, rotation, &mut out);
        out
    }

    #[test]
    fn linear_and_step_between_and_beyond_the_keyframes() {
        let s = sampler(
            &[1.0, 2.0, 4.0],
            &[0.0, 10.0, 30.0],
            1,
            Interpolation::Linear,
        );
        assert_eq!(at(&s, 0.0, false), [0.0]); // before the first: the first
        assert_eq!(at(&s, 1.5, false), [5.0]);
        assert_eq!(at(&s, 3.0, false), [20.0]);
        assert_eq!(at(&s, 9.0, false), [30.0]); // after the last: the last
        let s = Sampler {
            interpolation: Interpolation::Step,
            ..s
        };
        assert_eq!(at(&s, 1.99, false), [0.0]);
        assert_eq!(at(&s, 2.0, false), [10.0]);
        assert_eq!(at(&s, 3.9, false), [10.0]);
    }

    #[test]
    fn rotations_take_the_shorter_arc() {
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        // The same end rotation stored as its negative: the short way round all the same.
        let values: Vec<f32> = [a.to_array(), (-b).to_array()].concat();
        let s = sampler(&[0.0, 1.0], &values, 4, Interpolation::Linear);
        let q = Quat::from_slice(&at(&s, 0.5, true));
        let want = Quat::from_rotation_y(std::f32::consts::FRAC_PI_4);
        assert!(q.dot(want).abs() > 1.0 - 1e-6, "{q} against {want}");
        assert!((q.length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn cubic_spline_is_the_specs_hermite_with_scaled_tangents() {
        // Keys at 0 and 2 with values 0 and 1, out-tangent 3 at the first, in-tangent -1 at
        // the second: p(u) = (2u³-3u²+1)*0 + 2(u³-2u²+u)*3 + (-2u³+3u²)*1 + 2(u³-u²)*(-1).
        let values = [9.0, 0.0, 3.0, -1.0, 1.0, 9.0];
        let s = sampler(&[0.0, 2.0], &values, 1, Interpolation::CubicSpline);
        for t in [0.0f32, 0.3, 1.0, 1.7, 2.0] {
            let u = t / 2.0;
            let want = 2.0 * (u.powi(3) - 2.0 * u * u + u) * 3.0 + (-2.0 * u.powi(3) + 3.0 * u * u)
                - 2.0 * (u.powi(3) - u * u);
            assert!((at(&s, t, false)[0] - want).abs() < 1e-5, "t={t}");
        }
        // Beyond the keyframes: the values, not the tangents.
        assert_eq!(at(&s, -1.0, false), [0.0]);
        assert_eq!(at(&s, 5.0, false), [1.0]);
    }

    #[test]
    fn equal_times_do_not_divide_by_zero() {
        let s = sampler(
            &[0.0, 1.0, 1.0, 2.0],
            &[0.0, 1.0, 5.0, 6.0],
            1,
            Interpolation::Linear,
        );
        assert_eq!(at(&s, 1.0, false), [5.0]);
        assert_eq!(at(&s, 1.5, false), [5.5]);
    }

    /// A document with a two-node chain whose child is animated.
    fn animated_document(interpolation: &str, times: &[f32], values: &[[f32; 4]]) -> Document {
        let mut doc = Document::new(Path::new("a.gltf"), "test");
        let input = doc.push_keyframe_times(times);
        let output = doc.push_floats(values, None);
        doc.push(
            "nodes",
            json!({"children": [1], "translation": [0.0, 1.0, 0.0]}),
        );
        doc.push("nodes", json!({"translation": [2.0, 0.0, 0.0]}));
        doc.push("scenes", json!({"nodes": [0]}));
        doc.push(
            "animations",
            json!({"name": "turn", "samplers": [{"input": input, "output": output, "interpolation": interpolation}],
                   "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}),
        );
        doc
    }

    #[test]
    fn a_documents_animation_poses_its_nodes() {
        let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2).to_array();
        let doc = animated_document("LINEAR", &[0.0, 1.0], &[Quat::IDENTITY.to_array(), quarter]);
        let typed = doc.typed().unwrap();
        let scene = Scene::build(&doc, &typed).unwrap();
        let animations = Animation::read_all(&doc, &typed).unwrap();
        assert_eq!(animations.len(), 1);
        assert_eq!(animations[0].name.as_deref(), Some("turn"));
        assert_eq!(animations[0].end, 1.0);
        let mut pose = Pose::rest(&typed);
        animations[0].apply(1.0, &mut pose);
        let world = pose.world(&scene);
        // The child's origin stays at (2, 1, 0); its x axis now points along +y.
        let origin = world[1].transform_point3(Vec3::ZERO);
        let x = world[1].transform_vector3(Vec3::X);
        assert!(
            (origin - Vec3::new(2.0, 1.0, 0.0)).length() < 1e-6,
            "{origin}"
        );
        assert!((x - Vec3::Y).length() < 1e-6, "{x}");
        assert_eq!(world[0], Mat4::from_translation(Vec3::Y));
    }

    #[test]
    fn bad_keyframes_are_one_line_errors() {
        let q = Quat::IDENTITY.to_array();
        let decreasing = animated_document("LINEAR", &[1.0, 0.0], &[q, q]);
        let e = Animation::read_all(&decreasing, &decreasing.typed().unwrap()).unwrap_err();
        assert!(e.message.contains("decrease"), "{}", e.message);
        // CUBICSPLINE needs three values per keyframe.
        let short = animated_document("CUBICSPLINE", &[0.0, 1.0], &[q, q, q, q]);
        let e = Animation::read_all(&short, &short.typed().unwrap()).unwrap_err();
        assert!(e.message.contains("keyframes"), "{}", e.message);
    }
}
