//! The node hierarchy: world transforms, which nodes show each mesh, and the scene's bounds.

use crate::asset::document::Document;
use crate::error::Result;
use glam::{Mat4, Vec3};

/// World transforms and mesh instances of a document.
#[derive(Debug, Clone)]
pub struct Scene {
    /// World matrix of every node (its parents' transforms applied).
    pub world: Vec<Mat4>,
    /// Parent of every node.
    pub parent: Vec<Option<usize>>,
    /// For every mesh, the nodes that show it: nodes of the default scene first (depth first, in
    /// children order), then of the other scenes, then nodes in no scene.
    pub instances: Vec<Vec<usize>>,
    /// The nodes of the default scene (or of all scenes when there is no default), depth first.
    pub shown: Vec<usize>,
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Bounds {
    /// The empty box (min > max).
    pub const EMPTY: Bounds = Bounds {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    /// Grow to include `p`.
    pub fn add(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Whether no point was added.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    /// Length of the diagonal (0 when empty).
    pub fn diagonal(&self) -> f32 {
        if self.is_empty() {
            0.0
        } else {
            (self.max - self.min).length()
        }
    }

    /// The box of all points in `points`.
    pub fn of(points: &[Vec3]) -> Bounds {
        let mut b = Bounds::EMPTY;
        for &p in points {
            b.add(p);
        }
        b
    }

    /// The box around this box's eight corners transformed by `m`.
    pub fn transformed(&self, m: &Mat4) -> Bounds {
        let mut b = Bounds::EMPTY;
        if self.is_empty() {
            return b;
        }
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            );
            b.add(m.transform_point3(c));
        }
        b
    }

    /// The union of two boxes.
    pub fn union(&self, other: &Bounds) -> Bounds {
        Bounds {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }
}

impl Scene {
    /// Walk the node hierarchy of `typed`, refusing nodes with two parents and cycles.
    pub fn build(doc: &Document, typed: &gltf::Document) -> Result<Scene> {
        let parent = parents(doc, typed)?;
        let (world, order) = world_transforms(doc, typed, &parent)?;
        let (shown, instances) = shown_and_instances(typed, order);
        Ok(Scene {
            world,
            parent,
            instances,
            shown,
        })
    }
}

/// Each node's parent, refusing a node with two.
fn parents(doc: &Document, typed: &gltf::Document) -> Result<Vec<Option<usize>>> {
    let n = typed.nodes().len();
    let mut parent = vec![None; n];
    for node in typed.nodes() {
        for child in node.children() {
            if let Some(other) = parent[child.index()] {
                return Err(doc.error(format!(
                    "nodes[{}] is a child of both nodes[{other}] and nodes[{}]",
                    child.index(),
                    node.index()
                )));
            }
            parent[child.index()] = Some(node.index());
        }
    }
    Ok(parent)
}

/// Each node's world transform, and the nodes in walk order (roots first); refuses cycles
/// and transforms that are not finite.
fn world_transforms(
    doc: &Document,
    typed: &gltf::Document,
    parent: &[Option<usize>],
) -> Result<(Vec<Mat4>, Vec<usize>)> {
    let n = typed.nodes().len();
    let local: Vec<Mat4> = typed
        .nodes()
        .map(|node| Mat4::from_cols_array_2d(&node.transform().matrix()))
        .collect();
    let mut world = vec![Mat4::IDENTITY; n];
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    // Roots first, then children: an iterative depth-first walk.
    let mut stack: Vec<usize> = (0..n).rev().filter(|&i| parent[i].is_none()).collect();
    while let Some(i) = stack.pop() {
        done[i] = true;
        order.push(i);
        world[i] = match parent[i] {
            Some(p) => world[p] * local[i],
            None => local[i],
        };
        if let Some(node) = typed.nodes().nth(i) {
            let children: Vec<usize> = node.children().map(|c| c.index()).collect();
            stack.extend(children.into_iter().rev());
        }
    }
    if let Some(i) = done.iter().position(|d| !d) {
        return Err(doc.error(format!(
            "nodes[{i}] is part of a cycle in the node hierarchy"
        )));
    }
    if world.iter().any(|m| !m.is_finite()) {
        return Err(doc.error("a node transform is not finite"));
    }
    Ok((world, order))
}

/// Append `roots` and their descendants to `out`, depth first.
fn descend(typed: &gltf::Document, roots: Vec<usize>, out: &mut Vec<usize>) {
    let mut stack: Vec<usize> = roots.into_iter().rev().collect();
    while let Some(i) = stack.pop() {
        out.push(i);
        if let Some(node) = typed.nodes().nth(i) {
            let children: Vec<usize> = node.children().map(|c| c.index()).collect();
            stack.extend(children.into_iter().rev());
        }
    }
}

/// The nodes a viewer shows, and each mesh's instances (its nodes, default scene first, then
/// the other scenes, then the nodes of no scene, in `order`).
fn shown_and_instances(typed: &gltf::Document, order: Vec<usize>) -> (Vec<usize>, Vec<Vec<usize>>) {
    let default_scene = typed.default_scene().map(|s| s.index());
    let mut shown = Vec::new();
    let mut visit_order = Vec::new();
    for scene in typed.scenes() {
        let mut nodes = Vec::new();
        descend(
            typed,
            scene.nodes().map(|n| n.index()).collect(),
            &mut nodes,
        );
        if Some(scene.index()) == default_scene {
            shown = nodes.clone();
            visit_order.splice(0..0, nodes);
        } else {
            if default_scene.is_none() {
                shown.extend(nodes.iter().copied());
            }
            visit_order.extend(nodes);
        }
    }
    if typed.scenes().len() == 0 {
        // No scene at all: everything a viewer might show starts at the roots.
        shown = order.clone();
    }
    visit_order.extend(order);
    let mut instances = vec![Vec::new(); typed.meshes().len()];
    let mut seen = vec![false; typed.nodes().len()];
    for i in visit_order {
        if std::mem::replace(&mut seen[i], true) {
            continue;
        }
        if let Some(mesh) = typed.nodes().nth(i).and_then(|node| node.mesh()) {
            instances[mesh.index()].push(i);
        }
    }
    (shown, instances)
}
