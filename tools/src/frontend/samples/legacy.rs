//! An OBJ as old Windows exporters write it: Latin-1 (Windows-1252) names in its groups,
//! objects and materials, every face form mixed in one object, three-component texture
//! coordinates, negative indices, `\` line continuations, smoothing groups, a zero-area face,
//! and an MTL with a `map_Kd` option and `Tr` transparency. The bytes are not valid UTF-8.

/// The OBJ and MTL bytes (`legacy.obj`, `legacy.mtl`).
///
/// Long because it is the file itself, line by line: a data table of OBJ statements, each
/// with the quirk it stands for.
pub fn legacy_obj() -> (Vec<u8>, Vec<u8>) {
    let mut obj: Vec<u8> = Vec::new();
    let mut line = |text: &[u8]| {
        obj.extend_from_slice(text);
        obj.extend_from_slice(b"\r\n"); // CRLF, as Windows writes it
    };
    line(b"# Exported by an old 3ds Max plug-in: Latin-1 names, CRLF line endings");
    line(b"mtllib legacy.mtl");
    // The walls: a box, its faces in every form (v, v/vt, v//vn, v/vt/vn).
    line(b"o Fa\xE7ade");
    line(b"g Fa\xE7ade \xC9tage");
    for (x, y, z) in [
        (-1.0, 0.0, -0.75),
        (1.0, 0.0, -0.75),
        (1.0, 1.5, -0.75),
        (-1.0, 1.5, -0.75),
        (-1.0, 0.0, 0.75),
        (1.0, 0.0, 0.75),
        (1.0, 1.5, 0.75),
        (-1.0, 1.5, 0.75),
    ] {
        line(format!("v {x:.4} {y:.4} {z:.4}").as_bytes());
    }
    for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
        line(format!("vt {u:.4} {v:.4} 0.0000").as_bytes()); // u v w
    }
    for n in ["0 0 -1", "0 0 1", "-1 0 0", "1 0 0", "0 -1 0", "0 1 0"] {
        line(format!("vn {n}").as_bytes());
    }
    line(b"usemtl Brique rouge");
    line(b"s 1");
    line(b"f 1/1 4/4 3/3 2/2"); // back (-z): v/vt
    line(b"f 5//2 6//2 7//2 8//2"); // front (+z): v//vn
    line(b"f 1/1/3 5/2/3 \\"); // left (-x): v/vt/vn, continued
    line(b"  8/3/3 4/4/3");
    line(b"f 2 3 7 6"); // right (+x): v
    line(b"s off");
    line(b"usemtl Ardoise");
    line(b"f 1/1/5 2/2/5 6/3/5 5/4/5"); // floor
    line(b"f 4 8 7 3"); // the top, closed under the roof
    line(b"f 1 2 1"); // a zero-area face, as exporters leave them
    // The roof: a prism on the walls, with negative (relative) indices.
    line(b"o Toit");
    for (x, y, z) in [
        (-1.1, 1.5, -0.85),
        (1.1, 1.5, -0.85),
        (1.1, 1.5, 0.85),
        (-1.1, 1.5, 0.85),
        (-1.1, 2.3, 0.0),
        (1.1, 2.3, 0.0),
    ] {
        line(format!("v {x:.4} {y:.4} {z:.4}").as_bytes());
    }
    line(b"usemtl Ardoise");
    line(b"f -6 -5 -4 -3"); // bottom, facing down
    line(b"f -5 -6 -2 -1"); // back slope
    line(b"f -3 -4 -1 -2"); // front slope
    line(b"f -6 -3 -2"); // left gable
    line(b"f -5 -1 -4"); // right gable
    // A window pane: a card, half transparent.
    line(b"o Fen\xEAtre");
    for (x, y) in [(-0.4, 0.5), (0.4, 0.5), (0.4, 1.1), (-0.4, 1.1)] {
        line(format!("v {x:.4} {y:.4} 0.7600").as_bytes());
    }
    line(b"usemtl Fen\xEAtre");
    line(b"f -4 -3 -2 -1");

    let mut mtl: Vec<u8> = Vec::new();
    for text in [
        &b"# Latin-1 material names"[..],
        b"newmtl Brique rouge",
        b"Ka 0.1 0.05 0.05",
        b"Kd 0.72 0.25 0.18",
        b"illum 2",
        b"newmtl Ardoise",
        b"Kd 0.25 0.27 0.32",
        b"newmtl Fen\xEAtre",
        b"Kd 0.6 0.8 0.95",
        b"Tr 0.5",
    ] {
        mtl.extend_from_slice(text);
        mtl.extend_from_slice(b"\r\n");
    }
    (obj, mtl)
}
