//! The command line's output: standard output that reports a closed pipe as an error,
//! JSON, and the files a command writes, each whole or not at all ([`OutputFile`], and a
//! run's recordings in [`RunPaths`]/[`RunFiles`]).

mod file;
mod recordings;

use std::path::{Path, PathBuf};

pub use file::OutputFile;
pub use recordings::RunPaths;

/// `println!` that returns [`Error::Stdout`] instead of panicking when standard output
/// cannot be written (a closed pipe, as in `mountsim bands ... | head`, or a full disk).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::error::Error::Stdout)?
    }};
}

use crate::error::{Error, Result};

/// Prints `value` as pretty JSON on standard output (the `--json` of every command).
pub fn print_json(value: &impl serde::Serialize) -> Result<()> {
    // Serialising the reports cannot fail (non-finite numbers become null); should it, the
    // output is what is at fault.
    let text =
        serde_json::to_string_pretty(value).map_err(|e| Error::Stdout(std::io::Error::other(e)))?;
    outln!("{text}");
    Ok(())
}

/// Prints a report's text (its lines end in newlines) on standard output.
pub fn print_text(text: impl std::fmt::Display) -> Result<()> {
    use std::io::Write as _;
    write!(std::io::stdout().lock(), "{text}").map_err(Error::Stdout)
}

/// An I/O error's text: the OS's message once (`No space left on device (os error 28)`).
pub fn os_reason(e: &std::io::Error) -> String {
    e.to_string()
}

/// Refuses two outputs of one command that name the same file (for example `--mcap x`
/// and `--rerun save=x`): they would overwrite each other.
pub fn check_distinct(outputs: &[(&str, &Path)]) -> Result<()> {
    let key = |p: &Path| -> PathBuf {
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let parent = parent.canonicalize().unwrap_or(parent);
        match p.file_name() {
            Some(name) => parent.join(name),
            None => parent,
        }
    };
    for (i, (flag_a, a)) in outputs.iter().enumerate() {
        for (flag_b, b) in &outputs[..i] {
            if key(a) == key(b) {
                return Err(Error::argument(
                    *flag_a,
                    format!(
                        "{} is also the file of {flag_b}; give each output its own file",
                        a.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}
