//! `mountsim design` and `mountsim merge`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use super::output::{outln, print_json, OutputFile};
use crate::design::candidate::{binding, model_with_mount, variables_at_bounds};
use crate::design::explain::{comparison, dynamics, order_ranges, MountDynamics, OrderRange};
use crate::design::objective::{adaptive_rpm_grid, resonances};
use crate::design::search::{binding_when_infeasible, most_common_error};
use crate::design::{
    evaluate_baselines, evaluate_starts, merge, rank, read_design_spec, refine, refinement_starts,
    uniform_rpm_grid, Candidates, DesignProblem, Evaluation, Objective, RpmCurve, Shard,
};
use crate::error::{Error, Result};
use crate::linear::LinearModel;
use crate::plot::{self, FrfSeries};
use crate::scene::{read_json, MountFile};

/// Arguments of `mountsim design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// The design spec.
    pub spec: PathBuf,
    /// Write the best design as a mount file here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the spec's scene with the best design as its mounts here (it reads the mount
    /// file given by --out).
    #[arg(long, value_name = "FILE", requires = "out")]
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

fn progress_bar(quiet: bool, len: usize, what: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

fn write_json(file: OutputFile, value: &impl Serialize) -> Result<PathBuf> {
    file.write_json(value)?;
    file.commit()
}

/// Reads a candidates file and checks that it is a whole study of this spec.
fn read_candidates(path: &Path, problem: &DesignProblem) -> Result<Candidates> {
    let c: Candidates = read_json(path)?;
    let spec = serde_json::to_value(&problem.spec).map_err(|e| Error::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    if c.spec != spec {
        return Err(Error::field(
            path,
            "spec",
            format!(
                "these starts were evaluated for another spec than {}",
                problem.spec_path.display()
            ),
        ));
    }
    if c.samples != problem.search.samples {
        return Err(Error::field(
            path,
            "samples",
            format!(
                "{} starts, but the study has {}",
                c.samples, problem.search.samples
            ),
        ));
    }
    if c.shards.len() != c.shard_count || c.starts.len() != c.samples {
        return Err(Error::field(
            path,
            "shards",
            format!(
                "holds {} of {} shards ({} of {} starts): merge every shard first",
                c.shards.len(),
                c.shard_count,
                c.starts.len(),
                c.samples
            ),
        ));
    }
    let dims = crate::design::candidate::dimensions(problem);
    for (k, (i, e)) in c.starts.iter().enumerate() {
        if *i != k || e.x.len() != dims || !e.x.iter().all(|v| (0.0..=1.0).contains(v)) {
            return Err(Error::field(
                path,
                format!("starts[{k}]"),
                format!(
                    "is not start {k} of this study (index {i}, {} coordinates in [0, 1] expected, {} given)",
                    dims,
                    e.x.len()
                ),
            ));
        }
    }
    Ok(c)
}

/// The transmitted RMS against rpm on the confirmation grid, and its overall value.
fn confirmed_curve(problem: &DesignProblem, mount: &MountFile) -> Result<Option<RpmCurve>> {
    let Objective::TransmittedRms {
        rpm_min,
        rpm_max,
        orders,
    } = &problem.objective
    else {
        return Ok(None);
    };
    let (_, model) = model_with_mount(problem, mount)?;
    let linear = LinearModel::assemble(&model);
    // The fine uniform grid, with the adaptive points added: a crossing narrower than the
    // uniform step is still resolved.
    let mut grid = uniform_rpm_grid(*rpm_min, *rpm_max, problem.search.confirm_step_rpm);
    grid.extend(adaptive_rpm_grid(
        *rpm_min,
        *rpm_max,
        orders,
        &resonances(&linear),
        problem.search.confirm_step_rpm,
        problem.search.points_per_half_width,
    ));
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    Ok(Some(RpmCurve::new(&linear, &model, grid, orders)))
}

#[derive(Debug, Serialize)]
struct Scored<'a> {
    #[serde(flatten)]
    evaluation: &'a Evaluation,
    confirmed_objective: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Report<'a> {
    spec: String,
    scene: String,
    objective: &'a str,
    orders: &'a [OrderRange],
    best: Scored<'a>,
    baselines: Vec<Scored<'a>>,
    candidates: &'a [Evaluation],
    dynamics: &'a [MountDynamics],
    explanation: &'a [String],
    binding: &'a [String],
    beats_every_baseline: bool,
}

fn objective_name(problem: &DesignProblem) -> &'static str {
    match problem.objective {
        Objective::TransmittedRms { .. } => "transmitted RMS over the rpm range, m/s^2",
        Objective::StopBandCoverage { .. } => "1 - stop-band coverage of the band",
    }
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
fn relative_to_scene(target: &Path, scene: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (target, folder) = (abs(target), abs(scene.parent().unwrap_or(Path::new("."))));
    match target.strip_prefix(&folder) {
        Ok(rel) => rel.display().to_string(),
        Err(_) => target.display().to_string(),
    }
}

/// Runs `mountsim design`.
pub fn run(args: &DesignArgs) -> Result<()> {
    let mut problem = read_design_spec(&args.spec)?;
    if let Some(n) = args.samples {
        if n == 0 || n > crate::design::spec::MAX_SAMPLES {
            return Err(Error::argument(
                "--samples",
                format!(
                    "must lie in 1..={} (got {n})",
                    crate::design::spec::MAX_SAMPLES
                ),
            ));
        }
        problem.search.samples = n;
        problem.spec.search.samples = n;
    }
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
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
    {
        // The outputs of one study are files of their own.
        let outputs: Vec<(&str, &std::path::Path)> = [
            ("--candidates-out", &args.candidates_out),
            ("--out", &args.out),
            ("--scene-out", &args.scene_out),
            ("--plot", &args.plot),
        ]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
        super::output::check_distinct(&outputs)?;
    }

    let started = std::time::Instant::now();
    let candidates = match &args.candidates {
        Some(path) => read_candidates(path, &problem)?,
        None => {
            let shard = shard.unwrap_or(Shard::WHOLE);
            let owned = (0..problem.search.samples)
                .filter(|&i| shard.owns(i))
                .count();
            let bar = progress_bar(args.quiet || args.json, owned, "starts");
            let c = evaluate_starts(&problem, shard, &|| bar.inc(1))?;
            bar.finish_and_clear();
            c
        }
    };
    if let Some(file) = candidates_file {
        let path = write_json(file, &candidates)?;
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

    let feasible = candidates
        .starts
        .iter()
        .filter(|(_, e)| e.is_feasible())
        .count();
    if feasible == 0 {
        let n = candidates.starts.len();
        let evaluated = candidates
            .starts
            .iter()
            .filter(|(_, e)| e.error.is_none())
            .count();
        let (field, reason) = match (
            binding_when_infeasible(&candidates),
            most_common_error(&candidates),
        ) {
            (Some((constraint, broken, least)), _) if evaluated > 0 => (
                constraint.clone(),
                format!(
                    "no start of {n} meets the constraints; the binding one is {constraint}: {broken} of the {evaluated} evaluated starts break it, the closest by {:.1} %",
                    100.0 * least
                ),
            ),
            (_, Some((error, count))) => (
                "cell".to_string(),
                format!("no start of {n} could be evaluated; {count} failed with: {error}"),
            ),
            _ => (
                "constraints".to_string(),
                format!("no start of {n} meets the constraints"),
            ),
        };
        return Err(Error::field(&problem.spec_path, field, reason));
    }

    let starts = refinement_starts(&candidates, problem.search.refine);
    let bar = progress_bar(args.quiet || args.json, starts.len(), "refinement");
    let refined = refine(&problem, &starts, &|| bar.inc(1));
    bar.finish_and_clear();

    let mut all: Vec<Evaluation> = candidates
        .starts
        .iter()
        .map(|(_, e)| e.clone())
        .chain(refined)
        .collect();
    rank(&mut all);
    let best = all[0].clone();
    let baselines = evaluate_baselines(&problem);
    let best_file = best.design.mount_file(format!(
        "Designed by mountsim {} from {} ({}): {}",
        env!("CARGO_PKG_VERSION"),
        problem.spec_path.display(),
        best.origin,
        best.design.summary()
    ));

    // Confirmation on the fine uniform grid, and the plot's curves.
    let best_curve = confirmed_curve(&problem, &best_file)?;
    let mut curves: Vec<(String, RpmCurve)> = Vec::new();
    let mut baseline_confirmed = Vec::new();
    for (b, e) in problem.baselines.iter().zip(&baselines) {
        let c = if e.error.is_none() {
            confirmed_curve(&problem, &b.mount)?
        } else {
            None
        };
        baseline_confirmed.push(c.as_ref().map(RpmCurve::overall_rms_m_s2));
        if let Some(c) = c {
            curves.push((b.label.clone(), c));
        }
    }
    let best_confirmed = best_curve.as_ref().map(RpmCurve::overall_rms_m_s2);
    if let Some(c) = best_curve {
        curves.push(("best design".into(), c));
    }
    let final_value = |adaptive: Option<f64>, confirmed: Option<f64>| confirmed.or(adaptive);
    let best_value = final_value(best.objective, best_confirmed);

    // How it wins.
    let ranges = order_ranges(&problem);
    let mut dyn_all = vec![dynamics(&problem, "best design", &best_file)?];
    let mut baseline_dynamics = Vec::new();
    for b in &problem.baselines {
        match dynamics(&problem, &b.label, &b.mount) {
            Ok(d) => {
                baseline_dynamics.push(Some(dyn_all.len()));
                dyn_all.push(d);
            }
            Err(_) => baseline_dynamics.push(None),
        }
    }
    let mut explanation = Vec::new();
    let mut beats_all = true;
    for (i, (b, e)) in problem.baselines.iter().zip(&baselines).enumerate() {
        let value = final_value(e.objective, baseline_confirmed[i]);
        let (Some(v), Some(best_v)) = (value, best_value) else {
            beats_all = false;
            explanation.push(format!(
                "against {}: not compared, it could not be evaluated ({})",
                b.label,
                e.error.as_deref().unwrap_or("no objective")
            ));
            continue;
        };
        let beats = best_v < v;
        beats_all &= beats;
        let verdict = match problem.objective {
            Objective::TransmittedRms { .. } => format!(
                "against {}: {:.2} dB {} ({:.5e} against {:.5e} m/s^2)",
                b.label,
                20.0 * (v / best_v).log10(),
                if beats { "better" } else { "worse" },
                best_v,
                v
            ),
            Objective::StopBandCoverage { .. } => format!(
                "against {}: coverage {:.1} % against {:.1} %",
                b.label,
                100.0 * (1.0 - best_v),
                100.0 * (1.0 - v)
            ),
        };
        explanation.push(verdict);
        if let Some(k) = baseline_dynamics[i] {
            explanation.extend(
                comparison(&ranges, &dyn_all[0], &dyn_all[k])
                    .into_iter()
                    .map(|s| format!("  {s}")),
            );
        }
    }
    let mut binding_now = best
        .properties
        .as_ref()
        .map(|p| binding(&problem.constraints, p, 0.02))
        .unwrap_or_default();
    binding_now.extend(variables_at_bounds(&problem, &best.x, 1e-3));
    if !beats_all {
        explanation.push(format!(
            "the best design does not beat every baseline; what binds it: {}",
            if binding_now.is_empty() {
                "no constraint is active (a wider search may do better)".to_string()
            } else {
                binding_now.join(", ")
            }
        ));
    }

    if let Some(file) = mount_file {
        let path = write_json(file, &best_file)?;
        eprintln!("wrote {}", path.display());
        if let Some(scene_out) = scene_file {
            let mut scene = crate::design::candidate::scene_with_mount(
                &problem,
                &best_file,
                best.properties.as_ref().map_or(0.0, |p| p.length_m),
            );
            let target = args.scene_out.as_deref().unwrap_or(Path::new("."));
            let mount_name = relative_to_scene(&path, target);
            scene.description = format!(
                "{} With every mount replaced by the design of {} ({}), lumped for {} Hz.",
                problem.scene.description,
                problem.spec_path.display(),
                best.design.summary(),
                problem.lumping_f_max_hz
            );
            for m in &mut scene.mounts {
                m.mount = None;
                m.mount_file = Some(mount_name.clone());
            }
            // The design's chain may be stiffer than the scene's: keep the explicit steps
            // stable, with a margin of 10 %, rounded down to two digits.
            let (_, model) = model_with_mount(&problem, &best_file)?;
            let (body_dt, chain_dt) = LinearModel::assemble(&model).stable_steps()?;
            if scene.time.dt_s > 0.9 * body_dt {
                // A whole number of steps per recorded sample.
                let per_sample = (1.0 / (scene.time.record_rate_hz * 0.9 * body_dt)).ceil();
                scene.time.dt_s = 1.0 / (scene.time.record_rate_hz * per_sample);
            }
            if scene.time.chain_substep_max_s > 0.9 * chain_dt {
                scene.time.chain_substep_max_s = crate::round_down(0.9 * chain_dt, 2);
            }
            // The scene must load as written (its mount file is in place by now).
            let check_path = scene_out.partial_path().to_path_buf();
            scene_out.write_json(&scene)?;
            crate::load_scene(&check_path).map_err(|e| Error::Write {
                path: target.to_path_buf(),
                reason: format!("the scene written does not load: {e}"),
            })?;
            let written = scene_out.commit()?;
            eprintln!("wrote {}", written.display());
        }
    }
    if let Some(file) = plot_file {
        let series: Vec<FrfSeries> = curves
            .iter()
            .map(|(label, c)| FrfSeries {
                label: format!("{label}: {:.3e} m/s^2 overall", c.overall_rms_m_s2()),
                points: c
                    .rpm
                    .iter()
                    .zip(&c.rms_m_s2)
                    .map(|(&r, &v)| (r, 20.0 * v.max(1e-300).log10()))
                    .collect(),
                dashed: false,
            })
            .collect();
        plot::curves(
            file.partial_path(),
            &match &problem.objective {
                Objective::TransmittedRms { orders, .. } => {
                    format!("Transmitted acceleration RMS (steady solve), orders {orders:?}")
                }
                Objective::StopBandCoverage { .. } => {
                    "Transmitted acceleration RMS (steady solve)".to_string()
                }
            },
            "crank speed (rpm)",
            "transmitted RMS (dB re 1 m/s^2)",
            &series,
        )
        .map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }

    if args.json {
        let report = Report {
            spec: problem.spec_path.display().to_string(),
            scene: problem.scene_path.display().to_string(),
            objective: objective_name(&problem),
            orders: &ranges,
            best: Scored {
                evaluation: &best,
                confirmed_objective: best_confirmed,
            },
            baselines: baselines
                .iter()
                .zip(&baseline_confirmed)
                .map(|(e, c)| Scored {
                    evaluation: e,
                    confirmed_objective: *c,
                })
                .collect(),
            candidates: &all,
            dynamics: &dyn_all,
            explanation: &explanation,
            binding: &binding_now,
            beats_every_baseline: beats_all,
        };
        print_json(&report)?;
        return Ok(());
    }

    outln!(
        "design study {} on {}: {} starts ({} feasible) and {} refinements in {:.1} s",
        problem.spec_path.display(),
        problem.scene_path.display(),
        candidates.starts.len(),
        feasible,
        all.len() - candidates.starts.len(),
        started.elapsed().as_secs_f64()
    );
    outln!("objective: {}", objective_name(&problem));
    let order_text: Vec<String> = ranges
        .iter()
        .map(|r| format!("order {}: {:.0}-{:.0} Hz", r.order, r.f_min_hz, r.f_max_hz))
        .collect();
    outln!("excitation: {}", order_text.join(", "));
    outln!();
    let mut rows: Vec<&Evaluation> = all.iter().take(args.top).collect();
    rows.extend(baselines.iter());
    print_table(&problem, &rows)?;
    outln!();
    outln!("best: {} ({})", best.design.summary(), best.origin);
    if let (Some(a), Some(c)) = (best.objective, best_confirmed) {
        outln!(
            "  objective {a:.5e} on the adaptive grid, {c:.5e} on the {} rpm grid ({:+.3} %)",
            problem.search.confirm_step_rpm,
            100.0 * (a / c - 1.0)
        );
    }
    if !binding_now.is_empty() {
        outln!("  binding: {}", binding_now.join(", "));
    }
    for d in &dyn_all {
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
    for line in &explanation {
        outln!("{line}");
    }
    Ok(())
}

/// Runs `mountsim merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    let out = OutputFile::prepare(&args.out, args.force)?;
    let mut parts = Vec::new();
    for f in &args.files {
        let c: Candidates = read_json(f)?;
        parts.push((f.display().to_string(), c));
    }
    let merged = merge(parts)?;
    let path = write_json(out, &merged)?;
    eprintln!(
        "wrote {} ({} starts from {} shards)",
        path.display(),
        merged.starts.len(),
        merged.shard_count
    );
    Ok(())
}
