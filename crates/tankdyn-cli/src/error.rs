//! Exit codes: 0 success, 1 the run failed (divergence, I/O during the run), 2 bad input
//! (malformed or unphysical file, unknown option value, missing column, ...).
//!
//! Commands return `anyhow::Result`. The exit code comes from the kind of error, never its
//! text: the library's [`tankdyn_sim::SimError`] says its kind (input → 2, interrupted →
//! 130, run or I/O → 1); the CLI's own usage errors are [`InputError`] (2).

use std::fmt;

/// Bad input from the user: the message names the file, line, key or column and the rule.
#[derive(Debug)]
pub struct InputError(pub String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Shorthand: an `anyhow::Error` that exits with code 2.
pub fn input(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// The process exit code for an error.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    use tankdyn_sim::{ErrorKind, SimError};
    for e in err.chain() {
        if e.downcast_ref::<InputError>().is_some() {
            return 2;
        }
        if let Some(s) = e.downcast_ref::<SimError>() {
            return match s.kind() {
                ErrorKind::Input => 2,
                ErrorKind::Interrupted => 130,
                ErrorKind::Run | ErrorKind::Io => 1,
            };
        }
    }
    1
}
