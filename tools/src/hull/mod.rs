//! The hull geometry: the passes that turn one mesh's body primitives into its outline hull,
//! in the order the bake runs them.
//!
//! 1. [`surface`]: decode the selected primitives of a mesh (positions, triangles, skins,
//!    morph deltas, width factors), concatenated;
//! 2. [`weld`]: one vertex per distinct position;
//! 3. [`directions`]: each welded vertex's outline direction;
//! 4. [`offset`]: push it out by the width, in world space, lengthened in folds;
//! 5. [`emit`]: append the hull primitives and outline materials to the document;
//!    [`simplify`] takes triangles out of a hull primitive first, where the line allows.
//!
//! Beside them, what decides the shape of the line: [`parts`] (connected components and their
//! thickness), [`cards`] (open sheets, whose hull goes behind them), [`decals`] (cards lying on
//! another surface), [`cutout`] (alpha cutouts the hull follows) and [`mtoon`] (VRM materials'
//! own outlines, baked as authored).
//!
//! A new pass is a module here with one entry function whose doc says its contract and cost;
//! the bake (`crate::bake`) calls it. The passes read the asset layer and the settings, never
//! the bake or the front ends.

pub mod cards;
pub mod cutout;
pub mod decals;
pub mod directions;
pub mod emit;
pub mod mtoon;
pub mod offset;
pub mod parts;
pub mod simplify;
pub mod surface;
#[cfg(test)]
mod test_shapes;
pub mod weld;
