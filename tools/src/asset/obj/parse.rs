//! The OBJ statements celhull reads: `v` (with optional vertex colour), `vt` (2 or 3
//! components), `vn`, `f` (any mix of `v`, `v/vt`, `v//vn`, `v/vt/vn`, negative indices,
//! n-gons), `o` and `g` (each starts a group), `usemtl`, `mtllib`. Points, lines, curves and
//! everything else are skipped, as OBJ readers do. Errors say the line.
//!
//! Written by hand rather than with `tobj`: tobj reads lines as UTF-8 (Latin-1 files fail
//! with "read error"), reports no line numbers and knows no `\` continuations.

use super::text::{self, decode};

/// One corner of a face: indices into the file's `v`, `vt` and `vn` lists (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Corner {
    /// Position.
    pub v: u32,
    /// Texture coordinate, if given.
    pub vt: Option<u32>,
    /// Normal, if given.
    pub vn: Option<u32>,
}

/// A run of faces with one group name and one material.
#[derive(Debug, Clone, Default)]
pub struct Group {
    /// The `o`/`g` name (empty when none was given).
    pub name: String,
    /// The `usemtl` name in effect, if any.
    pub material: Option<String>,
    /// Triangles (n-gons fanned), as corners.
    pub triangles: Vec<[Corner; 3]>,
}

/// A parsed OBJ file.
#[derive(Debug, Clone, Default)]
pub struct Obj {
    /// Positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex colours (`v x y z r g b`), one per position when any position has one.
    pub colors: Vec<[f32; 3]>,
    /// Texture coordinates (u, v; a third component is read and dropped).
    pub texcoords: Vec<[f32; 2]>,
    /// Normals.
    pub normals: Vec<[f32; 3]>,
    /// Face groups, in file order (empty ones left out).
    pub groups: Vec<Group>,
    /// `mtllib` arguments, in order, each the whole rest of its line.
    pub mtllibs: Vec<String>,
}

/// Parse OBJ bytes; the error names the line.
pub fn parse(bytes: &[u8]) -> Result<Obj, String> {
    let mut obj = Obj::default();
    let mut current = Group::default();
    // Faces may refer to elements defined later (rare, but readers allow it): the indices are
    // checked once everything is read, with the line of the face that used them.
    let mut lines_of: Vec<Vec<usize>> = Vec::new();
    let mut colored = false;
    let mut face_lines: Vec<usize> = Vec::new();
    for line in text::lines(bytes) {
        let n = line.number;
        let Some((key, rest)) = text::keyword(&line.text) else {
            continue;
        };
        let at = |e: String| format!("line {n}: {e}");
        match key {
            b"v" => {
                let (p, count) = text::numbers::<6>(rest, 3).map_err(|e| at(format!("v: {e}")))?;
                if let Some(bad) = p[..count].iter().find(|c| !c.is_finite()) {
                    return Err(at(format!("v: coordinate {bad} is not finite")));
                }
                if count >= 6 && !colored {
                    colored = true;
                    obj.colors.resize(obj.positions.len(), [1.0; 3]);
                }
                if colored {
                    obj.colors.push(if count >= 6 {
                        [p[3], p[4], p[5]]
                    } else {
                        [1.0; 3]
                    });
                }
                obj.positions.push([p[0], p[1], p[2]]);
            }
            b"vt" => {
                let (t, count) = text::numbers::<2>(rest, 1).map_err(|e| at(format!("vt: {e}")))?;
                if t[..count].iter().any(|c| !c.is_finite()) {
                    return Err(at("vt: a texture coordinate is not finite".into()));
                }
                obj.texcoords.push(t);
            }
            b"vn" => {
                let (v, _) = text::numbers::<3>(rest, 3).map_err(|e| at(format!("vn: {e}")))?;
                if v.iter().any(|c| !c.is_finite()) {
                    return Err(at("vn: a normal is not finite".into()));
                }
                obj.normals.push(v);
            }
            b"f" | b"fo" => {
                let counts = [obj.positions.len(), obj.texcoords.len(), obj.normals.len()];
                let corners = face(rest, counts).map_err(at)?;
                // n-gons become a fan around their first corner, as exporters mean them.
                for i in 1..corners.len() - 1 {
                    current
                        .triangles
                        .push([corners[0], corners[i], corners[i + 1]]);
                    face_lines.push(n);
                }
            }
            b"o" | b"g" => {
                finish_group(&mut obj, &mut current, &mut lines_of, &mut face_lines);
                current.name = decode(rest);
            }
            b"usemtl" => {
                let name = decode(rest);
                if current.material.as_deref() != Some(name.as_str()) {
                    finish_group(&mut obj, &mut current, &mut lines_of, &mut face_lines);
                    current.material = Some(name);
                }
            }
            b"mtllib" if !rest.is_empty() => obj.mtllibs.push(decode(rest)),
            _ => {} // s, l, p, vp, curves, ...: nothing a surface needs
        }
    }
    finish_group(&mut obj, &mut current, &mut lines_of, &mut face_lines);
    check_indices(&obj, &lines_of)?;
    Ok(obj)
}

/// End the current group: keep it in `obj` when it has faces (with their lines, moved from
/// `lines` to `lines_of`), and start the next one with its name and material.
fn finish_group(
    obj: &mut Obj,
    current: &mut Group,
    lines_of: &mut Vec<Vec<usize>>,
    lines: &mut Vec<usize>,
) {
    let next = Group {
        name: current.name.clone(),
        material: current.material.clone(),
        triangles: Vec::new(),
    };
    let done = std::mem::replace(current, next);
    if !done.triangles.is_empty() {
        obj.groups.push(done);
        lines_of.push(std::mem::take(lines));
    }
}

/// The corners of an `f` statement, 3 or more (`counts` as for [`corner`]); the error does not
/// name the line yet.
fn face(rest: &[u8], counts: [usize; 3]) -> Result<Vec<Corner>, String> {
    let corners: Vec<Corner> = text::tokens(rest)
        .map(|t| corner(t, counts))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("f: {e}"))?;
    if corners.len() < 3 {
        return Err(format!(
            "f: a face needs 3 or more vertices, this one has {}",
            corners.len()
        ));
    }
    Ok(corners)
}

/// Check that every face corner's indices are within the elements the whole file defines; the
/// error names the line of the face (`lines_of`: per group, per triangle).
fn check_indices(obj: &Obj, lines_of: &[Vec<usize>]) -> Result<(), String> {
    for (g, group) in obj.groups.iter().enumerate() {
        for (t, tri) in group.triangles.iter().enumerate() {
            for c in tri {
                let line = lines_of[g][t];
                let bad = |what: &str, i: u32, count: usize| {
                    format!(
                        "line {line}: f: {what} index {} is beyond the {count} defined",
                        i as u64 + 1
                    )
                };
                if c.v as usize >= obj.positions.len() {
                    return Err(bad("vertex", c.v, obj.positions.len()));
                }
                if let Some(vt) = c.vt
                    && vt as usize >= obj.texcoords.len()
                {
                    return Err(bad("texture coordinate", vt, obj.texcoords.len()));
                }
                if let Some(vn) = c.vn
                    && vn as usize >= obj.normals.len()
                {
                    return Err(bad("normal", vn, obj.normals.len()));
                }
            }
        }
    }
    Ok(())
}

/// One face corner token (`v`, `v/vt`, `v//vn`, `v/vt/vn`); negative indices count back from
/// the elements defined so far (`counts`: positions, texcoords, normals).
fn corner(token: &[u8], counts: [usize; 3]) -> Result<Corner, String> {
    let mut parts = token.split(|&b| b == b'/');
    let mut index = |k: usize, required: bool| -> Result<Option<u32>, String> {
        let part = parts.next().unwrap_or(b"");
        if part.is_empty() {
            return if required {
                Err(format!("{:?} has no vertex index", decode(token)))
            } else {
                Ok(None)
            };
        }
        let value: i64 = std::str::from_utf8(part)
            .ok()
            .and_then(|p| p.parse().ok())
            .ok_or_else(|| format!("{:?} is not an index", decode(token)))?;
        let resolved = match value {
            0 => return Err(format!("{:?}: OBJ indices start at 1", decode(token))),
            v if v > 0 => v - 1,
            v => counts[k] as i64 + v,
        };
        u32::try_from(resolved)
            .map(Some)
            .map_err(|_| format!("{:?} points before the first element", decode(token)))
    };
    let v = index(0, true)?.unwrap_or(0);
    let vt = index(1, false)?;
    let vn = index(2, false)?;
    Ok(Corner { v, vt, vn })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_corners_negative_indices_and_ngons() {
        let obj = parse(
            b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0 0\nvt 1 0 0\nvn 0 0 1\n\
              o quad\nf 1/1 2//1 -2/-1/-1 4\n",
        )
        .unwrap();
        assert_eq!(obj.groups.len(), 1);
        let g = &obj.groups[0];
        assert_eq!(g.name, "quad");
        assert_eq!(g.triangles.len(), 2);
        assert_eq!(
            g.triangles[0],
            [
                Corner {
                    v: 0,
                    vt: Some(0),
                    vn: None
                },
                Corner {
                    v: 1,
                    vt: None,
                    vn: Some(0)
                },
                Corner {
                    v: 2,
                    vt: Some(1),
                    vn: Some(0)
                },
            ]
        );
        assert_eq!(
            g.triangles[1][2],
            Corner {
                v: 3,
                vt: None,
                vn: None
            }
        );
    }

    #[test]
    fn groups_split_at_o_g_and_material_changes() {
        let obj = parse(
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng a\nusemtl m1\nf 1 2 3\nusemtl m2\nf 1 2 3\n\
              usemtl m2\nf 1 2 3\no b\nf 1 2 3\ng empty\n",
        )
        .unwrap();
        let summary: Vec<(&str, Option<&str>, usize)> = obj
            .groups
            .iter()
            .map(|g| (g.name.as_str(), g.material.as_deref(), g.triangles.len()))
            .collect();
        assert_eq!(
            summary,
            vec![
                ("a", Some("m1"), 1),
                ("a", Some("m2"), 2),
                ("b", Some("m2"), 1)
            ]
        );
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n").unwrap_err();
        assert!(
            e.starts_with("line 5:") && e.contains("vertex index 9"),
            "{e}"
        );
        let e = parse(b"v 0 0\n").unwrap_err();
        assert!(e.starts_with("line 1:"), "{e}");
        let e = parse(b"v 0 0 0\nf 1 0 1\n").unwrap_err();
        assert!(e.contains("start at 1"), "{e}");
        let e = parse(b"v 0 0 0\nv 1 x 0\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("\"x\""), "{e}");
    }

    #[test]
    fn colours_and_three_component_texcoords() {
        let obj = parse(b"v 0 0 0\nv 1 0 0 1 0 0\nvt 0.5 0.25 0\n").unwrap();
        assert_eq!(obj.colors, vec![[1.0; 3], [1.0, 0.0, 0.0]]);
        assert_eq!(obj.texcoords, vec![[0.5, 0.25]]);
    }
}
