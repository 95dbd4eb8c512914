//! `mountsim steady` and `mountsim modes`: the scene's frequency-domain twin.

use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use super::output::{outln, print_json, OutputFile};
use crate::error::{Error, Result};
use crate::linear::{LinearModel, SteadyPoint};
use crate::model::Model;
use crate::plot::{self, FrfSeries};

/// Arguments of `mountsim steady`.
#[derive(Debug, Args)]
pub struct SteadyArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// One speed, rpm.
    #[arg(long, value_name = "RPM", conflicts_with = "rpm_range")]
    pub rpm: Option<f64>,
    /// A sweep FROM:TO:STEP, rpm.
    #[arg(long, value_name = "FROM:TO:STEP")]
    pub rpm_range: Option<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Plot the transmitted RMS against rpm (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// One mount at one speed.
#[derive(Debug, Serialize)]
pub struct MountRms {
    /// Mount name.
    pub name: String,
    /// Transmitted acceleration RMS, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Dynamic bottom-force RMS, N.
    pub bottom_force_rms_n: f64,
}

/// One order at one speed.
#[derive(Debug, Serialize)]
pub struct OrderRms {
    /// The order.
    pub order: f64,
    /// Its frequency, Hz.
    pub frequency_hz: f64,
    /// Transmitted RMS over all mounts of this order alone, m/s^2.
    pub transmitted_rms_m_s2: f64,
}

/// One speed.
#[derive(Debug, Serialize)]
pub struct SteadyReport {
    /// rpm.
    pub rpm: f64,
    /// Over all mounts and orders, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Engine acceleration RMS, m/s^2.
    pub engine_rms_m_s2: f64,
    /// Per mount.
    pub mounts: Vec<MountRms>,
    /// Per order.
    pub orders: Vec<OrderRms>,
}

/// Summarises a steady point.
pub fn report(model: &Model, p: &SteadyPoint) -> SteadyReport {
    let n = model.mounts.len();
    SteadyReport {
        rpm: p.rpm,
        transmitted_rms_m_s2: p.overall_transmitted_rms_m_s2(n),
        engine_rms_m_s2: p.engine_rms_m_s2(),
        mounts: model
            .mounts
            .iter()
            .enumerate()
            .map(|(i, m)| MountRms {
                name: m.name.clone(),
                transmitted_rms_m_s2: p.transmitted_rms_m_s2(i),
                bottom_force_rms_n: p.bottom_force_rms_n(i),
            })
            .collect(),
        orders: p
            .orders
            .iter()
            .map(|o| OrderRms {
                order: o.order,
                frequency_hz: o.frequency_hz,
                transmitted_rms_m_s2: (o
                    .transmitted_m_s2
                    .iter()
                    .map(|a| 0.5 * a.norm_sqr())
                    .sum::<f64>()
                    / n as f64)
                    .sqrt(),
            })
            .collect(),
    }
}

/// Parses `FROM:TO:STEP` into the list of speeds.
pub fn parse_rpm_range(s: &str) -> Result<Vec<f64>> {
    let bad = |reason: String| Error::argument("--rpm-range", reason);
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(bad(format!("expected FROM:TO:STEP (got \"{s}\")")));
    }
    let mut v = [0.0f64; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .trim()
            .parse()
            .map_err(|_| bad(format!("\"{p}\" is not a number")))?;
        if !v[i].is_finite() || v[i] < 0.0 {
            return Err(bad(format!("\"{p}\" must be finite and not negative")));
        }
    }
    let [from, to, step] = v;
    if to < from {
        return Err(bad(format!("TO ({to}) is below FROM ({from})")));
    }
    if step <= 0.0 {
        return Err(bad("STEP must be positive".into()));
    }
    // Counted in floating point first: a huge count must not overflow the integer.
    let count = ((to - from) / step + 1e-9).floor() + 1.0;
    if count > 1.0e7 {
        return Err(bad(format!("{count:.3e} points is too many (at most 1e7)")));
    }
    let n = count as usize - 1;
    Ok((0..=n).map(|i| from + step * i as f64).collect())
}

/// Runs `mountsim steady`.
pub fn run(args: &SteadyArgs) -> Result<()> {
    let rpms = match (&args.rpm, &args.rpm_range) {
        (Some(r), None) => {
            if !(r.is_finite() && *r >= 0.0) {
                return Err(Error::argument(
                    "--rpm",
                    format!("must be finite and not negative (got {r})"),
                ));
            }
            vec![*r]
        }
        (None, Some(s)) => parse_rpm_range(s)?,
        _ => {
            return Err(Error::argument(
                "--rpm",
                "give --rpm RPM or --rpm-range FROM:TO:STEP",
            ))
        }
    };
    let plot_file = match &args.plot {
        Some(p) => Some(OutputFile::prepare_plot(p, args.force, "--plot")?),
        None => None,
    };
    let (model, _) = crate::load_scene(&args.scene)?;
    let linear = LinearModel::assemble(&model);
    let reports: Vec<SteadyReport> = rpms
        .iter()
        .map(|&r| report(&model, &linear.steady(&model, r)))
        .collect();
    if let Some(file) = plot_file {
        let mut series = vec![FrfSeries {
            label: "all orders".into(),
            points: reports
                .iter()
                .map(|r| (r.rpm, 20.0 * r.transmitted_rms_m_s2.log10()))
                .collect(),
            dashed: false,
        }];
        for (k, o) in model.orders().iter().enumerate() {
            series.push(FrfSeries {
                label: format!("order {o}"),
                points: reports
                    .iter()
                    .map(|r| (r.rpm, 20.0 * r.orders[k].transmitted_rms_m_s2.log10()))
                    .collect(),
                dashed: true,
            });
        }
        plot::curves(
            file.partial_path(),
            "transmitted acceleration RMS (dB re 1 m/s^2)",
            "crank speed (rpm)",
            "dB re 1 m/s^2",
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
        print_json(&serde_json::json!({ "points": reports }))?;
    } else {
        let orders = model.orders();
        let mut header = format!("{:>8} {:>14}", "rpm", "RMS m/s^2");
        for o in &orders {
            header.push_str(&format!(" {:>14}", format!("order {o}")));
        }
        outln!("{header}");
        for r in &reports {
            let mut row = format!("{:>8.1} {:>14.6e}", r.rpm, r.transmitted_rms_m_s2);
            for o in &r.orders {
                row.push_str(&format!(" {:>14.6e}", o.transmitted_rms_m_s2));
            }
            outln!("{row}");
        }
    }
    Ok(())
}

/// Arguments of `mountsim modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Only modes below this frequency, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 2000.0)]
    pub f_max: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// One mode.
#[derive(Debug, Serialize)]
pub struct ModeReport {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// The motion holding the largest share of the kinetic energy, and its share.
    pub dominant: String,
    /// Its share (0..1).
    pub share: f64,
    /// Fixed-point iterations at the mode's own frequency (0 without viscoelastic springs).
    pub iterations: usize,
}

/// The names of the body DOFs.
const BODY_DOFS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The modes of a model with their dominant motions.
pub fn modes(model: &Model, linear: &LinearModel, f_max_hz: f64) -> Vec<ModeReport> {
    linear
        .modes_below(f_max_hz)
        .into_iter()
        .map(|(f, zeta, phi, iterations)| {
            let m_phi = &linear.mass * &phi;
            let total: f64 = phi.dot(&m_phi);
            let mut shares: Vec<(String, f64)> = Vec::new();
            for i in 0..linear.dofs.bodies() {
                let body = if i < 6 { "engine" } else { "receiver" };
                shares.push((
                    format!("{body} {}", BODY_DOFS[i % 6]),
                    phi[i] * m_phi[i] / total,
                ));
            }
            for (k, m) in model.mounts.iter().enumerate() {
                let s = linear.dofs.chain_start[k];
                let e: f64 = (s..s + linear.dofs.chain_len[k])
                    .map(|i| phi[i] * m_phi[i])
                    .sum();
                shares.push((format!("mount {} surge", m.name), e / total));
            }
            let (dominant, share) = shares
                .into_iter()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or(("none".into(), 0.0));
            ModeReport {
                frequency_hz: f,
                damping_ratio: zeta,
                dominant,
                share,
                iterations,
            }
        })
        .collect()
}

/// Runs `mountsim modes`.
pub fn run_modes(args: &ModesArgs) -> Result<()> {
    let (model, _) = crate::load_scene(&args.scene)?;
    let linear = LinearModel::assemble(&model);
    let list = modes(&model, &linear, args.f_max);
    let viscoelastic = !linear.viscoelastic.is_empty();
    if args.json {
        print_json(&serde_json::json!({ "modes": list }))?;
    } else {
        outln!("{:>4} {:>12} {:>10}  dominant motion", "#", "f Hz", "zeta");
        for (i, m) in list.iter().enumerate() {
            outln!(
                "{:>4} {:>12.4} {:>10.5}  {} {:.0} %",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.dominant,
                100.0 * m.share
            );
        }
        if viscoelastic {
            outln!(
                "viscoelastic springs at each mode's own frequency (fixed point f = f_i(K(f)), |df/f| < {:e}): at most {} iterations",
                crate::linear::MODE_TOLERANCE,
                list.iter().map(|m| m.iterations).max().unwrap_or(0)
            );
        }
    }
    Ok(())
}
