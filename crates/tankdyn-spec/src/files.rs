//! Description files on disk: reading them safely and resolving includes between them.
//!
//! Only regular files of bounded size are read (a device such as `/dev/zero`, a pipe or a
//! directory is refused before it is opened, so nothing blocks or grows without end), the
//! text must be UTF-8 (the line and column of the first bad byte are named), and two names of
//! the same file (`sub/../v.toml`, a symbolic link) are one file for the include-cycle check.

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::{Problem, Resolver};

/// Largest description file read [bytes]: the T-72's main file is 9 KB; a file above 4 MiB is
/// not a description written by hand.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// Largest data file read (a measured profile, a speed or drive table) [bytes]: the table
/// reader's limit (a measured profile at the terrain's limit of 2·10⁷ nodes is about 0.5 GB
/// of CSV).
pub const MAX_DATA_BYTES: u64 = tankdyn_core::table::DEFAULT_MAX_BYTES;

/// Why a file could not be read: the file (and the line, for text that is not UTF-8) and the
/// reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadError {
    pub file: String,
    pub line: Option<usize>,
    pub reason: String,
}

impl ReadError {
    /// The message for a file named on the command line: `v.toml: cannot read the vehicle file
    /// (No such file or directory (os error 2))`, or the file, line and reason for text that is
    /// not UTF-8.
    pub fn describe(&self, what: &str) -> String {
        match self.line {
            Some(_) => self.to_string(),
            None => format!(
                "{}: cannot read the {what} file ({})",
                self.file,
                self.reason
                    .strip_prefix("cannot read it: ")
                    .unwrap_or(&self.reason)
            ),
        }
    }
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.reason),
            None => write!(f, "{}: {}", self.file, self.reason),
        }
    }
}

impl From<ReadError> for Problem {
    fn from(e: ReadError) -> Self {
        Problem {
            origin: match e.line {
                Some(l) => format!("{}:{l}", e.file),
                None => e.file,
            },
            key: String::new(),
            rule: e.reason,
        }
    }
}

/// The text of a description file (or a data file named by one): a regular file of at most
/// `max_bytes` ([`MAX_FILE_BYTES`], [`MAX_DATA_BYTES`]), in UTF-8.
pub fn read_text_file(path: &Path, max_bytes: u64) -> Result<String, ReadError> {
    let err = |line: Option<usize>, reason: String| ReadError {
        file: path.display().to_string(),
        line,
        reason,
    };
    let len = check_regular_file(path, max_bytes)?;
    let too_big = |n: u64| err(None, too_big_reason(n, max_bytes));
    let file = std::fs::File::open(path).map_err(|e| err(None, format!("cannot read it: {e}")))?;
    let mut bytes = Vec::with_capacity(len as usize);
    // The file may grow between the check and the read: never read past the limit.
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(None, format!("cannot read it: {e}")))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    text_from_bytes(bytes).map_err(|(line, reason)| err(Some(line), reason))
}

/// Checks, before anything opens it, that `path` is a regular file of at most `max_bytes`
/// (a pipe would block on open, a device would never end); its length [bytes].
pub fn check_regular_file(path: &Path, max_bytes: u64) -> Result<u64, ReadError> {
    let err = |reason: String| ReadError {
        file: path.display().to_string(),
        line: None,
        reason,
    };
    // `metadata` follows links and opens nothing.
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read it: {e}")))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "a device, pipe or socket"
        };
        return Err(err(format!("is {kind}, not a regular file")));
    }
    if meta.len() > max_bytes {
        return Err(err(too_big_reason(meta.len(), max_bytes)));
    }
    Ok(meta.len())
}

fn too_big_reason(n: u64, max_bytes: u64) -> String {
    format!(
        "is {n} bytes, more than the {} MiB a file of its kind may have",
        max_bytes >> 20
    )
}

/// UTF-8 text from bytes, or the line of the first byte that is not UTF-8 and the reason.
pub fn text_from_bytes(bytes: Vec<u8>) -> Result<String, (usize, String)> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let b = e.as_bytes();
        let line = b[..at].iter().filter(|&&c| c == b'\n').count() + 1;
        let column = at
            - b[..at]
                .iter()
                .rposition(|&c| c == b'\n')
                .map_or(0, |i| i + 1)
            + 1;
        (
            line,
            format!(
                "byte 0x{:02x} at column {column} is not UTF-8 text (description files are UTF-8)",
                b[at]
            ),
        )
    })
}

/// Includes and vehicle files on disk, relative to the file that names them. (`builtin:`
/// names and names inside built-in files are resolved by the loader itself.)
pub struct FsResolver;

impl FsResolver {
    /// Path of `name` as seen from the file `from` (a built-in file is seen from the working
    /// directory).
    pub fn path(from: &str, name: &str) -> PathBuf {
        let p = Path::new(name);
        if p.is_absolute() || from.starts_with("builtin:") {
            return p.to_path_buf();
        }
        match Path::new(from).parent() {
            Some(b) if !b.as_os_str().is_empty() => b.join(p),
            _ => p.to_path_buf(),
        }
    }
}

impl Resolver for FsResolver {
    fn read(&self, from: &str, name: &str) -> Result<(String, String), String> {
        let path = Self::path(from, name);
        let text = read_text_file(&path, MAX_FILE_BYTES).map_err(|e| e.to_string())?;
        Ok((path.display().to_string(), text))
    }

    /// The canonical path (links and `..` resolved), else the name normalised.
    fn identity(&self, found: &str) -> String {
        std::fs::canonicalize(found)
            .map(|p| p.display().to_string())
            .unwrap_or_else(|_| crate::source::normalise_path(found))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_bad_byte_is_located() {
        let (line, why) = text_from_bytes(b"a = 1\nb = \"x\xffy\"\n".to_vec()).unwrap_err();
        assert_eq!(line, 2);
        assert!(why.contains("0xff at column 7"), "{why}");
        assert_eq!(text_from_bytes(b"ok".to_vec()).unwrap(), "ok");
    }

    #[test]
    fn paths_are_relative_to_the_including_file() {
        assert_eq!(
            FsResolver::path("d/v.toml", "s.toml"),
            PathBuf::from("d/s.toml")
        );
        assert_eq!(
            FsResolver::path("v.toml", "s.toml"),
            PathBuf::from("s.toml")
        );
        assert_eq!(
            FsResolver::path("d/v.toml", "/a/s.toml"),
            PathBuf::from("/a/s.toml")
        );
        assert_eq!(
            FsResolver::path("builtin:t72.toml", "s.toml"),
            PathBuf::from("s.toml")
        );
    }
}
