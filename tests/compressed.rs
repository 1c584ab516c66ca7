//! Compressed and unusual inputs: EXT_meshopt_compression (decoded with the `meshopt` crate,
//! body left compressed, hull written plain), primitives sharing accessors, and a mesh shown by
//! a skinned and an unskinned node.

mod common;

use common::*;
use serde_json::{Value, json};
use std::path::Path;

/// Rewrite a GLB so that every vertex and index buffer view is EXT_meshopt_compression
/// compressed: buffer 0 holds the compressed streams, buffer 1 is the (empty) fallback.
fn compress(input: &Path, output: &Path) {
    let g = read_gltf(input);
    let mut json = g.json.clone();
    let mut compressed: Vec<u8> = Vec::new();
    let mut fallback_len = 0usize;
    let views = json["bufferViews"].as_array().unwrap().clone();
    let accessors = json["accessors"].as_array().unwrap().clone();
    let mut new_views = Vec::new();
    for (i, view) in views.iter().enumerate() {
        let bytes = g.view(i).to_vec();
        let users: Vec<&Value> = accessors
            .iter()
            .filter(|a| a["bufferView"].as_u64() == Some(i as u64))
            .collect();
        let is_index = view["target"].as_u64() == Some(34963);
        let (mode, stride, count, encoded) = if is_index {
            let a = users[0];
            let idx: Vec<u32> = g.indices(accessors.iter().position(|x| x == a).unwrap());
            let vertex_count = idx.iter().max().map_or(0, |m| *m as usize + 1);
            let enc = meshopt::encode_index_buffer(&idx, vertex_count).unwrap();
            // The decoder writes indices of the accessor's component size.
            let stride = if a["componentType"] == 5123 { 2 } else { 4 };
            ("TRIANGLES", stride, idx.len(), enc)
        } else {
            let stride = 12usize;
            let count = bytes.len() / stride;
            let verts: Vec<[u8; 12]> = bytes
                .chunks_exact(12)
                .map(|c| c.try_into().unwrap())
                .collect();
            (
                "ATTRIBUTES",
                stride,
                count,
                meshopt::encode_vertex_buffer(&verts).unwrap(),
            )
        };
        while !compressed.len().is_multiple_of(4) {
            compressed.push(0);
        }
        let offset = compressed.len();
        compressed.extend_from_slice(&encoded);
        while !fallback_len.is_multiple_of(4) {
            fallback_len += 1;
        }
        let fb_offset = fallback_len;
        fallback_len += count * stride;
        let mut v = view.as_object().unwrap().clone();
        v.insert("buffer".into(), json!(1));
        v.insert("byteOffset".into(), json!(fb_offset));
        v.insert("byteLength".into(), json!(count * stride));
        v.insert(
            "extensions".into(),
            json!({"EXT_meshopt_compression": {"buffer": 0, "byteOffset": offset, "byteLength": encoded.len(), "byteStride": stride, "count": count, "mode": mode}}),
        );
        new_views.push(Value::Object(v));
    }
    json["bufferViews"] = Value::Array(new_views);
    json["buffers"] = json!([
        {"byteLength": compressed.len()},
        {"byteLength": fallback_len, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}
    ]);
    json["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
    json["extensionsRequired"] = json!(["EXT_meshopt_compression"]);
    let text = serde_json::to_vec(&json).unwrap();
    let mut glb = Vec::new();
    celhull::asset::glb::write(&mut glb, &text, &[&compressed]).unwrap();
    std::fs::write(output, glb).unwrap();
}

fn hulls_of(g: &Gltf) -> Vec<Vec<[f32; 3]>> {
    let mut out = Vec::new();
    for m in 0..g.json["meshes"].as_array().unwrap().len() {
        for (_, h) in hull_pairs(&g.json, m) {
            let acc = g.json["meshes"][m]["primitives"][h]["attributes"]["POSITION"]
                .as_u64()
                .unwrap();
            out.push(g.vec3(acc as usize));
        }
    }
    out
}

#[test]
fn meshopt_compressed_input_gets_the_same_hull_and_stays_compressed() {
    let dir = tempfile::tempdir().unwrap();
    let plain = root().join("assets/robot.glb");
    let packed = dir.path().join("robot.meshopt.glb");
    compress(&plain, &packed);
    let (a, b) = (dir.path().join("a.glb"), dir.path().join("b.glb"));
    let (plain_baked, _) = bake(&plain, &a, &["-q"]);
    let (baked, _) = bake(&packed, &b, &["-q"]);
    assert_eq!(
        hulls_of(&plain_baked),
        hulls_of(&baked),
        "hull differs between the plain and the compressed input"
    );
    // Body views keep their compression; hull views are plain, in the data buffer.
    let input = read_gltf(&packed);
    let body_views = input.json["bufferViews"].as_array().unwrap().len();
    for (i, view) in baked.json["bufferViews"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        if i < body_views {
            assert_eq!(view, &input.json["bufferViews"][i], "body view {i} changed");
        } else {
            assert!(
                view.get("extensions").is_none() && view["buffer"] == 0,
                "hull view {i}: {view}"
            );
        }
    }
    assert!(
        baked.json["extensionsRequired"]
            .as_array()
            .unwrap()
            .contains(&json!("EXT_meshopt_compression"))
    );
    let stripped = dir.path().join("s.glb");
    celhull_ok(&[
        "strip",
        b.to_str().unwrap(),
        "-o",
        stripped.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(
        read_gltf(&stripped).json,
        input.json,
        "strip gives back the compressed file's JSON"
    );
    let reports = validate(&[b.clone(), packed.clone()]);
    let allowed = reports[1].problem_codes();
    for code in reports[0].problem_codes() {
        assert!(
            allowed.contains(&code),
            "new validator issue {code}: {:?}",
            reports[0].messages
        );
    }
}

#[test]
fn shared_accessors_and_a_mesh_shown_skinned_and_unskinned() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::new();
    let (p, i) = octahedron();
    let pos = b.floats(&p, 3);
    let idx = b.indices(&i);
    let uv0 = b.floats(&[0.0; 12], 2);
    let uv1 = b.floats(&[0.5; 12], 2);
    let color = b.floats(&[1.0; 24], 4);
    // Two primitives of one mesh share POSITION and indices; both carry two UV sets and colours.
    let attrs = json!({"POSITION": pos, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1, "COLOR_0": color});
    let mesh = b.mesh(
        "gem",
        vec![
            json!({"attributes": attrs, "indices": idx}),
            json!({"attributes": attrs, "indices": idx}),
        ],
    );
    let n0 = b.node(json!({"name": "plain", "mesh": mesh}));
    let n1 = b.node(json!({"name": "copy", "mesh": mesh, "translation": [3.0, 0.0, 0.0]}));
    let input = b.write(&dir.path().join("shared.gltf"), &[n0, n1]);
    let out = dir.path().join("shared.glb");
    let (g, _) = bake(&input, &out, &["--width", "0.1", "-q"]);
    let pairs = hull_pairs(&g.json, 0);
    assert_eq!(
        pairs.len(),
        2,
        "one hull per primitive, even when they share accessors"
    );
    let reports = validate(std::slice::from_ref(&out));
    assert!(
        reports[0].problem_codes().is_empty(),
        "{:?}",
        reports[0].messages
    );
    assert!(lost(&normalized(&read_gltf(&input)), &normalized(&g)).is_empty());

    // SimpleSkin's mesh, also shown by a node without the skin.
    let Some(corpus) = corpus() else { return };
    let skin = read_gltf(&corpus.join("SimpleSkin/SimpleSkin.gltf"));
    let mut json = skin.json.clone();
    json["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "unskinned copy", "mesh": 0, "translation": [2.0, 0.0, 0.0]}));
    let count = json["nodes"].as_array().unwrap().len();
    json["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!(count - 1));
    let input = dir.path().join("reuse.gltf");
    std::fs::write(&input, serde_json::to_vec(&json).unwrap()).unwrap();
    let out = dir.path().join("reuse.glb");
    let (g, stderr) = bake(&input, &out, &[]);
    assert!(
        stderr.contains("warning") && stderr.contains("unskinned copy"),
        "{stderr}"
    );
    let (_, h) = hull_pairs(&g.json, 0)[0];
    let hp = &g.json["meshes"][0]["primitives"][h];
    assert!(
        hp["attributes"].get("JOINTS_0").is_some() && hp["attributes"].get("WEIGHTS_0").is_some()
    );
    let reports = validate(&[out.clone(), input.clone()]);
    for code in reports[0].problem_codes() {
        assert!(
            reports[1].problem_codes().contains(&code),
            "new validator issue {code}: {:?}",
            reports[0].messages
        );
    }
}
