//! `mountsim design` and `mountsim merge`: the arguments, the outputs and the report of a
//! [`Study`]; the workflow itself is the library's.

use std::path::{Path, PathBuf};

use clap::Args;

use super::output::{outln, print_json, OutputFile};
use super::progress::{self, StageBars};
use crate::design::placement::is_placement_spec;
use crate::design::{
    evaluate_starts, merge, read_candidates, read_design_spec, Candidates, DesignProblem,
    Evaluation, MergeError, Objective, Shard, Study,
};
use crate::error::{Error, Result};
use crate::plot::{self, FrfSeries};
use crate::scene::read_json;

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

/// Arguments of `mountsim merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard outputs (`design --shard I/N --candidates-out FILE`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The merged file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Replace the output if it exists.
    #[arg(long)]
    pub force: bool,
}

fn objective_cell(problem: &DesignProblem, v: Option<f64>) -> String {
    match (v, &problem.objective) {
        (None, _) => "-".into(),
        (Some(v), Objective::TransmittedRms { .. }) => format!("{v:.5e}"),
        (Some(v), Objective::StopBandCoverage { .. }) => format!("{:.1} %", 100.0 * (1.0 - v)),
    }
}

fn print_table(problem: &DesignProblem, rows: &[&Evaluation]) -> Result<()> {
    outln!(
        "{:<26} {:<54} {:>9} {:>7} {:>7} {:>7} {:>8} {:>12}  status",
        "origin",
        "design",
        "k (N/m)",
        "m (kg)",
        "L (mm)",
        "strain",
        "surge Hz",
        "objective"
    );
    for e in rows {
        let p = e.properties.as_ref();
        let status = if let Some(err) = &e.error {
            format!("error: {err}")
        } else if e.violations.is_empty() {
            "feasible".to_string()
        } else {
            let names: Vec<&str> = e
                .violations
                .iter()
                .map(|v| v.constraint.trim_start_matches("constraints."))
                .collect();
            format!("breaks {}", names.join(", "))
        };
        outln!(
            "{:<26} {:<54} {:>9} {:>7} {:>7} {:>7} {:>8} {:>12}  {status}",
            e.origin,
            e.design.summary(),
            p.map_or("-".into(), |p| format!("{:.0}", p.static_stiffness_n_m)),
            p.map_or("-".into(), |p| format!("{:.3}", p.mass_kg)),
            p.map_or("-".into(), |p| format!("{:.1}", p.length_m * 1e3)),
            p.map_or("-".into(), |p| format!(
                "{:.1}%",
                100.0 * p.max_static_strain
            )),
            p.and_then(|p| p.first_surge_hz)
                .map_or("-".into(), |f| format!("{f:.0}")),
            objective_cell(problem, e.objective)
        );
    }
    Ok(())
}

/// The path of `target` as a scene at `scene` would name it: relative to the scene's
/// folder when it lies below it, else absolute.
pub(super) fn relative_to_scene(target: &Path, scene: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (target, folder) = (abs(target), abs(scene.parent().unwrap_or(Path::new("."))));
    match target.strip_prefix(&folder) {
        Ok(rel) => rel.display().to_string(),
        Err(_) => target.display().to_string(),
    }
}

/// `--samples`, checked.
pub(super) fn samples_arg(args: &DesignArgs) -> Result<Option<usize>> {
    match args.samples {
        Some(n) if n == 0 || n > crate::design::spec::MAX_SAMPLES => Err(Error::argument(
            "--samples",
            format!(
                "must lie in 1..={} (got {n})",
                crate::design::spec::MAX_SAMPLES
            ),
        )),
        other => Ok(other),
    }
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
    if let Some(n) = samples_arg(args)? {
        problem.search.samples = n;
        problem.spec.search.samples = n;
    }
    let prepare = |p: &Option<PathBuf>| {
        p.as_ref()
            .map(|p| OutputFile::prepare(p, args.force))
            .transpose()
    };
    let candidates_file = prepare(&args.candidates_out)?;
    let mount_file = prepare(&args.out)?;
    let scene_file = prepare(&args.scene_out)?;
    let plot_file = args
        .plot
        .as_ref()
        .map(|p| OutputFile::prepare_plot(p, args.force, "--plot"))
        .transpose()?;
    // The outputs of one study are files of their own.
    let outputs: Vec<(&str, &Path)> = [
        ("--candidates-out", &args.candidates_out),
        ("--out", &args.out),
        ("--scene-out", &args.scene_out),
        ("--plot", &args.plot),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    super::output::check_distinct(&outputs)?;

    let started = std::time::Instant::now();
    let show = progress::shown(args.quiet || args.json);
    let candidates = match &args.candidates {
        Some(path) => read_candidates(path, &problem)?,
        None => {
            let shard = shard.unwrap_or(Shard::WHOLE);
            let owned = (0..problem.search.samples)
                .filter(|&i| shard.owns(i))
                .count();
            let bar = progress::bar(
                show,
                owned as u64,
                "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}",
            );
            bar.set_message("starts");
            let c = evaluate_starts(&problem, shard, &|| bar.inc(1))?;
            bar.finish_and_clear();
            c
        }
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
        return Ok(());
    }

    let study = Study::conclude(&problem, &candidates, &StageBars::new(show))?;

    if let Some(file) = mount_file {
        file.write_json(&study.best_mount)?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
        if let Some(scene_out) = scene_file {
            let target = args.scene_out.as_deref().unwrap_or(Path::new("."));
            let scene = study.scene(&problem, &relative_to_scene(&path, target))?;
            // The scene must load as written (its mount file is in place by now).
            let check_path = scene_out.partial_path().to_path_buf();
            scene_out.write_json(&scene)?;
            crate::load(&check_path).map_err(|e| Error::Write {
                path: target.to_path_buf(),
                reason: format!("the scene written does not load: {e}"),
            })?;
            let written = scene_out.commit()?;
            eprintln!("wrote {}", written.display());
        }
    }
    if let Some(file) = plot_file {
        plot_curves(&problem, &study, file)?;
    }
    if args.json {
        return print_json(&study);
    }
    print_report(&problem, &study, args.top, started.elapsed().as_secs_f64())
}

/// The transmitted RMS against rpm of the baselines and the winner, in dB.
fn plot_curves(problem: &DesignProblem, study: &Study, file: OutputFile) -> Result<()> {
    let series: Vec<FrfSeries> = study
        .curves
        .iter()
        .map(|(label, c)| FrfSeries {
            label: format!("{label}: {:.3e} m/s^2 overall", c.overall_rms_m_s2()),
            points: c
                .rpm
                .iter()
                .zip(&c.rms_m_s2)
                .map(|(&r, &v)| (r, crate::metrics::acceleration_level_db(v.max(1e-300))))
                .collect(),
            dashed: false,
        })
        .collect();
    let title = match &problem.objective {
        Objective::TransmittedRms { orders, .. } => {
            format!("Transmitted acceleration RMS (steady solve), orders {orders:?}")
        }
        Objective::StopBandCoverage { .. } => {
            "Transmitted acceleration RMS (steady solve)".to_string()
        }
    };
    plot::curves(
        file.partial_path(),
        &title,
        "crank speed (rpm)",
        "transmitted acceleration level (dB re 1e-6 m/s^2)",
        &series,
    )
    .map_err(|reason| file.error(reason))?;
    let path = file.commit()?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// The study as text: the header, the candidate table, the winner, the dynamics and the
/// verdict.
fn print_report(problem: &DesignProblem, study: &Study, top: usize, wall_s: f64) -> Result<()> {
    outln!(
        "design study {} on {}: {} starts ({} feasible) and {} refinements in {:.1} s",
        problem.spec_path.display(),
        problem.scene_path.display(),
        study.starts,
        study.feasible_starts,
        study.refinements(),
        wall_s
    );
    outln!("objective: {}", study.objective);
    let order_text: Vec<String> = study
        .orders
        .iter()
        .map(|r| format!("order {}: {:.0}-{:.0} Hz", r.order, r.f_min_hz, r.f_max_hz))
        .collect();
    outln!("excitation: {}", order_text.join(", "));
    outln!();
    let mut rows: Vec<&Evaluation> = study.candidates.iter().take(top).collect();
    rows.extend(study.baselines.iter().map(|b| &b.evaluation));
    print_table(problem, &rows)?;
    outln!();
    let best = &study.best.evaluation;
    outln!("best: {} ({})", best.design.summary(), best.origin);
    if let (Some(a), Some(c)) = (best.objective, study.best.confirmed_objective) {
        outln!(
            "  objective {a:.5e} on the adaptive grid, {c:.5e} on the {} rpm grid ({:+.3} %)",
            problem.search.confirm_step_rpm,
            100.0 * (a / c - 1.0)
        );
    }
    if !study.binding.is_empty() {
        outln!("  binding: {}", study.binding.join(", "));
    }
    for d in &study.dynamics {
        let modes: Vec<String> = d
            .modes_in_range
            .iter()
            .take(12)
            .map(|m| {
                format!(
                    "{:.1} Hz ({}, zeta {:.3})",
                    m.frequency_hz,
                    if m.chain_energy_fraction > 0.5 {
                        "surge"
                    } else {
                        "body"
                    },
                    m.damping_ratio
                )
            })
            .collect();
        let bands: Vec<String> = d
            .stop_bands_hz
            .iter()
            .map(|(a, b)| format!("{a:.0}-{b:.0} Hz"))
            .collect();
        outln!(
            "{}: first surge {}; stop bands {}; modes in the orders' ranges: {}",
            d.label,
            d.first_surge_hz
                .map_or("none".into(), |f| format!("{f:.1} Hz")),
            if bands.is_empty() {
                "none (fewer than 2 cells, or none below twice the top order)".into()
            } else {
                bands.join(", ")
            },
            if modes.is_empty() {
                "none".into()
            } else {
                modes.join(", ")
            }
        );
    }
    outln!();
    for line in &study.explanation {
        outln!("{line}");
    }
    Ok(())
}

/// Runs `mountsim merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    let out = OutputFile::prepare(&args.out, args.force)?;
    let mut parts = Vec::new();
    for f in &args.files {
        // The starts are merged as they are, whatever kind of study they belong to.
        let c: Candidates<serde_json::Value> = read_json(f)?;
        parts.push((f.display().to_string(), c));
    }
    let merged = merge(parts).map_err(|e| match e {
        MergeError::File(e) => e,
        other => Error::argument("merge", other.to_string()),
    })?;
    out.write_json(&merged)?;
    let path = out.commit()?;
    eprintln!(
        "wrote {} ({} starts from {} shards)",
        path.display(),
        merged.starts.len(),
        merged.shard_count
    );
    Ok(())
}
