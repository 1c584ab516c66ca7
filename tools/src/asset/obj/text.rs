//! OBJ and MTL text as exporters write it: logical lines (a trailing `\` continues a line)
//! with their line numbers, split into byte tokens, and names decoded as UTF-8 where valid,
//! else as Windows-1252 (old Windows exporters, 3ds Max among them, write Latin-1 names).

/// One logical line: its 1-based number (of its first physical line) and its bytes, with
/// continuations joined by a space and the line ending removed.
pub struct Line<'a> {
    /// Line number of the first physical line.
    pub number: usize,
    /// The text, continuations joined.
    pub text: std::borrow::Cow<'a, [u8]>,
}

/// The logical lines of `bytes` (LF, CRLF or CR endings; `\` at the end continues).
pub fn lines(bytes: &[u8]) -> impl Iterator<Item = Line<'_>> {
    let mut rest = bytes;
    let mut number = 0usize;
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let start = number + 1;
        let mut joined: Option<Vec<u8>> = None;
        loop {
            let end = rest
                .iter()
                .position(|&b| b == b'\n' || b == b'\r')
                .unwrap_or(rest.len());
            let line = &rest[..end];
            let mut next = end;
            if rest.get(next) == Some(&b'\r') {
                next += 1;
            }
            if rest.get(next) == Some(&b'\n') && (next == end || rest[end] == b'\r') {
                next += 1;
            }
            rest = &rest[next.min(rest.len())..];
            number += 1;
            let trimmed = trim_end(line);
            match trimmed.strip_suffix(b"\\") {
                Some(head) if !rest.is_empty() => {
                    let buf = joined.get_or_insert_with(Vec::new);
                    buf.extend_from_slice(head);
                    buf.push(b' ');
                }
                _ => {
                    let text = match joined {
                        Some(mut buf) => {
                            buf.extend_from_slice(line);
                            std::borrow::Cow::Owned(buf)
                        }
                        None => std::borrow::Cow::Borrowed(line),
                    };
                    return Some(Line {
                        number: start,
                        text,
                    });
                }
            }
        }
    })
}

fn trim_end(b: &[u8]) -> &[u8] {
    let end = b
        .iter()
        .rposition(|c| !c.is_ascii_whitespace())
        .map_or(0, |i| i + 1);
    &b[..end]
}

fn trim(b: &[u8]) -> &[u8] {
    let start = b
        .iter()
        .position(|c| !c.is_ascii_whitespace())
        .unwrap_or(b.len());
    trim_end(&b[start..])
}

/// The keyword of a line and the rest of it, trimmed (`None` for blank and comment lines).
pub fn keyword(line: &[u8]) -> Option<(&[u8], &[u8])> {
    let line = trim(line);
    if line.is_empty() || line[0] == b'#' {
        return None;
    }
    let end = line
        .iter()
        .position(|c| c.is_ascii_whitespace())
        .unwrap_or(line.len());
    Some((&line[..end], trim(&line[end..])))
}

/// The whitespace-separated tokens of `rest`.
pub fn tokens(rest: &[u8]) -> impl Iterator<Item = &[u8]> {
    rest.split(|c| c.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// Up to `N` numbers from `rest`; `Err` names the token that is not one. Fewer than `min`
/// numbers is an error too.
pub fn numbers<const N: usize>(rest: &[u8], min: usize) -> Result<([f32; N], usize), String> {
    let mut out = [0.0f32; N];
    let mut n = 0;
    for token in tokens(rest) {
        if n == N {
            break; // extra values (a `vt`'s w, a `v`'s weight) are ignored
        }
        let text = std::str::from_utf8(token).ok();
        out[n] = text
            .and_then(|t| t.parse::<f32>().ok())
            .ok_or_else(|| format!("{:?} is not a number", decode(token)))?;
        n += 1;
    }
    if n < min {
        return Err(format!("expected at least {min} numbers, found {n}"));
    }
    Ok((out, n))
}

/// Windows-1252's characters for bytes 0x80..=0x9F (the WHATWG table; the five unassigned
/// bytes map to the C1 controls, as browsers do). Every other byte is its Latin-1 code point.
const CP1252_HIGH: [char; 32] = [
    '\u{20AC}', '\u{81}', '\u{201A}', '\u{192}', '\u{201E}', '\u{2026}', '\u{2020}', '\u{2021}',
    '\u{2C6}', '\u{2030}', '\u{160}', '\u{2039}', '\u{152}', '\u{8D}', '\u{17D}', '\u{8F}',
    '\u{90}', '\u{2018}', '\u{2019}', '\u{201C}', '\u{201D}', '\u{2022}', '\u{2013}', '\u{2014}',
    '\u{2DC}', '\u{2122}', '\u{161}', '\u{203A}', '\u{153}', '\u{9D}', '\u{17E}', '\u{178}',
];

/// A name as text: UTF-8 where the bytes are valid UTF-8, else Windows-1252 (a superset of
/// Latin-1). Hand-written rather than with `encoding_rs`: one 32-entry table is all it takes.
pub fn decode(bytes: &[u8]) -> String {
    match std::str::from_utf8(bytes) {
        Ok(text) => text.to_string(),
        Err(_) => bytes
            .iter()
            .map(|&b| match b {
                0x80..=0x9F => CP1252_HIGH[(b - 0x80) as usize],
                _ => b as char,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuations_join_and_keep_their_first_line_number() {
        let text = b"v 1 2 \\\n 3\r\nf 1 2 3\rg a\n\n# c\nv 4\\";
        let got: Vec<(usize, Vec<u8>)> = lines(text)
            .map(|l| (l.number, l.text.into_owned()))
            .collect();
        assert_eq!(got[0], (1, b"v 1 2   3".to_vec()));
        assert_eq!(got[1], (3, b"f 1 2 3".to_vec()));
        assert_eq!(got[2], (4, b"g a".to_vec()));
        assert_eq!(got.last().unwrap(), &(7, b"v 4\\".to_vec()));
    }

    #[test]
    fn names_decode_as_utf8_or_windows_1252() {
        assert_eq!(decode("Façade".as_bytes()), "Façade");
        assert_eq!(decode(b"Fa\xE7ade \x80 \x93x\x94"), "Façade € “x”");
        assert_eq!(decode(b"Gr\xF6\xDFe"), "Größe");
    }

    #[test]
    fn numbers_name_the_bad_token() {
        assert_eq!(
            numbers::<3>(b"1 2.5 -3e1 7", 3).unwrap().0,
            [1.0, 2.5, -30.0]
        );
        assert_eq!(numbers::<3>(b"0.25 0.5", 2).unwrap(), ([0.25, 0.5, 0.0], 2));
        assert!(numbers::<3>(b"1 x 3", 3).unwrap_err().contains("\"x\""));
        assert!(numbers::<3>(b"1", 2).is_err());
    }
}
