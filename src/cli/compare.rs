//! `mountsim compare` and `mountsim check`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use super::output::{outln, OutputFile};
use crate::error::{Error, Result};
use crate::plot::{self, FrfSeries};
use crate::scene::read_json;
use crate::study::{
    analyse, check, check_applies, read_baseline, run_model, run_scene, Baseline, ComparisonFile,
    SceneAnalysis,
};

/// Arguments of `mountsim compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A comparison file, or several scene files (then give --reference).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The reference scene when scene files are given.
    #[arg(long, value_name = "SCENE")]
    pub reference: Option<PathBuf>,
    /// Use each scene's shortened test duration.
    #[arg(long)]
    pub test_duration: bool,
    /// Width of the rpm bands of run-ups, rpm.
    #[arg(long, value_name = "RPM")]
    pub rpm_band_width: Option<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Plot: transmitted RMS against rpm (run-ups) or octave bands (steady), all overlaid.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Insertion loss `20 log10(reference / value)`, dB.
pub fn insertion_loss_db(reference: f64, value: f64) -> f64 {
    20.0 * (reference / value).log10()
}

#[derive(Debug, Serialize)]
struct Scored {
    #[serde(flatten)]
    analysis: SceneAnalysis,
    insertion_loss_db: f64,
    order_insertion_loss_db: Vec<f64>,
    octave_insertion_loss_db: Vec<f64>,
    rpm_band_insertion_loss_db: Vec<f64>,
    rpm_band_order_insertion_loss_db: Vec<Vec<f64>>,
}

/// One scene of a comparison: its file, and where it was named (a comparison file's field,
/// for errors).
struct Entry {
    path: PathBuf,
    named_as: Option<(String, PathBuf)>,
}

impl Entry {
    fn context(&self, e: Error) -> Error {
        match &self.named_as {
            Some((field, file)) => e.read_as(field, file),
            None => e,
        }
    }

    /// The error for this entry's own field in the comparison, or for the argument.
    fn refuse(&self, reason: String) -> Error {
        match &self.named_as {
            Some((field, file)) => Error::field(file, field.clone(), reason),
            None => Error::argument(self.path.display().to_string(), reason),
        }
    }
}

/// The scenes of a comparison (the reference first) and the rpm band width.
fn comparison_entries(args: &CompareArgs) -> Result<(Vec<Entry>, f64)> {
    if args.files.len() == 1 && args.reference.is_none() {
        let path = &args.files[0];
        let file: ComparisonFile = read_json(path)?;
        if file.scenes.is_empty() {
            return Err(Error::field(
                path,
                "scenes",
                "lists no scene to compare with the reference",
            ));
        }
        if !(file.rpm_band_width.is_finite() && file.rpm_band_width > 0.0) {
            return Err(Error::field(
                path,
                "rpm_band_width",
                "must be positive and finite",
            ));
        }
        let named = |field: String, scene: &str| Entry {
            path: crate::scene::resolve_beside(path, scene),
            named_as: Some((field, path.clone())),
        };
        let reference = named("reference".into(), &file.reference);
        let mut entries = vec![];
        for (i, s) in file.scenes.iter().enumerate() {
            let e = named(format!("scenes[{i}]"), s);
            if e.path != reference.path {
                entries.push(e);
            }
        }
        entries.insert(0, reference);
        for e in &entries {
            if !e.path.is_file() {
                return Err(e.refuse(format!("no scene file at {}", e.path.display())));
            }
        }
        Ok((entries, file.rpm_band_width))
    } else {
        let reference = args.reference.clone().ok_or_else(|| {
            Error::argument(
                "--reference",
                "give the reference scene when comparing scene files",
            )
        })?;
        let mut entries = vec![Entry {
            path: reference.clone(),
            named_as: None,
        }];
        entries.extend(
            args.files
                .iter()
                .filter(|p| **p != reference)
                .map(|p| Entry {
                    path: p.clone(),
                    named_as: None,
                }),
        );
        Ok((entries, 500.0))
    }
}

/// Runs `mountsim compare`.
pub fn run_compare(args: &CompareArgs) -> Result<()> {
    let (entries, width) = comparison_entries(args)?;
    let width = args.rpm_band_width.unwrap_or(width);
    if !(width.is_finite() && width > 0.0) {
        return Err(Error::argument(
            "--rpm-band-width",
            format!("must be positive and finite (got {width})"),
        ));
    }
    // Every scene is read and checked before any runs, and each must be comparable with the
    // reference: the same kind of speed (steady or run-up) and the same orders.
    let mut models = Vec::with_capacity(entries.len());
    for e in &entries {
        let (model, _) = crate::load_scene(&e.path).map_err(|err| e.context(err))?;
        models.push(crate::study::with_test_window(model, args.test_duration));
    }
    let reference = entries[0].path.clone();
    let reference_model = &models[0];
    let kind = |steady: bool| if steady { "steady" } else { "a run-up" };
    for (e, m) in entries.iter().zip(&models).skip(1) {
        let (steady, reference_steady) =
            (m.speed.is_constant(), reference_model.speed.is_constant());
        if steady != reference_steady {
            return Err(e.refuse(format!(
                "{} is {} and the reference is {}: compare steady scenes with steady ones and run-ups with run-ups",
                e.path.display(),
                kind(steady),
                kind(reference_steady)
            )));
        }
        if m.orders() != reference_model.orders() {
            return Err(e.refuse(format!(
                "{} has the orders {:?} and the reference {:?}: the insertion loss per order needs the same orders",
                e.path.display(),
                m.orders(),
                reference_model.orders()
            )));
        }
    }
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let runs: Vec<Result<SceneAnalysis>> = entries
        .par_iter()
        .zip(models)
        .map(|(e, model)| run_model(&e.path, model).map(|r| analyse(&r, width)))
        .collect();
    let analyses = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let r = analyses[0].clone();
    let scored: Vec<Scored> = analyses
        .into_iter()
        .map(|a| {
            let il = insertion_loss_db(
                r.summary.transmitted_rms_m_s2,
                a.summary.transmitted_rms_m_s2,
            );
            let order_il = a
                .orders
                .iter()
                .zip(&r.orders)
                .map(|(x, y)| insertion_loss_db(y.rms_m_s2, x.rms_m_s2))
                .collect();
            let octave_il = a
                .octave_bands
                .iter()
                .zip(&r.octave_bands)
                .map(|(x, y)| insertion_loss_db(y.rms_m_s2, x.rms_m_s2))
                .collect();
            let band_pairs: Vec<_> = a
                .rpm_bands
                .iter()
                .filter_map(|b| {
                    r.rpm_bands
                        .iter()
                        .find(|rb| rb.lower_rpm == b.lower_rpm)
                        .map(|rb| (b, rb))
                })
                .collect();
            let band_il = band_pairs
                .iter()
                .map(|(b, rb)| insertion_loss_db(rb.rms_m_s2, b.rms_m_s2))
                .collect();
            let band_order_il = band_pairs
                .iter()
                .map(|(b, rb)| {
                    b.order_rms_m_s2
                        .iter()
                        .zip(&rb.order_rms_m_s2)
                        .map(|(x, y)| insertion_loss_db(*y, *x))
                        .collect()
                })
                .collect();
            Scored {
                analysis: a,
                insertion_loss_db: il,
                order_insertion_loss_db: order_il,
                octave_insertion_loss_db: octave_il,
                rpm_band_insertion_loss_db: band_il,
                rpm_band_order_insertion_loss_db: band_order_il,
            }
        })
        .collect();

    if let Some(file) = plot_file {
        let series: Vec<FrfSeries> = scored
            .iter()
            .map(|s| FrfSeries {
                label: label(&s.analysis),
                points: if s.analysis.steady {
                    s.analysis
                        .octave_bands
                        .iter()
                        .map(|b| (b.center_hz, 20.0 * b.rms_m_s2.log10()))
                        .collect()
                } else {
                    s.analysis
                        .rpm_bands
                        .iter()
                        .map(|b| (0.5 * (b.lower_rpm + b.upper_rpm), 20.0 * b.rms_m_s2.log10()))
                        .collect()
                },
                dashed: false,
            })
            .collect();
        let steady = scored.iter().all(|s| s.analysis.steady);
        let (title, x) = if steady {
            (
                "transmitted acceleration by octave band",
                "octave band centre (Hz)",
            )
        } else {
            ("transmitted acceleration in rpm bands", "crank speed (rpm)")
        };
        plot::curves(
            file.partial_path(),
            title,
            x,
            "RMS (dB re 1 m/s^2)",
            &series,
        )
        .map_err(|reason| Error::Write {
            path: file.target().to_path_buf(),
            reason,
        })?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }

    if args.json {
        let v =
            serde_json::json!({ "reference": reference.display().to_string(), "scenes": scored });
        let text = serde_json::to_string_pretty(&v).map_err(|e| Error::Write {
            path: "<stdout>".into(),
            reason: e.to_string(),
        })?;
        outln!("{text}");
        return Ok(());
    }
    print_tables(&reference, &scored)?;
    Ok(())
}

fn label(a: &SceneAnalysis) -> String {
    Path::new(&a.scene)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| a.scene.clone())
}

fn print_tables(reference: &Path, scored: &[Scored]) -> Result<()> {
    outln!("reference: {}", reference.display());
    let orders: Vec<f64> = scored
        .first()
        .map(|s| s.analysis.orders.iter().map(|o| o.order).collect())
        .unwrap_or_default();
    let mut header = format!(
        "{:<38} {:<22} {:>5} {:>12} {:>8}",
        "scene", "mount", "cells", "RMS m/s^2", "IL dB"
    );
    for o in &orders {
        header.push_str(&format!(" {:>11}", format!("order {o} IL")));
    }
    outln!("{header}");
    for s in scored {
        let mut row = format!(
            "{:<38} {:<22} {:>5} {:>12.4e} {:>8.2}",
            label(&s.analysis),
            s.analysis.mount,
            s.analysis.cells,
            s.analysis.summary.transmitted_rms_m_s2,
            s.insertion_loss_db
        );
        for il in &s.order_insertion_loss_db {
            row.push_str(&format!(" {il:>11.2}"));
        }
        outln!("{row}");
    }
    if scored.iter().any(|s| !s.analysis.rpm_bands.is_empty()) {
        let bands: Vec<(f64, f64)> = scored[0]
            .analysis
            .rpm_bands
            .iter()
            .map(|b| (b.lower_rpm, b.upper_rpm))
            .collect();
        for (k, title) in std::iter::once((None, "all orders".to_string())).chain(
            orders
                .iter()
                .enumerate()
                .map(|(i, o)| (Some(i), format!("order {o}"))),
        ) {
            outln!("insertion loss in rpm bands, {title} (dB):");
            let mut header = format!("{:<38}", "scene");
            for (lo, hi) in &bands {
                header.push_str(&format!(" {:>10}", format!("{lo:.0}-{hi:.0}")));
            }
            outln!("{header}");
            for s in scored {
                let mut row = format!("{:<38}", label(&s.analysis));
                match k {
                    None => s
                        .rpm_band_insertion_loss_db
                        .iter()
                        .for_each(|v| row.push_str(&format!(" {v:>10.2}"))),
                    Some(i) => s
                        .rpm_band_order_insertion_loss_db
                        .iter()
                        .for_each(|v| row.push_str(&format!(" {:>10.2}", v[i]))),
                }
                outln!("{row}");
            }
        }
    }
    if scored
        .iter()
        .any(|s| s.analysis.steady && !s.analysis.octave_bands.is_empty())
    {
        outln!("insertion loss in octave bands (dB):");
        let mut header = format!("{:<38}", "scene");
        for b in &scored[0].analysis.octave_bands {
            header.push_str(&format!(" {:>8}", format!("{} Hz", b.center_hz)));
        }
        outln!("{header}");
        for s in scored {
            let mut row = format!("{:<38}", label(&s.analysis));
            for v in &s.octave_insertion_loss_db {
                row.push_str(&format!(" {v:>8.2}"));
            }
            outln!("{row}");
        }
    }
    Ok(())
}

/// Arguments of `mountsim check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// The baseline file.
    #[arg(long, value_name = "FILE")]
    pub baseline: PathBuf,
    /// Relative tolerance (default: the baseline's).
    #[arg(long, value_name = "R")]
    pub rtol: Option<f64>,
    /// Rewrite the baseline from this run (with the version and the date).
    #[arg(long)]
    pub update: bool,
    /// With --update: use the scene's shortened test duration.
    #[arg(long)]
    pub test_duration: bool,
    /// Print the rows as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `mountsim check`; exit code 1 on a regression.
pub fn run_check(args: &CheckArgs) -> Result<ExitCode> {
    if let Some(r) = args.rtol {
        if !(r.is_finite() && r >= 0.0) {
            return Err(Error::argument(
                "--rtol",
                format!("must be finite and not negative (got {r})"),
            ));
        }
    }
    if args.update {
        let file = OutputFile::prepare(&args.baseline, true)?;
        let run = run_scene(&args.scene, args.test_duration)?;
        let analysis = analyse(&run, 500.0);
        let baseline =
            Baseline {
                scene: crate::study::scene_file_name_of(&args.scene),
                produced_by: format!(
                "mountsim check {} --baseline {} --update{} (the time-domain run's own metrics)",
                args.scene.display(),
                args.baseline.display(),
                if args.test_duration { " --test-duration" } else { "" }
            ),
                mountsim_version: env!("CARGO_PKG_VERSION").to_string(),
                created_utc: humantime::format_rfc3339_seconds(std::time::SystemTime::now())
                    .to_string(),
                duration_s: run.model.time.duration_s,
                metrics_from_s: run.model.time.metrics_from_s,
                rtol: args.rtol.unwrap_or(1e-6),
                metrics: crate::study::metrics_of(&analysis),
            };
        let text = serde_json::to_string_pretty(&baseline).map_err(|e| Error::Write {
            path: args.baseline.clone(),
            reason: e.to_string(),
        })?;
        std::fs::write(file.partial_path(), text + "\n").map_err(|e| Error::Write {
            path: args.baseline.clone(),
            reason: e.to_string(),
        })?;
        let path = file.commit()?;
        eprintln!(
            "wrote {} ({} metrics)",
            path.display(),
            baseline.metrics.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let baseline = read_baseline(&args.baseline)?;
    let (model, _) = crate::load_scene(&args.scene)?;
    check_applies(&baseline, &args.baseline, &args.scene, &model)?;
    // Reproduce the baseline's run: its duration and window.
    let model = model.with_duration(baseline.duration_s, baseline.metrics_from_s);
    let run = crate::study::run_model(&args.scene, model)?;
    let analysis = analyse(&run, 500.0);
    let rtol = args.rtol.unwrap_or(baseline.rtol);
    let rows = check(&baseline, &args.baseline, &args.scene, &analysis, rtol)?;
    let failed = rows.iter().filter(|r| !r.pass).count();
    if args.json {
        let text = serde_json::to_string_pretty(
            &serde_json::json!({ "rtol": rtol, "failed": failed, "rows": rows }),
        )
        .map_err(|e| Error::Write {
            path: "<stdout>".into(),
            reason: e.to_string(),
        })?;
        outln!("{text}");
    } else {
        outln!(
            "{:<44} {:>16} {:>16} {:>10}  result",
            "metric",
            "baseline",
            "this run",
            "rel. diff"
        );
        for r in &rows {
            outln!(
                "{:<44} {:>16.9e} {:>16.9e} {:>10.2e}  {}",
                r.metric,
                r.baseline,
                r.value,
                r.relative,
                if r.pass { "pass" } else { "FAIL" }
            );
        }
        outln!(
            "{}: {} of {} metrics within rtol {rtol:e}",
            args.scene.display(),
            rows.len() - failed,
            rows.len()
        );
    }
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
