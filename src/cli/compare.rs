//! `mountsim compare` and `mountsim check`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::plot::{self, FrfSeries};
use crate::study::{
    analyse, check, check_applies, read_baseline, run_scene, Baseline, Comparison, SceneAnalysis,
    ScoredScene,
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
    /// Plot: transmitted RMS against rpm (run-ups) or octave bands (steady), all overlaid;
    /// for transients (scenes with an event window), their time histories.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mountsim compare`.
pub fn run_compare(args: &CompareArgs) -> Result<()> {
    let mut comparison = if args.files.len() == 1 && args.reference.is_none() {
        Comparison::from_file(&args.files[0])?
    } else {
        let reference = args.reference.as_ref().ok_or_else(|| {
            Error::argument(
                "--reference",
                "give the reference scene when comparing scene files",
            )
        })?;
        Comparison::from_paths(reference, &args.files)
    };
    if let Some(width) = args.rpm_band_width {
        if !(width.is_finite() && width > 0.0) {
            return Err(Error::argument(
                "--rpm-band-width",
                format!("must be positive and finite (got {width})"),
            ));
        }
        comparison.band_width_rpm = width;
    }
    let scenes = comparison.load(args.test_duration)?;
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let report = comparison.run(scenes)?;
    let reference = comparison.reference().to_path_buf();
    let scored = &report.scenes;

    let transient = scored.iter().all(|s| s.analysis.transient_series.is_some());
    if let (Some(file), true) = (&plot_file, transient) {
        plot::time_panels(
            file.partial_path(),
            "transient: plain against periodic",
            &transient_panels(scored),
            scored[0]
                .analysis
                .transient
                .as_ref()
                .map(|t| (t.window_s[0], t.window_s[1])),
        )
        .map_err(|reason| file.error(reason))?;
    }
    match (plot_file, transient) {
        (None, _) => {}
        (Some(file), true) => {
            let path = file.commit()?;
            eprintln!("wrote {}", path.display());
        }
        (Some(file), false) => {
            let series: Vec<FrfSeries> = scored
                .iter()
                .map(|s| FrfSeries {
                    label: label(&s.analysis),
                    points: if s.analysis.steady {
                        s.analysis
                            .octave_bands
                            .iter()
                            .map(|b| (b.band.mid_hz, b.level_db))
                            .collect()
                    } else {
                        s.analysis
                            .rpm_bands
                            .iter()
                            .map(|b| (0.5 * (b.lower_rpm + b.upper_rpm), b.level_db))
                            .collect()
                    },
                    dashed: false,
                })
                .collect();
            let steady = scored.iter().all(|s| s.analysis.steady);
            let (title, x) = if steady {
                (
                    "transmitted acceleration by octave band",
                    "octave band mid-band frequency (Hz, IEC 61260-1)",
                )
            } else {
                ("transmitted acceleration in rpm bands", "crank speed (rpm)")
            };
            plot::curves(
                file.partial_path(),
                title,
                x,
                "transmitted acceleration level (dB re 1e-6 m/s^2)",
                &series,
            )
            .map_err(|reason| file.error(reason))?;
            let path = file.commit()?;
            eprintln!("wrote {}", path.display());
        }
    }

    if args.json {
        // Through a JSON value, whose keys are sorted, as the command has always printed.
        let value =
            serde_json::to_value(&report).map_err(|e| Error::Stdout(std::io::Error::other(e)))?;
        print_json(&value)?;
        return Ok(());
    }
    print_tables(&reference, scored)?;
    Ok(())
}

/// The panels of a transient comparison: the first mount's transmitted acceleration, the
/// fast running RMS over all mounts, the engine's roll change and the crank speed, one curve
/// per scene.
fn transient_panels(scored: &[ScoredScene]) -> Vec<plot::TimePanel> {
    let runs: Vec<(String, &crate::metrics::TransientSeries)> = scored
        .iter()
        .filter_map(|s| {
            s.analysis
                .transient_series
                .as_ref()
                .map(|t| (label(&s.analysis), t))
        })
        .collect();
    let first_mount = scored
        .first()
        .and_then(|s| s.analysis.summary.mounts.first())
        .map(|m| m.name.clone())
        .unwrap_or_default();
    let curve = |f: &dyn Fn(&crate::metrics::TransientSeries) -> Vec<f64>| {
        runs.iter()
            .map(|(name, t)| plot::TimeSeries {
                label: name.clone(),
                points: t.times_s.iter().copied().zip(f(t)).collect(),
            })
            .collect::<Vec<_>>()
    };
    let fast_rms = |t: &crate::metrics::TransientSeries| {
        let dt = match t.times_s.as_slice() {
            [a, b, ..] => b - a,
            _ => 1.0,
        };
        let mut running: Vec<_> = t
            .transmitted_m_s2
            .iter()
            .map(|_| crate::metrics::transient::RunningMeanSquares::new(dt))
            .collect();
        (0..t.times_s.len())
            .map(|k| {
                let ms: Vec<f64> = running
                    .iter_mut()
                    .zip(&t.transmitted_m_s2)
                    .map(|(r, a)| r.push(a[k]).0)
                    .collect();
                crate::metrics::rms_over_mounts(ms)
            })
            .collect()
    };
    vec![
        plot::TimePanel {
            y_label: format!("{first_mount} transmitted (m/s^2)"),
            series: curve(&|t| t.transmitted_m_s2.first().cloned().unwrap_or_default()),
        },
        plot::TimePanel {
            y_label: "fast running RMS, all mounts (m/s^2)".into(),
            series: curve(&fast_rms),
        },
        plot::TimePanel {
            y_label: "engine roll change (mrad)".into(),
            series: curve(&|t| {
                let start = t.roll_rad.first().copied().unwrap_or(0.0);
                t.roll_rad.iter().map(|r| 1e3 * (r - start)).collect()
            }),
        },
        plot::TimePanel {
            y_label: "crank speed (rpm)".into(),
            series: curve(&|t| t.rpm.clone()),
        },
    ]
}

fn label(a: &SceneAnalysis) -> String {
    Path::new(&a.scene)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| a.scene.clone())
}

fn print_tables(reference: &Path, scored: &[ScoredScene]) -> Result<()> {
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
    if let Some(why) = scored.iter().find_map(|s| s.left_out.as_ref()) {
        outln!("{why}");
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
    if let Some(window) = scored
        .first()
        .and_then(|s| s.analysis.transient.as_ref())
        .map(|t| t.window_s)
    {
        outln!(
            "transient over the event window {:.3} s to {:.3} s, all mounts (IL against the reference, dB; roll and deflection as ratios):",
            window[0],
            window[1]
        );
        outln!(
            "{:<38} {:>11} {:>11} {:>11} {:>11} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12}",
            "scene",
            "peak m/s^2",
            "RMS m/s^2",
            "fast max",
            "MTVV m/s^2",
            "peak IL",
            "RMS IL",
            "fast IL",
            "MTVV IL",
            "roll mrad",
            "defl. mm"
        );
        for s in scored {
            let (Some(t), Some(sc)) = (&s.analysis.transient, &s.transient_score) else {
                continue;
            };
            let a = &t.all_mounts;
            let deflection = t
                .mounts
                .iter()
                .map(|m| m.deflection_peak_change_m)
                .fold(0.0, f64::max);
            outln!(
                "{:<38} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>12.4} {:>12.4}",
                label(&s.analysis),
                a.transmitted_peak_m_s2,
                a.transmitted_rms_m_s2,
                a.max_fast_rms_m_s2,
                a.mtvv_m_s2,
                sc.peak_insertion_loss_db,
                sc.rms_insertion_loss_db,
                sc.fast_insertion_loss_db,
                sc.mtvv_insertion_loss_db,
                1e3 * t.engine_roll.peak_change_rad,
                1e3 * deflection
            );
        }
    }
    if scored
        .iter()
        .any(|s| s.analysis.steady && !s.analysis.octave_bands.is_empty())
    {
        outln!("insertion loss in octave bands (dB):");
        let mut header = format!("{:<38}", "scene");
        for b in &scored[0].analysis.octave_bands {
            header.push_str(&format!(" {:>8}", format!("{} Hz", b.band.nominal_hz)));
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
        let analysis = analyse(&run, crate::study::RPM_BAND_WIDTH);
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
    let scene = crate::load(&args.scene)?;
    check_applies(&baseline, &args.baseline, &args.scene, &scene.model)?;
    // Reproduce the baseline's run: its duration and window.
    let scene = scene.with_duration(baseline.duration_s, baseline.metrics_from_s);
    let run = crate::study::run_model(&args.scene, scene)?;
    let analysis = analyse(&run, crate::study::RPM_BAND_WIDTH);
    let rtol = args.rtol.unwrap_or(baseline.rtol);
    let rows = check(&baseline, &args.baseline, &args.scene, &analysis, rtol)?;
    let failed = rows.iter().filter(|r| !r.pass).count();
    if args.json {
        print_json(&serde_json::json!({ "rtol": rtol, "failed": failed, "rows": rows }))?;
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
