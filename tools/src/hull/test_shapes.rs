//! Welded shapes shared by the library's unit tests.

use glam::Vec3;

/// The 8 corners of the cube [-1, 1]³: bit 0 of a corner's index is x, bit 1 is y, bit 2 is z.
pub(crate) fn cube_corners() -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) * 2.0 - 1.0
        })
        .collect()
}

/// The cube's 12 outward triangles over [`cube_corners`], two per face (z-, z+, y-, y+, x-, x+),
/// each face split along a different diagonal.
pub(crate) const CUBE_TRIANGLES: [[u32; 3]; 12] = [
    [0, 2, 1],
    [1, 2, 3], // z-
    [4, 5, 6],
    [5, 7, 6], // z+
    [0, 1, 4],
    [1, 5, 4], // y-
    [2, 6, 3],
    [3, 6, 7], // y+
    [0, 4, 2],
    [2, 4, 6], // x-
    [1, 3, 5],
    [3, 7, 5], // x+
];
