//! `file:` URIs of FMI 2.0 (`fmuResourceLocation`): the importer makes them, the FMUs read
//! them.

use std::path::{Path, PathBuf};

/// A `file:` URI of an absolute path (every byte but the unreserved ones and `/`
/// percent-encoded): `file:///tmp/a%20b`.
pub fn file_uri(p: &Path) -> String {
    let mut s = String::from("file://");
    for b in p.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// The folder of a `file:` URI (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`), with
/// `%XX` escapes decoded.
pub fn uri_path(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| format!("fmuResourceLocation `{uri}` is not a file: URI"))?;
    let b = rest.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    let s =
        String::from_utf8(out).map_err(|_| format!("fmuResourceLocation `{uri}` is not UTF-8"))?;
    Ok(PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_becomes_a_file_uri_and_back() {
        let p = Path::new("/tmp/a b/résumé%");
        let u = file_uri(p);
        assert_eq!(u, "file:///tmp/a%20b/r%C3%A9sum%C3%A9%25");
        assert_eq!(uri_path(&u).unwrap(), p);
    }
}
