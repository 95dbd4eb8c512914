//! Output files written whole or not at all.
//!
//! The content goes to a temporary file beside the target, with a name of its own
//! (`.NAME.partial-XXXXXX.EXT`, unique per process and call), which is synced to the disk
//! and renamed over the target only when complete. So:
//! - a failed write (a full disk, an I/O error) never replaces the target: the temporary
//!   file is removed and the error names the target and the OS error once;
//! - two processes writing the same target each write their own temporary file, and the
//!   target ends up as one of the two complete files, never an interleaving;
//! - a signal that aborts the process removes the temporary files it registered
//!   ([`crate::cli::signals`]).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::os_reason;
use crate::error::{Error, Result};

/// An output file being prepared: checked before any work (the folder exists and is
/// writable, the target is not a folder and does not exist unless `force`), written to a
/// temporary sibling, and moved into place by [`OutputFile::commit`]. Dropped without a
/// commit, it removes the temporary file.
#[derive(Debug)]
pub struct OutputFile {
    target: PathBuf,
    /// The temporary file; removed when dropped unless persisted.
    partial: Option<tempfile::TempPath>,
    force: bool,
}

impl OutputFile {
    /// Checks that `target` can be written and creates its temporary sibling, which keeps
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
            .to_string_lossy()
            .into_owned();
        let (stem, suffix) = match target.extension() {
            Some(ext) => {
                let ext = ext.to_string_lossy();
                (
                    name.trim_end_matches(&format!(".{ext}")).to_string(),
                    format!(".{ext}"),
                )
            }
            None => (name.clone(), String::new()),
        };
        // Creating the file probes that the folder is writable before the work starts.
        let prefix = format!(".{stem}.partial-");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(&suffix);
        // A temporary file is private (0600) by default; the output is an ordinary file,
        // created as `File::create` would (0666 less the umask).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let partial = builder
            .tempfile_in(&parent)
            .map_err(|e| write_error(os_reason(&e)))?
            .into_temp_path();
        crate::cli::signals::register_partial(&partial);
        Ok(OutputFile {
            target: target.to_path_buf(),
            partial: Some(partial),
            force,
        })
    }

    /// [`OutputFile::prepare`] for a plot given with `flag`: also checks, before any work,
    /// that the extension is one the plots are drawn in (`.svg`, `.png`) and that a font
    /// is found, so that a study does not run to the end to fail on its figure.
    pub fn prepare_plot(target: &Path, force: bool, flag: &str) -> Result<Self> {
        let ext = target
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if ext != "svg" && ext != "png" {
            return Err(Error::argument(
                flag,
                format!(
                    "the plot's extension must be .svg or .png (got \"{}\")",
                    target.display()
                ),
            ));
        }
        crate::plot::ensure_font().map_err(|reason| Error::argument(flag, reason.to_string()))?;
        Self::prepare(target, force)
    }

    /// The temporary path to write to.
    pub fn partial_path(&self) -> &Path {
        match &self.partial {
            Some(p) => p,
            // Only `commit` takes it, and it consumes `self`.
            None => &self.target,
        }
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// An error about writing this file, naming the target (not the temporary file).
    pub fn error(&self, reason: impl std::fmt::Display) -> Error {
        Error::Write {
            path: self.target.clone(),
            reason: reason.to_string(),
        }
    }

    /// Writes `bytes` as the whole content of the temporary file.
    pub fn write_all(&self, bytes: &[u8]) -> Result<()> {
        let mut file = std::fs::File::create(self.partial_path()).map_err(|e| self.io_error(&e))?;
        file.write_all(bytes).map_err(|e| self.io_error(&e))?;
        file.flush().map_err(|e| self.io_error(&e))
    }

    /// Writes `value` as pretty JSON with a final newline.
    pub fn write_json(&self, value: &impl serde::Serialize) -> Result<()> {
        let text = serde_json::to_string_pretty(value).map_err(|e| self.error(e))?;
        self.write_all((text + "\n").as_bytes())
    }

    /// Syncs the finished temporary file to the disk (which reports a full disk that
    /// delayed allocation hid until now) and moves it into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        let Some(partial) = self.partial.take() else {
            return Err(self.error("committed twice"));
        };
        let synced = std::fs::OpenOptions::new()
            .write(true)
            .open(&partial)
            .and_then(|f| f.sync_all());
        if let Err(e) = synced {
            crate::cli::signals::unregister_partial(&partial);
            // `partial` is dropped here, which removes it.
            return Err(self.io_error(&e));
        }
        let partial_path = partial.to_path_buf();
        let persisted = if self.force {
            partial.persist(&self.target)
        } else {
            // Another process may have created the target since `prepare`.
            partial.persist_noclobber(&self.target)
        };
        match persisted {
            Ok(()) => {
                // Unregistered only now: an abort before the rename removes the file.
                crate::cli::signals::unregister_partial(&partial_path);
                Ok(self.target.clone())
            }
            Err(e) => {
                crate::cli::signals::unregister_partial(&e.path);
                let reason = if e.error.kind() == std::io::ErrorKind::AlreadyExists {
                    "the file was created by someone else while this one was being written (use --force to replace it)".to_string()
                } else {
                    os_reason(&e.error)
                };
                // Dropping `e.path` removes the temporary file.
                drop(e.path);
                Err(self.error(reason))
            }
        }
    }

    /// Draws a figure into the temporary file with `draw`, commits it and says so on
    /// standard error (`wrote PATH`).
    pub fn draw(self, draw: impl FnOnce(&Path) -> crate::plot::PlotResult) -> Result<()> {
        draw(self.partial_path()).map_err(|reason| self.error(reason))?;
        self.commit_and_say()
    }

    /// Writes `text` as the whole file, commits it and says so on standard error.
    pub fn write_text(self, text: &str) -> Result<()> {
        self.write_all(text.as_bytes())?;
        self.commit_and_say()
    }

    /// [`OutputFile::commit`], then `wrote PATH` on standard error.
    pub fn commit_and_say(self) -> Result<()> {
        let path = self.commit()?;
        eprintln!("wrote {}", path.display());
        Ok(())
    }

    fn io_error(&self, e: &std::io::Error) -> Error {
        self.error(os_reason(e))
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if let Some(partial) = self.partial.take() {
            crate::cli::signals::unregister_partial(&partial);
            // Dropping the TempPath removes the file; an error here (already gone) leaves
            // nothing behind either.
            drop(partial);
        }
    }
}
