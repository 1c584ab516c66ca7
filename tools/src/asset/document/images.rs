//! The bytes of an image, wherever the file stores them (a buffer view, a data: URI or a file
//! beside the glTF; URIs were resolved and confined to the input's folder at load).

use super::{Document, ImageSource};
use crate::asset::uri;
use crate::error::Result;

impl Document {
    /// The encoded bytes (PNG, JPEG, ...) of `images[index]`; an error names the image when it
    /// has no source or its source cannot be read.
    pub fn image_bytes(&self, index: usize) -> Result<Vec<u8>> {
        let image = self.array("images").get(index);
        // A document built in memory has no storage recorded: read it from the JSON (a data:
        // URI or a buffer view; files are only read through `load`, which confines them).
        let built = match image {
            _ if self.images.get(index).is_some() => None,
            Some(i) if i.get("bufferView").is_some() => Some(ImageSource::BufferView),
            Some(i)
                if i.get("uri")
                    .and_then(serde_json::Value::as_str)
                    .is_some_and(uri::is_data) =>
            {
                Some(ImageSource::DataUri)
            }
            _ => Some(ImageSource::Missing),
        };
        match built.as_ref().or(self.images.get(index)) {
            Some(ImageSource::BufferView) => {
                let view = image
                    .and_then(|i| i.get("bufferView"))
                    .and_then(serde_json::Value::as_u64)
                    .and_then(|v| self.view_bytes(v as usize))
                    .ok_or_else(|| {
                        self.error(format!("images[{index}]: its bufferView cannot be read"))
                    })?;
                Ok(view.to_vec())
            }
            Some(ImageSource::DataUri) => {
                let text = image
                    .and_then(|i| i.get("uri"))
                    .and_then(serde_json::Value::as_str)
                    .unwrap_or_default();
                uri::decode_data(text)
                    .map(|(_, bytes)| bytes)
                    .map_err(|e| self.error(format!("images[{index}]: {e}")))
            }
            Some(ImageSource::File(file)) => crate::asset::read::read_file(file).map_err(|e| {
                self.error(format!(
                    "images[{index}]: {}: {}",
                    file.display(),
                    e.message
                ))
            }),
            Some(ImageSource::Missing) | None => {
                Err(self.error(format!("images[{index}] has no uri and no bufferView")))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::asset::document::Document;
    use serde_json::json;
    use std::path::Path;

    #[test]
    fn image_bytes_from_a_view_a_data_uri_and_a_loaded_file() {
        let mut doc = Document::new(Path::new("i.gltf"), "test");
        let view = doc.push_view(b"\x89PNG-bytes", None, None);
        doc.push(
            "images",
            json!({"bufferView": view, "mimeType": "image/png"}),
        );
        doc.push("images", json!({"uri": "data:image/png;base64,aGk="}));
        doc.push("images", json!({"uri": "elsewhere.png"}));
        doc.push("images", json!({"name": "nothing"}));
        assert_eq!(doc.image_bytes(0).unwrap(), b"\x89PNG-bytes");
        assert_eq!(doc.image_bytes(1).unwrap(), b"hi");
        // A file is only read once load has resolved and confined it.
        assert!(doc.image_bytes(2).is_err());
        let e = doc.image_bytes(3).unwrap_err();
        assert!(e.message.contains("images[3]"), "{}", e.message);
        // Through a GLB and load (which records where each image is): the same bytes.
        doc.array_mut("images").truncate(2);
        let loaded = Document::from_slice(&doc.to_glb().unwrap(), Path::new("i.glb")).unwrap();
        assert_eq!(loaded.image_bytes(0).unwrap(), b"\x89PNG-bytes");
        assert_eq!(loaded.image_bytes(1).unwrap(), b"hi");
    }
}
