//! The library's error type: every variant names the file (where there is one), the field
//! and the reason.

use std::path::PathBuf;

/// An error of mountsim's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not well-formed JSON.
    #[error("{}:{line}:{column}: malformed JSON: {reason}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser found.
        reason: String,
    },
    /// A field of a file is missing, unknown, of the wrong type or out of range.
    #[error("{}: {field}: {reason}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field's path inside the file, such as `mounts[2].segments[0].length_m`.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// An output cannot be written.
    #[error("{}: cannot write: {reason}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Standard output could not be written (for example, the reader of a pipe has gone).
    #[error("cannot write to standard output: {0}")]
    Stdout(#[source] std::io::Error),
    /// A command-line argument is invalid.
    #[error("{argument}: {reason}")]
    Argument {
        /// The argument, such as `--f-max`.
        argument: String,
        /// Why it is rejected.
        reason: String,
    },
    /// The run was interrupted (SIGINT).
    #[error("interrupted at t = {time_s:.6} s")]
    Interrupted {
        /// Simulated time, s.
        time_s: f64,
    },
    /// A simulation went numerically unstable or beyond a physical bound.
    #[error("unstable at t = {time_s:.6} s: {body}: {quantity}")]
    Unstable {
        /// Simulated time of the failure, s.
        time_s: f64,
        /// The body or chain node.
        body: String,
        /// The quantity and its value.
        quantity: String,
    },
}

impl Error {
    /// The error of a file read for another file's field (a mount file named by a scene, a
    /// scene named by a comparison): the error keeps naming the file it is about and gains
    /// `; read as FIELD of CONTAINER` at the end of its reason.
    pub fn read_as(self, field: &str, container: &std::path::Path) -> Error {
        let context = format!("; read as {field} of {}", container.display());
        match self {
            Error::Field {
                path,
                field,
                reason,
            } => Error::Field {
                path,
                field,
                reason: format!("{reason}{context}"),
            },
            Error::Syntax {
                path,
                line,
                column,
                reason,
            } => Error::Syntax {
                path,
                line,
                column,
                reason: format!("{reason}{context}"),
            },
            // A file that cannot be read at all is the container's field's fault.
            Error::Read { path, source } => Error::Field {
                path: container.to_path_buf(),
                field: field.to_string(),
                reason: format!("cannot read {}: {source}", path.display()),
            },
            other => other,
        }
    }

    /// A field error in `path`.
    pub fn field(
        path: impl Into<PathBuf>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Field {
            path: path.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// An invalid command-line argument.
    pub fn argument(argument: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Argument {
            argument: argument.into(),
            reason: reason.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
