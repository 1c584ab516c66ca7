//! The GLB container: a 12-byte header, a JSON chunk, an optional BIN chunk.
//!
//! Written by hand rather than with `gltf::Glb` because that parser panics on a header length
//! below 12 and rejects chunk types it does not know, which the spec says readers must skip.

use std::io::{self, Write};

/// The chunks of a parsed GLB file.
#[derive(Debug)]
pub struct Chunks<'a> {
    /// The JSON chunk, trailing padding included.
    pub json: &'a [u8],
    /// The BIN chunk, if present, padding included.
    pub bin: Option<&'a [u8]>,
    /// Number of chunks of unknown type that were skipped.
    pub skipped: usize,
}

const MAGIC: &[u8; 4] = b"glTF";
const JSON: u32 = 0x4E4F_534A;
const BIN: u32 = 0x004E_4942;

/// Whether `bytes` starts like a GLB file.
pub fn is_glb(bytes: &[u8]) -> bool {
    bytes.len() >= 4 && &bytes[..4] == MAGIC
}

fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Split a GLB file into its chunks, checking every length against the data.
pub fn parse(bytes: &[u8]) -> Result<Chunks<'_>, String> {
    if !is_glb(bytes) {
        return Err("not a GLB file (bad magic)".into());
    }
    let version = u32_at(bytes, 4).ok_or("truncated GLB header")?;
    if version != 2 {
        return Err(format!("GLB version {version} is not supported (only 2)"));
    }
    let length = u32_at(bytes, 8).ok_or("truncated GLB header")? as usize;
    if length < 12 {
        return Err(format!(
            "GLB header length {length} is below the 12-byte header"
        ));
    }
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: header says {length} bytes, file has {}",
            bytes.len()
        ));
    }
    let body = &bytes[..length];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    let mut skipped = 0;
    let mut index = 0;
    while at < body.len() {
        let chunk_len = u32_at(body, at).ok_or("truncated GLB chunk header")? as usize;
        let chunk_type = u32_at(body, at + 4).ok_or("truncated GLB chunk header")?;
        let start = at + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|&end| end <= body.len())
            .ok_or_else(|| {
                format!(
                    "truncated GLB: chunk {index} claims {chunk_len} bytes, {} remain",
                    body.len().saturating_sub(start)
                )
            })?;
        let data = &body[start..end];
        match (index, chunk_type) {
            (0, JSON) => json = Some(data),
            (0, _) => return Err("the first GLB chunk is not JSON".into()),
            (1, BIN) => bin = Some(data),
            (_, JSON) => return Err("more than one JSON chunk".into()),
            (_, BIN) => return Err("a BIN chunk that is not the second chunk".into()),
            _ => skipped += 1,
        }
        // Chunks start on 4-byte boundaries; a writer that forgot the padding is tolerated.
        at = end.next_multiple_of(4).min(body.len());
        index += 1;
    }
    let json = json.ok_or("GLB has no JSON chunk")?;
    Ok(Chunks { json, bin, skipped })
}

/// Write a GLB file: `json` (padded with spaces) and a BIN chunk assembled from `bin_parts`.
///
/// The BIN chunk is streamed part by part so that the caller never has to concatenate the
/// original buffer and the appended hull data in memory.
pub fn write<W: Write + ?Sized>(out: &mut W, json: &[u8], bin_parts: &[&[u8]]) -> io::Result<()> {
    let json_padded = json.len().next_multiple_of(4);
    let bin_len: usize = bin_parts.iter().map(|p| p.len()).sum();
    let bin_padded = bin_len.next_multiple_of(4);
    let mut total = 12 + 8 + json_padded;
    if !bin_parts.is_empty() {
        total += 8 + bin_padded;
    }
    let total = u32::try_from(total)
        .map_err(|_| io::Error::other("the output exceeds the 4 GiB limit of GLB"))?;
    out.write_all(MAGIC)?;
    out.write_all(&2u32.to_le_bytes())?;
    out.write_all(&total.to_le_bytes())?;
    out.write_all(&(json_padded as u32).to_le_bytes())?;
    out.write_all(&JSON.to_le_bytes())?;
    out.write_all(json)?;
    out.write_all(&b"   "[..json_padded - json.len()])?;
    if !bin_parts.is_empty() {
        out.write_all(&(bin_padded as u32).to_le_bytes())?;
        out.write_all(&BIN.to_le_bytes())?;
        for part in bin_parts {
            out.write_all(part)?;
        }
        out.write_all(&[0u8; 3][..bin_padded - bin_len])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_truncation() {
        let mut bytes = Vec::new();
        write(&mut bytes, b"{\"asset\":{}}", &[b"abc", b"de"]).unwrap();
        let chunks = parse(&bytes).unwrap();
        assert_eq!(chunks.json.trim_ascii_end(), b"{\"asset\":{}}");
        assert_eq!(&chunks.bin.unwrap()[..5], b"abcde");
        for cut in [3, 11, 19, bytes.len() - 1] {
            assert!(parse(&bytes[..cut]).is_err(), "cut at {cut} must fail");
        }
        let mut short = bytes.clone();
        short[8..12].copy_from_slice(&4u32.to_le_bytes());
        assert!(parse(&short).unwrap_err().contains("below"));
    }
}
