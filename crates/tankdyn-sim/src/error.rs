//! The one error type of the application layer. It classifies itself
//! ([`SimError::is_bad_input`], [`SimError::kind`]): front ends (the CLI's exit codes, the
//! Python exceptions, the FMU's `fmi2Error`) map kinds, never strings.

use tankdyn_spec::{Document, Problem, SpecError};

/// What kind of failure an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The user's files, overrides or arguments are malformed or unphysical (exit code 2).
    Input,
    /// The run started and failed: divergence, a thrown track, a failed settle (exit code 1).
    Run,
    /// Reading or writing a file failed (exit code 1).
    Io,
    /// A stop request (Ctrl-C, SIGTERM, a caller's flag) ended the run (exit code 130).
    Interrupted,
}

/// Bad input: every problem with its origin (`file:line` or `--set …`), key and rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    pub problems: Vec<Problem>,
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lines: Vec<String> = self.problems.iter().map(|p| p.to_string()).collect();
        f.write_str(&lines.join("\n"))
    }
}

/// A run that started and failed, with what is known of where and when.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFailure {
    pub message: String,
    /// Simulated time of the failure [s], when known.
    pub time: Option<f64>,
    /// The body, joint or element that failed, when known.
    pub element: Option<String>,
    /// The quantity that went bad (position, velocity, …), when known.
    pub quantity: Option<String>,
}

/// Errors of the application layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    #[error("{0}")]
    Input(InputError),
    #[error("{}", .0.message)]
    Run(RunFailure),
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("interrupted at t = {time} s")]
    Interrupted { time: f64 },
}

pub type Result<T, E = SimError> = std::result::Result<T, E>;

impl SimError {
    pub fn kind(&self) -> ErrorKind {
        match self {
            SimError::Input(_) => ErrorKind::Input,
            SimError::Run(_) => ErrorKind::Run,
            SimError::Io { .. } => ErrorKind::Io,
            SimError::Interrupted { .. } => ErrorKind::Interrupted,
        }
    }

    pub fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::Input
    }

    /// Bad input with a message that carries its own location (a command-line flag, a file
    /// that cannot be read).
    pub fn input(msg: impl Into<String>) -> Self {
        SimError::Input(InputError {
            problems: vec![Problem {
                origin: String::new(),
                key: String::new(),
                rule: msg.into(),
            }],
        })
    }

    /// A description file that cannot be read, located at the file (and the line of the first
    /// byte that is not UTF-8): the message is [`tankdyn_spec::ReadError::describe`]'s, with
    /// `; hint` after it when given.
    pub fn unreadable(e: &tankdyn_spec::ReadError, what: &str, hint: Option<&str>) -> Self {
        let mut p = Problem::from(e.clone());
        if e.line.is_none() {
            let text = e.describe(what);
            let rule = text.strip_prefix(&format!("{}: ", e.file)).unwrap_or(&text);
            p.rule = match hint {
                Some(h) => format!("{rule}; {h}"),
                None => rule.to_string(),
            };
        }
        SimError::Input(InputError { problems: vec![p] })
    }

    /// Bad input at key `key` of `doc`, located by the document's origin map.
    pub fn at(doc: &Document, key: &str, rule: impl std::fmt::Display) -> Self {
        SimError::Input(InputError {
            problems: vec![doc.problem(key, rule.to_string())],
        })
    }

    /// A failed run with only a message.
    pub fn run(msg: impl Into<String>) -> Self {
        SimError::Run(RunFailure {
            message: msg.into(),
            time: None,
            element: None,
            quantity: None,
        })
    }

    pub fn io(what: impl Into<String>, source: std::io::Error) -> Self {
        SimError::Io {
            what: what.into(),
            source,
        }
    }

    /// The same error with `context: ` before its message (kind kept).
    pub fn context(self, context: impl std::fmt::Display) -> Self {
        match self {
            SimError::Run(mut f) => {
                f.message = format!("{context}: {}", f.message);
                SimError::Run(f)
            }
            SimError::Io { what, source } => SimError::Io {
                what: format!("{context}: {what}"),
                source,
            },
            other => other,
        }
    }
}

impl From<SpecError> for SimError {
    fn from(e: SpecError) -> Self {
        SimError::Input(InputError {
            problems: e.problems,
        })
    }
}

impl From<tankdyn_mbd::MbdError> for SimError {
    fn from(e: tankdyn_mbd::MbdError) -> Self {
        if e.is_bad_input() {
            return SimError::input(e.to_string());
        }
        let (time, element, quantity) = match &e {
            tankdyn_mbd::MbdError::Diverged(d) => (
                Some(d.time),
                Some(d.element.clone()),
                Some(d.quantity.clone()),
            ),
            _ => (None, None, None),
        };
        SimError::Run(RunFailure {
            message: e.to_string(),
            time,
            element,
            quantity,
        })
    }
}

impl From<tankdyn_ride::RideError> for SimError {
    fn from(e: tankdyn_ride::RideError) -> Self {
        SimError::run(e.to_string())
    }
}

impl From<std::io::Error> for SimError {
    fn from(e: std::io::Error) -> Self {
        SimError::io("I/O", e)
    }
}

impl From<serde_json::Error> for SimError {
    fn from(e: serde_json::Error) -> Self {
        SimError::io("JSON", e.into())
    }
}
