//! What the bake's steps noticed about one mesh, counted, and said by `-v`.

/// What the steps noticed, counted; [`MeshNotes::lines`] says it.
#[derive(Debug, Default)]
pub(super) struct MeshNotes {
    pub(super) mesh: usize,
    pub(super) skin_conflicts: usize,
    pub(super) card_vertices: usize,
    pub(super) decals: usize,
    pub(super) no_direction: usize,
    pub(super) open: usize,
    pub(super) lengthened: usize,
    pub(super) longest: f32,
    pub(super) parts: usize,
    pub(super) thinned: usize,
    pub(super) thinned_by_shape: usize,
    pub(super) wall_triangles: usize,
    pub(super) thinnest: f32,
    /// Parts turned round (double-sided, wound inward): oriented outward by their geometry.
    pub(super) turned: usize,
    /// Body primitives with nothing left to outline (every triangle's width factor is 0).
    pub(super) empty_primitives: Vec<usize>,
    /// What `--simplify-hull` did to each hull primitive it simplified.
    pub(super) simplified: Vec<crate::hull::simplify::Simplified>,
}

impl MeshNotes {
    /// The notes as `-v` prints them.
    pub fn lines(&self) -> Vec<String> {
        let m = self.mesh;
        let mut out = Vec::new();
        if self.skin_conflicts > 0 {
            out.push(format!(
                "mesh {m}: {} welded body vertices disagree with the first one at their position on joints or weights; the hull uses the first",
                self.skin_conflicts
            ));
        }
        if self.wall_triangles > 0 {
            out.push(format!(
                "mesh {m}: {} triangles are internal walls (faces back to back on the same vertices, where the surface goes on around them, such as the touching caps of two parts): no hull for them",
                self.wall_triangles
            ));
        }
        if self.card_vertices > 0 {
            out.push(format!(
                "mesh {m}: {} vertices belong to cards (open sheets or inward-facing parts): their hull goes behind them, with a rim along their open edges",
                self.card_vertices
            ));
        }
        if self.decals > 0 {
            out.push(format!(
                "mesh {m}: {} {} on another surface (within the line's width of it, nearly parallel, over the whole area: decals, labels, face plates): no rim, as its line would be drawn on the surface below",
                self.decals,
                if self.decals == 1 { "card lies" } else { "cards lie" }
            ));
        }
        if self.no_direction > 0 {
            out.push(format!(
                "mesh {m}: {} hull vertices have no outline direction (degenerate or cancelling faces) and stay on the surface",
                self.no_direction
            ));
        }
        if self.open > 0 {
            out.push(format!(
                "mesh {m}: {} vertices on open boundaries",
                self.open
            ));
        }
        if self.lengthened > 0 {
            out.push(format!(
                "mesh {m}: {} vertices in folds get a longer offset (up to {:.2}x) to keep the width from the faces around them",
                self.lengthened, self.longest
            ));
        }
        if self.turned > 0 {
            out.push(format!(
                "mesh {m}: {} double-sided {} wound inward (enclosing negative volume): oriented outward by {} geometry, as the winding of a double-sided material says nothing about which side is out",
                self.turned,
                if self.turned == 1 { "part is" } else { "parts are" },
                if self.turned == 1 { "its" } else { "their" }
            ));
        }
        if self.thinned > 0 {
            out.push(format!(
                "mesh {m}: {} of its {} parts are small: their line is thinned to a fraction of their thickness (down to {:.3}x the width){}",
                self.thinned,
                self.parts,
                self.thinnest,
                if self.thinned_by_shape > 0 {
                    format!(
                        "; {} of them by the width of what their alpha cutout shows",
                        self.thinned_by_shape
                    )
                } else {
                    String::new()
                }
            ));
        }
        for p in &self.empty_primitives {
            out.push(format!("mesh {m} primitive {p}: nothing left to outline"));
        }
        out.extend(self.simplified_line());
        out
    }

    /// What `--simplify-hull` did to the mesh's hulls, when it ran.
    fn simplified_line(&self) -> Option<String> {
        if self.simplified.is_empty() {
            return None;
        }
        let m = self.mesh;
        let before: usize = self.simplified.iter().map(|s| s.triangles_before).sum();
        let after: usize = self.simplified.iter().map(|s| s.triangles_after).sum();
        let exact: usize = self.simplified.iter().map(|s| s.kept_exact).sum();
        Some(format!(
            "mesh {m}: hull simplification removed {} of {before} hull triangles ({:.0}%){}",
            before - after,
            100.0 * (before - after) as f64 / before.max(1) as f64,
            if exact > 0 {
                format!(
                    "; {exact} UV sets held exact by locks (more than meshopt's 32 attribute channels)"
                )
            } else {
                String::new()
            }
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn notes_say_what_was_counted() {
        let notes = MeshNotes {
            mesh: 3,
            card_vertices: 4,
            lengthened: 2,
            longest: 1.5,
            empty_primitives: vec![1],
            ..Default::default()
        };
        let lines = notes.lines();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert!(lines[0].starts_with("mesh 3: 4 vertices belong to cards"));
        assert!(lines[1].contains("up to 1.50x"));
        assert!(lines[2].contains("primitive 1: nothing left"));
    }
}
