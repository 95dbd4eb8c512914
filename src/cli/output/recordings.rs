//! The files of `mountsim run`: every recording's and the time histories', prepared before
//! any work, then each kept when its recording was written whole and removed otherwise.

use std::path::{Path, PathBuf};

use super::{check_distinct, OutputFile};
use crate::cli::args::RerunTarget;
use crate::error::{Error, Result};
use crate::export::uff::UffError;
use crate::metrics::{MetricsRecorder, RunSummary};
use crate::study::run::{FileTarget, Recordings, RerunSink, RunReport};

/// The files a run was asked to write, as given (`None`: not asked for).
#[derive(Debug, Clone, Copy, Default)]
pub struct RunPaths<'a> {
    /// `--mcap`.
    pub mcap: Option<&'a Path>,
    /// `--rerun save=FILE`.
    pub rrd: Option<&'a Path>,
    /// `--csv`.
    pub csv: Option<&'a Path>,
    /// `--parquet`.
    pub parquet: Option<&'a Path>,
    /// `--wav`.
    pub wav: Option<&'a Path>,
    /// `--uff`.
    pub uff: Option<&'a Path>,
}

impl RunPaths<'_> {
    /// Refuses two outputs that name one file.
    pub fn check_distinct(&self) -> Result<()> {
        let named: Vec<(&str, &Path)> = [
            ("--mcap", self.mcap),
            ("--rerun save=", self.rrd),
            ("--csv", self.csv),
            ("--parquet", self.parquet),
            ("--wav", self.wav),
            ("--uff", self.uff),
        ]
        .into_iter()
        .filter_map(|(flag, p)| p.map(|p| (flag, p)))
        .collect();
        check_distinct(&named)
    }

    /// The recordings asked for, each under its own name (only which ones are asked for
    /// counts in [`crate::study::RunCost::estimate`]; the files are not prepared yet).
    pub fn planned(&self, wav_mount: Option<usize>, node_displacements: bool) -> Recordings {
        let planned = |p: Option<&Path>| {
            p.map(|p| FileTarget {
                write_path: p.to_path_buf(),
                name: p.to_path_buf(),
            })
        };
        Recordings {
            mcap: planned(self.mcap),
            rerun: planned(self.rrd).map(RerunSink::Save),
            csv: planned(self.csv),
            parquet: planned(self.parquet),
            wav: planned(self.wav).zip(wav_mount),
            node_displacements,
            ..Recordings::default()
        }
    }

    /// Prepares each file (each checked before any work).
    pub fn prepare(&self, force: bool) -> Result<RunFiles> {
        let prepare = |p: Option<&Path>| p.map(|p| OutputFile::prepare(p, force)).transpose();
        Ok(RunFiles {
            mcap: prepare(self.mcap)?,
            rrd: prepare(self.rrd)?,
            csv: prepare(self.csv)?,
            parquet: prepare(self.parquet)?,
            wav: prepare(self.wav)?,
            uff: prepare(self.uff)?,
        })
    }
}

/// The output files of a run, prepared: each recording writes its temporary file.
#[derive(Debug)]
pub struct RunFiles {
    rrd: Option<OutputFile>,
    mcap: Option<OutputFile>,
    csv: Option<OutputFile>,
    parquet: Option<OutputFile>,
    wav: Option<OutputFile>,
    uff: Option<OutputFile>,
}

impl RunFiles {
    /// The recordings that write these files: `planned`'s, each into its temporary file
    /// under its final name, with the Rerun stream of `rerun` and the time histories kept
    /// for `--uff`.
    pub fn recordings(&self, planned: Recordings, rerun: Option<RerunTarget>) -> Recordings {
        let target = |f: &Option<OutputFile>| {
            f.as_ref().map(|f| FileTarget {
                write_path: f.partial_path().to_path_buf(),
                name: f.target().to_path_buf(),
            })
        };
        Recordings {
            mcap: target(&self.mcap),
            rerun: match rerun {
                Some(RerunTarget::Spawn) => Some(RerunSink::Spawn),
                Some(RerunTarget::Connect(addr)) => Some(RerunSink::Connect(addr)),
                Some(RerunTarget::Save(_)) => target(&self.rrd).map(RerunSink::Save),
                None => None,
            },
            csv: target(&self.csv),
            parquet: target(&self.parquet),
            wav: target(&self.wav).zip(planned.wav.map(|(_, i)| i)),
            time_histories: self.uff.is_some(),
            ..planned
        }
    }

    /// Keeps each recording of `report` that was written whole (moving it into place,
    /// `wrote PATH` unless `quiet`), also when the run failed or was interrupted (it then
    /// says so inside); one that was not is removed, and an existing target stays as it
    /// was. The time histories (`uff_text` of them) are written only for a run that
    /// completed. The run's own error comes first; then the first write that failed.
    pub fn keep(
        self,
        report: RunReport,
        quiet: bool,
        uff_text: impl FnOnce(&MetricsRecorder) -> std::result::Result<String, UffError>,
    ) -> Result<RunSummary> {
        let ended = match &report.outcome {
            Ok(_) => String::new(),
            Err(Error::Interrupted { time_s }) => {
                format!(" (interrupted at t = {time_s:.6} s; the recording says so)")
            }
            Err(e) => format!(" (the run stopped: {e}; the recording says so)"),
        };
        for w in &report.rerun_warnings {
            eprintln!("warning: {w}");
        }
        if let (Some(g), false) = (&report.wav_gain, quiet) {
            eprintln!(
                "wav: {} frames at {} Hz, full scale {:.6e} m/s^2",
                g.frames, g.rate_hz, g.full_scale_m_s2
            );
        }
        let say = |path: PathBuf, ended: &str| {
            if !quiet {
                eprintln!("wrote {}{ended}", path.display());
            }
        };
        let mut write_errors: Vec<Error> = Vec::new();
        let done = report.completed;
        for (file, complete) in [
            (self.rrd, done.rerun),
            (self.mcap, done.mcap),
            (self.csv, done.csv),
            (self.parquet, done.parquet),
            (self.wav, done.wav),
        ] {
            let Some(file) = file else { continue };
            if complete {
                match file.commit() {
                    Ok(path) => say(path, &ended),
                    Err(e) => write_errors.push(e),
                }
                continue;
            }
            let kept = if file.target().exists() {
                "the existing file is unchanged"
            } else {
                "no file was left"
            };
            eprintln!(
                "{}: not written whole, so not kept; {kept}",
                file.target().display()
            );
            if report.outcome.is_ok() {
                write_errors.push(file.error("the recording could not be completed"));
            }
        }
        if let (Some(file), Some(h)) = (self.uff, &report.time_histories) {
            if report.outcome.is_ok() {
                let written = uff_text(h)
                    .map_err(|e| file.error(e))
                    .and_then(|text| file.write_all(text.as_bytes()))
                    .and_then(|()| file.commit());
                match written {
                    Ok(path) => say(path, ""),
                    Err(e) => write_errors.push(e),
                }
            } else {
                eprintln!(
                    "{}: the run did not complete, so no time histories were written",
                    file.target().display()
                );
            }
        }
        let summary = report.outcome?;
        match write_errors.into_iter().next() {
            Some(e) => Err(e),
            None => Ok(summary),
        }
    }
}
