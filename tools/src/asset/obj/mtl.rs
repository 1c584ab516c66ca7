//! MTL materials: the name, diffuse colour (`Kd`), opacity (`d`, or `Tr` = 1 - d) and diffuse
//! texture (`map_Kd`, its options skipped, its file name the rest of the line). Other
//! statements (specular, ambient, illumination models) have no glTF base-colour meaning.

use super::text::{self, decode};

/// One `newmtl` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Its name, exactly as written (decoded to UTF-8).
    pub name: String,
    /// Diffuse colour.
    pub diffuse: Option<[f32; 3]>,
    /// Opacity (1 = opaque).
    pub opacity: Option<f32>,
    /// The diffuse texture's file name, as written.
    pub diffuse_map: Option<String>,
}

/// `map_*` options and how many arguments each takes (the MTL spec's list).
const MAP_OPTIONS: &[(&[u8], usize)] = &[
    (b"-blendu", 1),
    (b"-blendv", 1),
    (b"-bm", 1),
    (b"-boost", 1),
    (b"-cc", 1),
    (b"-clamp", 1),
    (b"-imfchan", 1),
    (b"-mm", 2),
    (b"-o", 3),
    (b"-s", 3),
    (b"-t", 3),
    (b"-texres", 1),
    (b"-type", 1),
];

/// Parse MTL bytes; the error names the line.
pub fn parse(bytes: &[u8]) -> Result<Vec<Material>, String> {
    let mut out: Vec<Material> = Vec::new();
    for line in text::lines(bytes) {
        let n = line.number;
        let Some((key, rest)) = text::keyword(&line.text) else {
            continue;
        };
        if key == b"newmtl" {
            out.push(Material {
                name: decode(rest),
                diffuse: None,
                opacity: None,
                diffuse_map: None,
            });
            continue;
        }
        let Some(m) = out.last_mut() else {
            continue; // statements before the first newmtl belong to no material
        };
        let at = |e: String| format!("line {n}: {e}");
        match key {
            b"Kd" => {
                // `Kd spectral file` and `Kd xyz` exist too: only plain RGB is a base colour.
                if rest.first().is_some_and(|c| c.is_ascii_alphabetic()) {
                    continue;
                }
                let (c, count) = text::numbers::<3>(rest, 1).map_err(|e| at(format!("Kd: {e}")))?;
                // One value means grey.
                m.diffuse = Some(if count == 1 { [c[0]; 3] } else { c });
            }
            b"d" => {
                let rest = rest.strip_prefix(b"-halo").unwrap_or(rest);
                let (d, _) = text::numbers::<1>(rest, 1).map_err(|e| at(format!("d: {e}")))?;
                m.opacity = Some(d[0]);
            }
            b"Tr" if m.opacity.is_none() => {
                let (t, _) = text::numbers::<1>(rest, 1).map_err(|e| at(format!("Tr: {e}")))?;
                m.opacity = Some(1.0 - t[0]);
            }
            b"map_Kd" => m.diffuse_map = map_file(rest),
            _ => {}
        }
    }
    Ok(out)
}

/// The file name of a `map_*` statement: what follows its options (it may contain spaces).
fn map_file(mut rest: &[u8]) -> Option<String> {
    loop {
        let end = rest
            .iter()
            .position(|c| c.is_ascii_whitespace())
            .unwrap_or(rest.len());
        let Some(&(_, args)) = MAP_OPTIONS.iter().find(|(o, _)| *o == &rest[..end]) else {
            break;
        };
        let mut skip = end;
        for _ in 0..args {
            // An option's arguments are numbers or on/off words, never the file name.
            let after = &rest[skip..];
            let start = after
                .iter()
                .position(|c| !c.is_ascii_whitespace())
                .unwrap_or(after.len());
            let len = after[start..]
                .iter()
                .position(|c| c.is_ascii_whitespace())
                .unwrap_or(after.len() - start);
            skip += start + len;
        }
        rest = rest[skip..].trim_ascii_start();
    }
    (!rest.is_empty()).then(|| decode(rest))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn materials_with_latin1_names_options_and_spaces() {
        let m = parse(
            b"# 3ds Max\nnewmtl Fa\xE7ade\nKd 0.8 0.7 0.6\nTr 0.25\n\
              map_Kd -s 1 1 1 -bm 0.5 my texture.png\nnewmtl grey\nKd 0.5\nd 1\nTr 0.9\n",
        )
        .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].name, "Façade");
        assert_eq!(m[0].diffuse, Some([0.8, 0.7, 0.6]));
        assert_eq!(m[0].opacity, Some(0.75));
        assert_eq!(m[0].diffuse_map.as_deref(), Some("my texture.png"));
        assert_eq!(m[1].diffuse, Some([0.5; 3]));
        assert_eq!(m[1].opacity, Some(1.0), "d wins over a later Tr");
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"newmtl a\n\nKd 1 oops 1\n").unwrap_err();
        assert!(e.starts_with("line 3: Kd:"), "{e}");
    }
}
