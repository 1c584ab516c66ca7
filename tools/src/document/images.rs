//! The bytes of an image, wherever the file stores them (a buffer view, a data: URI or a file
//! beside the glTF; URIs were resolved and confined to the input's folder at load).

use super::{Document, ImageSource};
use crate::error::Result;
use crate::uri;

impl Document {
    /// The encoded bytes (PNG, JPEG, ...) of `images[index]`; an error names the image when it
    /// has no source or its source cannot be read.
    pub fn image_bytes(&self, index: usize) -> Result<Vec<u8>> {
        let image = self.array("images").get(index);
        match self.images.get(index) {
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
            Some(ImageSource::File(file)) => crate::load::read_file(file).map_err(|e| {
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
