//! `bake`: the pipeline that adds an outline hull to every selected triangle primitive of a
//! document, and [`strip`](mod@strip), its inverse and its first step. [`bake()`] runs the steps
//! in order, one file each:
//!
//! 1. gather: [`surface`](mod@crate::hull::surface) decodes the selected primitives of every mesh;
//! 2. `place`: how each mesh reaches world space, and the scene's size;
//! 3. per mesh, in parallel: `prepare` (weld, internal walls, each vertex's width from
//!    `widths`, offsets, cards, morph deltas), then `finish` (decals, rims, one hull primitive
//!    per body primitive); `notes` counts what they noticed, for `-v`;
//! 4. `assemble`: append the hulls, their outline materials and the bake record, in mesh
//!    order, so that the output is the same for any thread count.

mod assemble;
mod finish;
mod notes;
mod place;
mod prepare;
pub mod strip;
mod widths;

use crate::asset::document::Document;
use crate::asset::scene::Scene;
use crate::error::Result;
use crate::hull::offset::Placement;
use crate::hull::surface;
use rayon::prelude::*;
use strip::StripReport;

pub use crate::settings::options::{
    AUTO_DARKEN, BakeOptions, DEFAULT_STRETCH_EDGES, DEFAULT_WIDTH_FRACTION, HullAs, OutlineColor,
    Width,
};

/// What `bake` did.
#[derive(Debug, Clone, Default)]
pub struct BakeReport {
    /// The world-space width used.
    pub width: f32,
    /// Triangles of the body primitives that were outlined.
    pub triangles: usize,
    /// Hull primitives added.
    pub hulls: usize,
    /// Triangles in them.
    pub hull_triangles: usize,
    /// Hull vertices in them.
    pub hull_vertices: usize,
    /// Meshes that got a hull.
    pub meshes: usize,
    /// Outline materials added.
    pub materials: usize,
    /// Hull primitives that follow an alpha cutout.
    pub cutout_hulls: usize,
    /// Derived cutout images added (masks grown for cards, white copies for coloured lines).
    pub derived_images: usize,
    /// What an earlier bake had added and this one replaced.
    pub replaced: StripReport,
    /// The body primitives that got no hull, and why (recorded in the output's bake record).
    pub skipped: Vec<crate::asset::document::Skipped>,
    /// Details shown with -v.
    pub notes: Vec<String>,
    /// Things the user should know (shown unless -q).
    pub warnings: Vec<String>,
    /// The scene's diagonal, when some hull's width is a share of the screen height (MToon's
    /// screenCoordinates, converted at the reference framing that the bake record states).
    pub screen_diagonal: Option<f32>,
}

/// Add an outline hull to every selected triangle primitive of `doc` (replacing earlier hulls).
pub fn bake(doc: &mut Document, options: &BakeOptions) -> Result<BakeReport> {
    options.check().map_err(|e| doc.error(e))?;
    // What applies to the whole file: the width the report gives and where hulls go.
    let file_options = options.for_file();
    let replaced = strip::strip(doc)?;
    let typed = doc.typed()?;
    let scene = Scene::build(doc, &typed)?;
    let mut report = BakeReport {
        replaced,
        // What reading the input noticed (a missing MTL) belongs with the bake's warnings.
        warnings: std::mem::take(&mut doc.warnings),
        ..Default::default()
    };

    // 1. Gather: which materials cut anything out (images decoded once), then decode the
    // selected primitives of every mesh.
    let mut surfaces = gather(doc, &typed, options, &file_options, &mut report)?;
    report.triangles = surfaces.iter().map(|s| s.triangles.len()).sum();
    // 2. Place: how each mesh reaches world space, and the scene's size where a width is a
    // fraction of it.
    let placements: Vec<Placement> = surfaces
        .iter()
        .map(|s| place::placement(doc, &typed, &scene, s.mesh, &mut report.warnings))
        .collect::<Result<_>>()?;
    let diagonal = diagonal(doc, &typed, &scene, &surfaces, &placements, &file_options)?;
    report.width = file_options.width.resolve(diagonal);
    report.screen_diagonal = screen_widths(doc, &typed, &scene, &mut surfaces, &placements)?;

    // 3. Build every mesh's hulls, in parallel; a card lying on another surface (a decal)
    // gets no rim, so where a card draws rims, every outlined triangle is what it may lie on
    // (found between the two steps, only then).
    let width = report.width;
    let prepared: Vec<prepare::Prepared> = surfaces
        .into_par_iter()
        .zip(placements.par_iter())
        .map(|(s, p)| prepare::prepare(s, p, width, diagonal))
        .collect();
    let ground = ground(&prepared, width);
    let firsts: Vec<u32> = prepared
        .iter()
        .scan(0u32, |n, m| {
            let first = *n;
            *n = n.saturating_add(m.triangle_count() as u32);
            Some(first)
        })
        .collect();
    let hulls: Vec<finish::MeshHulls> = prepared
        .into_par_iter()
        .zip(firsts.into_par_iter())
        .map(|(m, first)| {
            finish::finish(
                m,
                ground.as_ref().map(|g| (g, first)),
                file_options.offset_attribute,
            )
        })
        .collect();

    // 4. Append them, in mesh order.
    assemble::append(doc, &typed, hulls, &file_options, &mut report)?;
    Ok(report)
}

/// Step 1, gather: which materials cut anything out (their images decoded once, and only when
/// some part may follow its cutout: the file's setting, or a config rule's), then the selected
/// primitives of every mesh, decoded.
fn gather(
    doc: &Document,
    typed: &gltf::Document,
    options: &BakeOptions,
    file_options: &BakeOptions,
    report: &mut BakeReport,
) -> Result<Vec<surface::Surface>> {
    let follow = |a: crate::settings::options::AlphaCutout| {
        a == crate::settings::options::AlphaCutout::Follow
    };
    let cutouts = if follow(file_options.alpha_cutout)
        || options
            .layers
            .iter()
            .any(|l| l.set.alpha_cutout.is_some_and(follow))
    {
        crate::hull::cutout::analyse(doc)
    } else {
        crate::hull::cutout::Cutouts::default()
    };
    report.warnings.extend(cutouts.warnings.iter().cloned());
    // MToon outlines (and their width textures) are read only where some part follows them.
    let follow_mtoon =
        |v: crate::settings::options::VrmOutline| v == crate::settings::options::VrmOutline::Follow;
    let mtoon = if follow_mtoon(file_options.vrm_outline)
        || options
            .layers
            .iter()
            .any(|l| l.set.vrm_outline.is_some_and(follow_mtoon))
    {
        crate::hull::mtoon::analyse(doc)
    } else {
        crate::hull::mtoon::Outlines::default()
    };
    report.warnings.extend(mtoon.warnings.iter().cloned());
    let materials = surface::MaterialLines {
        cutouts: &cutouts,
        mtoon: &mtoon,
    };
    let mut surfaces = Vec::new();
    for mesh in typed.meshes() {
        if let Some(s) = surface::collect(
            doc,
            &mesh,
            options,
            &materials,
            &mut report.notes,
            &mut report.skipped,
        )? {
            surfaces.push(s);
        }
    }
    Ok(surfaces)
}

/// The diagonal of the default scene's bounds, where some width is a fraction of it (0 where
/// none is); an error where the scene has no extent to take a fraction of.
fn diagonal(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    surfaces: &[surface::Surface],
    placements: &[Placement],
    file_options: &BakeOptions,
) -> Result<f32> {
    let fractions = std::iter::once(file_options.width)
        .chain(
            surfaces
                .iter()
                .flat_map(|s| s.parts.iter().map(|p| p.options.width)),
        )
        .any(|w| matches!(w, Width::Fraction(_)));
    if fractions {
        let d = place::scene_bounds(doc, typed, scene, surfaces, placements)?.diagonal();
        if !(d > 0.0 && d.is_finite()) {
            return Err(
                doc.error("the scene has no extent to take a width fraction of; pass --width")
            );
        }
        Ok(d)
    } else {
        Ok(0.0)
    }
}

/// Give the parts whose width is a share of the screen height (MToon's screenCoordinates,
/// `--vrm-outline follow`) their world width at the reference framing: the share times
/// [`SCREEN_REFERENCE_SPAN`](crate::hull::mtoon::SCREEN_REFERENCE_SPAN) diagonals of the
/// whole default scene (every primitive it shows, skins in their bind pose: what a viewer
/// frames). Returns that diagonal, or `None` where no part has such a width.
fn screen_widths(
    doc: &Document,
    typed: &gltf::Document,
    scene: &Scene,
    surfaces: &mut [surface::Surface],
    placements: &[Placement],
) -> Result<Option<f32>> {
    if !surfaces
        .iter()
        .any(|s| s.parts.iter().any(|p| p.screen_width.is_some()))
    {
        return Ok(None);
    }
    let d = place::reference_bounds(doc, typed, scene, surfaces, placements)?.diagonal();
    if !(d > 0.0 && d.is_finite()) {
        return Err(doc.error("the scene has no extent to convert a width on screen at"));
    }
    for p in surfaces.iter_mut().flat_map(|s| s.parts.iter_mut()) {
        if let Some(share) = p.screen_width {
            p.options.width =
                Width::Absolute(share * crate::hull::mtoon::SCREEN_REFERENCE_SPAN * d);
        }
    }
    Ok(Some(d))
}

/// Every triangle of the prepared meshes in world space, on a grid with cells twice the
/// widest line (see [`decals`](crate::hull::decals)); `None` where no card draws rims (or the
/// triangles are too many to number).
fn ground(prepared: &[prepare::Prepared], width: f32) -> Option<crate::hull::decals::Ground> {
    let total: usize = prepared.iter().map(|m| m.triangle_count()).sum();
    if !prepared.iter().any(|m| m.has_rimmed_cards()) || total >= u32::MAX as usize {
        return None;
    }
    let widest = prepared
        .iter()
        .flat_map(|m| m.part_widths().iter().copied())
        .fold(width, f32::max);
    let mut triangles = Vec::with_capacity(total);
    for m in prepared {
        triangles.extend(m.world_triangles());
    }
    Some(crate::hull::decals::Ground::new(triangles, 2.0 * widest))
}
