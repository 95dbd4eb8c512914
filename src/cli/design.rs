//! `mountsim design`: the arguments mapped to one study of the library
//! (a cell design here, a placement in [`super::placement`]; the steps both share are
//! [`crate::design::workflow`]'s), its files written and its report printed (the text is
//! [`crate::design::report`]'s).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use serde::Serialize;

use super::output::{check_distinct, print_json, OutputFile};
use super::progress::{shown, StageBars};
use crate::design::placement::is_placement_spec;
use crate::design::spec::MAX_SAMPLES;
use crate::design::{
    check_written_scene, evaluate_shard, path_from_scene, read_design_spec, read_whole_study,
    Shard, StudyProblem,
};
use crate::error::{Error, Result};
use crate::scene::SceneFile;

/// Arguments of `mountsim design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// The design spec.
    pub spec: PathBuf,
    /// Write the best design as a mount file here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the spec's scene with the best design as its mounts here (for a cell design it
    /// reads the mount file given by --out; a placement's scene holds its mounts inline).
    #[arg(long, value_name = "FILE")]
    pub scene_out: Option<PathBuf>,
    /// Plot the transmitted RMS against rpm for the baselines and the best design.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print one JSON object (every candidate, the baselines, the explanation).
    #[arg(long)]
    pub json: bool,
    /// Override the spec's number of start samples.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Evaluate only this shard of the start samples (I/N) and write it to --candidates-out.
    #[arg(long, value_name = "I/N", requires = "candidates_out")]
    pub shard: Option<String>,
    /// Where the evaluated starts go (with --shard, or to keep them).
    #[arg(long, value_name = "FILE")]
    pub candidates_out: Option<PathBuf>,
    /// Use these evaluated starts (a merged shard output) instead of evaluating them.
    #[arg(long, value_name = "FILE", conflicts_with = "shard")]
    pub candidates: Option<PathBuf>,
    /// Rows of the candidate table.
    #[arg(long, default_value_t = 10)]
    pub top: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mountsim design`: a cell design, or a placement when the spec has a `placement`
/// block.
pub fn run(args: &DesignArgs) -> Result<()> {
    // The free-text flag parsed before anything is read.
    let shard = args
        .shard
        .as_deref()
        .map(|s| Shard::parse(s).map_err(|e| Error::argument("--shard", e.to_string())))
        .transpose()?;
    if is_placement_spec(&args.spec)? {
        return super::placement::run(args, shard);
    }
    if args.scene_out.is_some() && args.out.is_none() {
        return Err(Error::argument(
            "--scene-out",
            "a cell design's scene reads the mount file written by --out: give --out too",
        ));
    }
    let mut problem = read_design_spec(&args.spec)?;
    apply_samples(args, &mut problem)?;
    let candidates_file = prepare(&args.candidates_out, args.force)?;
    let mount_file = prepare(&args.out, args.force)?;
    let scene_file = prepare(&args.scene_out, args.force)?;
    let plot_file = args
        .plot
        .as_ref()
        .map(|p| OutputFile::prepare_plot(p, args.force, "--plot"))
        .transpose()?;
    // The outputs of one study are files of their own.
    check_outputs(&[
        ("--candidates-out", &args.candidates_out),
        ("--out", &args.out),
        ("--scene-out", &args.scene_out),
        ("--plot", &args.plot),
    ])?;

    let started = Instant::now();
    let Some(study) = conclude(&problem, args, shard, candidates_file)? else {
        return Ok(());
    };
    if let Some(file) = mount_file {
        file.write_json(&study.best_mount)?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
        if let (Some(file), Some(target)) = (scene_file, &args.scene_out) {
            let scene = study.scene(&problem, &path_from_scene(&path, target))?;
            write_scene(file, &scene, target)?;
        }
    }
    if let Some(file) = plot_file {
        file.draw(|path| study.plot_curves(&problem, path))?;
    }
    print_report(args, started, &study, |out, wall_s| {
        study.write_text(&problem, args.top, wall_s, out)
    })
}

/// An output file of a flag, if given.
pub(super) fn prepare(path: &Option<PathBuf>, force: bool) -> Result<Option<OutputFile>> {
    path.as_ref()
        .map(|p| OutputFile::prepare(p, force))
        .transpose()
}

/// Refuses two output flags that name the same file.
pub(super) fn check_outputs(flags: &[(&str, &Option<PathBuf>)]) -> Result<()> {
    let given: Vec<(&str, &Path)> = flags
        .iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (*flag, p)))
        .collect();
    check_distinct(&given)
}

/// `--samples`, checked, set on the problem.
pub(super) fn apply_samples(args: &DesignArgs, problem: &mut impl StudyProblem) -> Result<()> {
    match args.samples {
        Some(n) if n == 0 || n > MAX_SAMPLES => Err(Error::argument(
            "--samples",
            format!("must lie in 1..={MAX_SAMPLES} (got {n})"),
        )),
        Some(n) => {
            problem.set_samples(n);
            Ok(())
        }
        None => Ok(()),
    }
}

/// The starts (evaluated, or the whole study read from `--candidates`), written to
/// `--candidates-out` if asked, and the study concluded from them; None for a shard, whose
/// file is all it makes.
pub(super) fn conclude<P: StudyProblem>(
    problem: &P,
    args: &DesignArgs,
    shard: Option<Shard>,
    candidates_file: Option<OutputFile>,
) -> Result<Option<P::Report>> {
    let bars = StageBars::new(shown(args.quiet || args.json));
    let candidates = match &args.candidates {
        Some(path) => read_whole_study(path, problem)?,
        None => evaluate_shard(problem, shard.unwrap_or(Shard::WHOLE), &bars)?,
    };
    if let Some(file) = candidates_file {
        file.write_json(&candidates)?;
        let path = file.commit()?;
        eprintln!(
            "wrote {} ({} starts, shard(s) {:?} of {})",
            path.display(),
            candidates.starts.len(),
            candidates.shards,
            candidates.shard_count
        );
    }
    if shard.is_some() {
        return Ok(None);
    }
    problem.conclude(&candidates, &bars).map(Some)
}

/// Writes a designed scene and checks that it loads before it takes `target`'s place.
pub(super) fn write_scene(file: OutputFile, scene: &SceneFile, target: &Path) -> Result<()> {
    file.write_json(scene)?;
    check_written_scene(file.partial_path(), target)?;
    file.commit_and_say()
}

/// Prints the report: its JSON with `--json`, else its text with the wall time since
/// `started`.
pub(super) fn print_report(
    args: &DesignArgs,
    started: Instant,
    report: &impl Serialize,
    text: impl FnOnce(&mut dyn Write, f64) -> std::io::Result<()>,
) -> Result<()> {
    if args.json {
        return print_json(report);
    }
    let wall_s = started.elapsed().as_secs_f64();
    text(&mut std::io::stdout().lock(), wall_s).map_err(Error::Stdout)
}
