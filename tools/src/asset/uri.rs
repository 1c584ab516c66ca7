//! The URIs of buffers and images: data: URIs, and relative file references kept inside the
//! input's folder unless the user allows otherwise.

use base64::Engine as _;
use std::path::{Component, Path, PathBuf};

/// What a `uri` property points to.
#[derive(Debug)]
pub enum Target {
    /// Inline base64 data, with its media type (may be empty).
    Data {
        /// The media type (may be empty).
        mime: String,
        /// The decoded bytes.
        bytes: Vec<u8>,
    },
    /// A file, resolved against the input's folder.
    File(PathBuf),
}

/// Whether `uri` is a data: URI.
pub fn is_data(uri: &str) -> bool {
    // Bytes, not a str slice: byte 5 may fall inside a character.
    uri.as_bytes()
        .get(..5)
        .is_some_and(|p| p.eq_ignore_ascii_case(b"data:"))
}

/// Resolve `uri` against `base_dir`.
///
/// Refuses absolute paths, other schemes and `..` steps that leave `base_dir` unless
/// `allow_external`; remote URIs are always refused (a build step must not fetch).
pub fn resolve(uri: &str, base_dir: &Path, allow_external: bool) -> Result<Target, String> {
    if is_data(uri) {
        return decode_data(uri).map(|(mime, bytes)| Target::Data { mime, bytes });
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| format!("URI {uri:?} is not valid UTF-8 once decoded"))?;
    let scheme_end = decoded.find(':');
    let has_scheme = scheme_end.is_some_and(|i| {
        i > 1
            && decoded[..i]
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    let path_text = if has_scheme {
        let lower = decoded.to_ascii_lowercase();
        if let Some(rest) = lower.strip_prefix("file://") {
            if !allow_external {
                return Err(format!(
                    "URI {uri:?} is an absolute file URI; pass --allow-external to read it"
                ));
            }
            decoded[decoded.len() - rest.len()..].to_string()
        } else {
            return Err(format!(
                "URI {uri:?} is not a local file; remote URIs are not fetched"
            ));
        }
    } else {
        decoded.replace('\\', "/")
    };
    let path = Path::new(&path_text);
    let absolute = path.is_absolute() || path_text.starts_with('/') || looks_like_drive(&path_text);
    if absolute && !allow_external {
        return Err(format!(
            "URI {uri:?} is an absolute path outside the input's folder; pass --allow-external to read it"
        ));
    }
    if !absolute && !allow_external && leaves_folder(path) {
        return Err(format!(
            "URI {uri:?} leaves the input's folder; pass --allow-external to read it"
        ));
    }
    Ok(Target::File(if absolute {
        path.to_path_buf()
    } else {
        base_dir.join(path)
    }))
}

fn looks_like_drive(text: &str) -> bool {
    let b = text.as_bytes();
    b.len() >= 3 && b[0].is_ascii_alphabetic() && b[1] == b':' && (b[2] == b'/' || b[2] == b'\\')
}

/// Whether a relative path climbs above its starting folder at any point.
pub fn leaves_folder(path: &Path) -> bool {
    let mut depth: i64 = 0;
    for component in path.components() {
        match component {
            Component::ParentDir => depth -= 1,
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::RootDir | Component::Prefix(_) => return true,
        }
        if depth < 0 {
            return true;
        }
    }
    false
}

/// Decode a base64 data: URI into its media type and bytes.
pub fn decode_data(uri: &str) -> Result<(String, Vec<u8>), String> {
    let rest = uri
        .get(5..)
        .filter(|_| is_data(uri))
        .ok_or("not a data: URI")?;
    let comma = rest.find(',').ok_or("data: URI has no comma")?;
    let (meta, payload) = (&rest[..comma], &rest[comma + 1..]);
    let Some(mime) = meta.strip_suffix(";base64") else {
        return Err("data: URI is not base64-encoded (glTF requires base64)".into());
    };
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    let bytes = engine
        .decode(payload.trim_end())
        .map_err(|e| format!("data: URI has bad base64: {e}"))?;
    Ok((mime.to_string(), bytes))
}

/// Encode bytes as a base64 data: URI.
pub fn encode_data(mime: &str, bytes: &[u8]) -> String {
    format!(
        "data:{mime};base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// Encode a relative path as a URI (percent-encoding what a URI cannot carry).
pub fn encode_path(path: &str) -> String {
    const SET: &percent_encoding::AsciiSet = &percent_encoding::CONTROLS
        .add(b' ')
        .add(b'"')
        .add(b'#')
        .add(b'%')
        .add(b'<')
        .add(b'>')
        .add(b'?')
        .add(b'`')
        .add(b'{')
        .add(b'}');
    percent_encoding::utf8_percent_encode(path, SET).to_string()
}

/// Guess an image's media type from its first bytes.
pub fn sniff_image_mime(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
        Some("image/webp")
    } else if bytes.starts_with(b"\xABKTX 20\xBB") {
        Some("image/ktx2")
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_paths_that_leave_the_folder() {
        let base = Path::new("/models/a");
        assert!(
            resolve("../b.bin", base, false)
                .unwrap_err()
                .contains("leaves")
        );
        assert!(resolve("x/../../b.bin", base, false).is_err());
        assert!(
            resolve("/etc/passwd", base, false)
                .unwrap_err()
                .contains("absolute")
        );
        assert!(resolve("file:///etc/passwd", base, false).is_err());
        assert!(resolve("C:\\x.bin", base, false).is_err());
        assert!(
            resolve("https://example.com/a.bin", base, true)
                .unwrap_err()
                .contains("remote")
        );
        match resolve("tex/a%20b.png", base, false).unwrap() {
            Target::File(p) => assert_eq!(p, Path::new("/models/a/tex/a b.png")),
            other => panic!("{other:?}"),
        }
        match resolve("..\\b.bin", base, true).unwrap() {
            Target::File(p) => assert_eq!(p, Path::new("/models/a/../b.bin")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn data_uris_round_trip() {
        let uri = encode_data("application/octet-stream", b"hello");
        let (mime, bytes) = decode_data(&uri).unwrap();
        assert_eq!(
            (mime.as_str(), bytes.as_slice()),
            ("application/octet-stream", &b"hello"[..])
        );
        assert!(decode_data("data:text/plain,hello").is_err());
    }
}
