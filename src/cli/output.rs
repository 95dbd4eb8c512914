//! Output files written whole or not at all: the content goes to a temporary file beside
//! the target, which is renamed over it only when complete.

use std::path::{Path, PathBuf};

/// `println!` that returns [`Error::Stdout`] instead of panicking when standard output
/// cannot be written (a closed pipe, as in `mountsim bands ... | head`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::error::Error::Stdout)?
    }};
}
pub(crate) use outln;

use crate::error::{Error, Result};

/// An output file being prepared: checked before any work (the folder exists, the file does
/// not unless `force`), written to a temporary sibling, and moved into place by
/// [`OutputFile::commit`]. Dropped without a commit, it removes the temporary file.
#[derive(Debug)]
pub struct OutputFile {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl OutputFile {
    /// Checks that `target` can be written and prepares its temporary sibling, which keeps
    /// the target's extension (plot backends choose their format by it).
    pub fn prepare(target: &Path, force: bool) -> Result<Self> {
        let write_error = |reason: String| Error::Write {
            path: target.to_path_buf(),
            reason,
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !parent.is_dir() {
            return Err(write_error(format!(
                "the folder {} does not exist",
                parent.display()
            )));
        }
        if target.is_dir() {
            return Err(write_error("it is a folder".into()));
        }
        if target.exists() && !force {
            return Err(write_error(
                "the file exists (use --force to replace it)".into(),
            ));
        }
        let name = target
            .file_name()
            .ok_or_else(|| write_error("not a file name".into()))?
            .to_string_lossy();
        let partial_name = match target.extension() {
            Some(ext) => format!(
                ".{}.partial.{}",
                name.trim_end_matches(&format!(".{}", ext.to_string_lossy())),
                ext.to_string_lossy()
            ),
            None => format!(".{name}.partial"),
        };
        let partial = parent.join(partial_name);
        // Probe that the folder is writable before the work starts.
        std::fs::write(&partial, b"").map_err(|e| write_error(e.to_string()))?;
        Ok(OutputFile {
            target: target.to_path_buf(),
            partial,
            committed: false,
        })
    }

    /// The temporary path to write to.
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves the finished temporary file into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        std::fs::rename(&self.partial, &self.target).map_err(|e| Error::Write {
            path: self.target.clone(),
            reason: e.to_string(),
        })?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
