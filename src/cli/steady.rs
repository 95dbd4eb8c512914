//! `mountsim steady` and `mountsim modes`: the scene's frequency-domain twin.

use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;
use nalgebra::{Unit, Vector3};
use serde::Serialize;

use super::output::{outln, print_json, OutputFile};
use crate::decoupling::{self, EnergyShares};
use crate::error::{Error, Result};
use crate::linear::clearance::closed_stops;
use crate::linear::{LinearModel, SteadyPoint};
use crate::metrics::{acceleration_level_db, rms_over_mounts};
use crate::model::{Model, RotorKind};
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
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV: one row per speed (overall, engine, per order and per mount).
    #[arg(long)]
    pub csv: bool,
    /// Also write each mount's transmitted acceleration per order against rpm as UFF
    /// dataset 58 (ASCII order functions, complex); needs --rpm-range.
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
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
    /// Each mount's transmitted acceleration phasor of this order.
    pub mounts: Vec<MountPhasor>,
}

/// One mount's transmitted acceleration phasor `a` of one order: `Re(a e^(i n theta))` is
/// the acceleration, m/s^2.
#[derive(Debug, Serialize)]
pub struct MountPhasor {
    /// Mount name.
    pub name: String,
    /// Re a, m/s^2.
    pub transmitted_re_m_s2: f64,
    /// Im a, m/s^2.
    pub transmitted_im_m_s2: f64,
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
                transmitted_rms_m_s2: rms_over_mounts(
                    o.transmitted_m_s2
                        .iter()
                        .take(n)
                        .map(|a| 0.5 * a.norm_sqr()),
                ),
                mounts: model
                    .mounts
                    .iter()
                    .zip(&o.transmitted_m_s2)
                    .map(|(m, a)| MountPhasor {
                        name: m.name.clone(),
                        transmitted_re_m_s2: a.re,
                        transmitted_im_m_s2: a.im,
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// The steady reports as CSV: one row per speed with the overall, engine and per-order RMS
/// and each mount's transmitted and bottom-force RMS.
fn print_steady_csv(model: &Model, reports: &[SteadyReport]) -> Result<()> {
    let mut header = vec![
        "rpm".to_string(),
        "transmitted_rms_m_s2".into(),
        "engine_rms_m_s2".into(),
    ];
    for o in model.orders() {
        header.push(format!("order_{o}_transmitted_rms_m_s2"));
    }
    for m in &model.mounts {
        header.push(format!("{}_transmitted_rms_m_s2", m.name));
        header.push(format!("{}_bottom_force_rms_n", m.name));
    }
    outln!("{}", header.join(","));
    for r in reports {
        let mut row = vec![
            r.rpm.to_string(),
            r.transmitted_rms_m_s2.to_string(),
            r.engine_rms_m_s2.to_string(),
        ];
        row.extend(r.orders.iter().map(|o| o.transmitted_rms_m_s2.to_string()));
        for m in &r.mounts {
            row.push(m.transmitted_rms_m_s2.to_string());
            row.push(m.bottom_force_rms_n.to_string());
        }
        outln!("{}", row.join(","));
    }
    Ok(())
}

/// Each mount's transmitted acceleration per order against rpm as UFF dataset 58: function
/// type 27 (order function), abscissa rpm, complex ordinates in m/s^2; the mount is the
/// entity, node 2 its receiver end, the direction its axis where that is a coordinate axis.
fn steady_uff(
    scene: &std::path::Path,
    model: &Model,
    reports: &[SteadyReport],
) -> std::result::Result<String, crate::export::uff::UffError> {
    use crate::export::uff::{self, AxisQuantity, Dataset58, Dof, FunctionType, Ordinates};
    let mut datasets = Vec::new();
    for (k, order) in model.orders().iter().enumerate() {
        for (i, m) in model.mounts.iter().enumerate() {
            let d = m.direction.into_inner();
            datasets.push(Dataset58 {
                ids: vec![
                    format!(
                        "mountsim steady: transmitted acceleration, order {order}, mount {}",
                        m.name
                    ),
                    format!(
                        "mount {} ({}), receiver end, along the mount axis",
                        m.name, m.source
                    ),
                    format!("scene {}", scene.display()),
                    format!("order {order}: phasor a, acceleration Re(a exp(i {order} theta))"),
                    format!("mountsim {}", env!("CARGO_PKG_VERSION")),
                ],
                function: FunctionType::OrderFunction,
                response: Dof {
                    entity: m.name.clone(),
                    node: 2,
                    direction: uff::direction_code([d.x, d.y, d.z]),
                },
                reference: Dof::none(),
                abscissa: AxisQuantity::Rpm,
                ordinate: AxisQuantity::Acceleration,
                denominator: AxisQuantity::None,
                x: reports.iter().map(|r| r.rpm).collect(),
                data: Ordinates::Complex(
                    reports
                        .iter()
                        .map(|r| {
                            let p = &r.orders[k].mounts[i];
                            crate::tmm::C64::new(p.transmitted_re_m_s2, p.transmitted_im_m_s2)
                        })
                        .collect(),
                ),
            });
        }
    }
    uff::uff58_text(&datasets)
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

/// The stops the linear steady state would close anywhere in the scene's own speed range
/// (from its lowest to its highest speed, every 50 rpm and at both ends).
fn closed_in_operating_range(
    model: &Model,
    linear: &LinearModel,
) -> Vec<crate::linear::clearance::ClosedStop> {
    if model.mounts.iter().all(|m| m.snubber.is_none()) {
        return Vec::new();
    }
    let (low, high) = model.speed.rpm_range();
    let steps = ((high - low) / 50.0).ceil().max(0.0) as usize;
    let points: Vec<SteadyPoint> = (0..=steps)
        .map(|i| {
            let rpm = if steps == 0 {
                low
            } else {
                low + (high - low) * i as f64 / steps as f64
            };
            linear.steady(model, rpm)
        })
        .collect();
    closed_stops(model, linear, &points)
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
    let uff_file = match &args.uff {
        Some(p) => {
            if rpms.len() < 2 {
                return Err(Error::argument(
                    "--uff",
                    "an order function needs at least two speeds (give --rpm-range FROM:TO:STEP)",
                ));
            }
            if let Some(plot) = &args.plot {
                super::output::check_distinct(&[("--uff", p), ("--plot", plot)])?;
            }
            Some(OutputFile::prepare(p, args.force)?)
        }
        None => None,
    };
    let crate::CheckedScene { model, linear, .. } = crate::load(&args.scene)?;
    let points: Vec<SteadyPoint> = rpms.iter().map(|&r| linear.steady(&model, r)).collect();
    let closed = closed_stops(&model, &linear, &points);
    for c in &closed {
        eprintln!("warning: {}: {}", args.scene.display(), c.describe());
    }
    let reports: Vec<SteadyReport> = points.iter().map(|p| report(&model, p)).collect();
    if let Some(file) = plot_file {
        let mut series = vec![FrfSeries {
            label: "all orders".into(),
            points: reports
                .iter()
                .map(|r| (r.rpm, acceleration_level_db(r.transmitted_rms_m_s2)))
                .collect(),
            dashed: false,
        }];
        for (k, o) in model.orders().iter().enumerate() {
            series.push(FrfSeries {
                label: format!("order {o}"),
                points: reports
                    .iter()
                    .map(|r| {
                        (
                            r.rpm,
                            acceleration_level_db(r.orders[k].transmitted_rms_m_s2),
                        )
                    })
                    .collect(),
                dashed: true,
            });
        }
        plot::curves(
            file.partial_path(),
            "transmitted acceleration level",
            "crank speed (rpm)",
            "level (dB re 1e-6 m/s^2)",
            &series,
        )
        .map_err(|reason| file.error(reason))?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(file) = uff_file {
        let text = steady_uff(&args.scene, &model, &reports).map_err(|e| file.error(e))?;
        file.write_all(text.as_bytes())?;
        let path = file.commit()?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        if closed.is_empty() {
            print_json(&serde_json::json!({ "points": reports }))?;
        } else {
            print_json(&serde_json::json!({ "points": reports, "closed_snubbers": closed }))?;
        }
    } else if args.csv {
        print_steady_csv(&model, &reports)?;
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
    /// The torque axis X,Y,Z (engine frame) whose torque roll axis is reported. Default: the
    /// axis of the scene's torques, else of its rotating rotors (the crank axis), else x.
    #[arg(long, value_name = "X,Y,Z")]
    pub torque_axis: Option<AxisArg>,
    /// Modes within this many percent of their neighbour's frequency are reported as a group.
    #[arg(long, value_name = "PERCENT", default_value_t = 1.0)]
    pub group_within_percent: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `--torque-axis X,Y,Z`: a non-zero direction, normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisArg(pub Unit<Vector3<f64>>);

impl FromStr for AxisArg {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let parts: Vec<&str> = s.split(',').collect();
        if parts.len() != 3 {
            return Err(format!("expected X,Y,Z (got \"{s}\")"));
        }
        let mut v = Vector3::zeros();
        for (i, p) in parts.iter().enumerate() {
            v[i] = p
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("\"{p}\" is not a finite number"))?;
        }
        Unit::try_new(v, 1e-12)
            .map(AxisArg)
            .ok_or_else(|| format!("the axis \"{s}\" has no direction"))
    }
}

/// One mode.
#[derive(Debug, Serialize)]
pub struct ModeReport {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// The coordinate holding the largest share of the kinetic energy (for a mode of a
    /// near-degenerate group, the group's description).
    pub dominant: String,
    /// Its share (0..1; for a group member, the group's largest share per mode).
    pub share: f64,
    /// The kinetic energy distribution (shares adding up to one).
    pub energy: EnergyReport,
    /// The fraction of the mode's kinetic energy that is pure roll about the torque roll axis
    /// (0..1).
    pub tra_roll_share: f64,
    /// The index of its near-degenerate group in `groups`, if it is in one.
    pub group: Option<usize>,
    /// Fixed-point iterations at the mode's own frequency (0 without viscoelastic springs).
    pub iterations: usize,
}

/// A mode's kinetic energy distribution, as reported.
#[derive(Debug, Serialize)]
pub struct EnergyReport {
    /// The engine's x, y, z, rotation about x, y, z.
    pub engine: [f64; 6],
    /// The receiver's (None if fixed).
    pub receiver: Option<[f64; 6]>,
    /// Each mount's chain, in the scene's order.
    pub mounts: Vec<f64>,
}

/// The torque roll axis and the roll mode.
#[derive(Debug, Serialize)]
pub struct TraReport {
    /// The torque axis, unit, engine frame.
    pub torque_axis: [f64; 3],
    /// Where the torque axis came from.
    pub torque_axis_source: String,
    /// The torque roll axis, unit, through the engine's centre of mass.
    pub direction: [f64; 3],
    /// Its angle from the torque axis, degrees.
    pub angle_from_torque_axis_deg: f64,
    /// The roll mode: the mode of largest `tra_roll_share` (index into `modes`).
    pub roll_mode: Option<usize>,
    /// Its frequency, Hz.
    pub roll_frequency_hz: Option<f64>,
    /// Its TRA roll share (1 is pure TRA roll).
    pub roll_tra_share: Option<f64>,
    /// The angle between its rotation vector and the torque roll axis, degrees.
    pub roll_axis_angle_deg: Option<f64>,
}

/// A group of near-degenerate modes.
#[derive(Debug, Serialize)]
pub struct GroupReport {
    /// Indices into `modes`.
    pub modes: Vec<usize>,
    /// Lowest and highest frequency, Hz.
    pub from_hz: f64,
    /// Highest frequency, Hz.
    pub to_hz: f64,
    /// The group's kinetic energy distribution: its members' shares averaged.
    pub energy: EnergyReport,
    /// The coordinate holding the largest share of the group's energy.
    pub dominant: String,
    /// Each member's pattern: each mount's signed mean chain displacement, largest +1.
    pub patterns: Vec<Vec<f64>>,
}

/// What `mountsim modes` reports.
#[derive(Debug, Serialize)]
pub struct ModesReport {
    /// The modes, ascending.
    pub modes: Vec<ModeReport>,
    /// The near-degenerate groups.
    pub groups: Vec<GroupReport>,
    /// The torque roll axis.
    pub tra: TraReport,
    /// The mount names, in the order of the energy and pattern lists.
    pub mount_names: Vec<String>,
}

/// The names of the body DOFs.
const BODY_DOFS: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// The largest share of a distribution and its coordinate's name.
fn dominant_of(model: &Model, shares: &EnergyShares) -> (String, f64) {
    let mut named: Vec<(String, f64)> = Vec::new();
    for (i, s) in shares.bodies().into_iter().enumerate() {
        let body = if i < 6 { "engine" } else { "receiver" };
        named.push((format!("{body} {}", BODY_DOFS[i % 6]), s));
    }
    for (m, s) in model.mounts.iter().zip(&shares.mounts) {
        named.push((format!("mount {} surge", m.name), *s));
    }
    named
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or(("none".into(), 0.0))
}

/// What a group's averaged distribution is mostly: the mounts' surge when the chains hold
/// most of it (the energy spreads over the mounts in such a group), else its dominant
/// coordinate.
fn group_label(model: &Model, average: &EnergyShares) -> (String, f64) {
    let chains = average.mounts_total();
    if chains > 0.5 {
        ("surge of the mounts".into(), chains)
    } else {
        dominant_of(model, average)
    }
}

fn energy_report(shares: &EnergyShares) -> EnergyReport {
    EnergyReport {
        engine: shares.engine,
        receiver: shares.receiver,
        mounts: shares.mounts.clone(),
    }
}

/// The torque axis of a scene: the common axis of its torque entries, else of its rotating
/// rotors (the crank axis), else x; and where it came from.
pub fn scene_torque_axis(model: &Model) -> (Unit<Vector3<f64>>, String) {
    if let Some(first) = model.torques.first() {
        if model
            .torques
            .iter()
            .all(|t| decoupling::axis_angle_deg(&t.axis, &first.axis) < 1e-9)
        {
            return (first.axis, "the scene's torque axis".into());
        }
    }
    let mut axes = model.rotors.iter().filter_map(|r| match &r.kind {
        RotorKind::Rotating { axis, .. } => Some(*axis),
        _ => None,
    });
    if let Some(first) = axes.next() {
        if axes.all(|a| decoupling::axis_angle_deg(&a, &first) < 1e-9) {
            return (first, "the crank axis: the rotating rotors' axis".into());
        }
    }
    (
        Vector3::x_axis(),
        "x: the scene has no single crank axis".into(),
    )
}

/// The modes of a model below `f_max_hz` with their energy distributions, near-degenerate
/// groups (relative gap `group_gap`) and the torque roll axis of `torque_axis`.
pub fn modes(
    model: &Model,
    linear: &LinearModel,
    f_max_hz: f64,
    torque_axis: (Unit<Vector3<f64>>, String),
    group_gap: f64,
) -> ModesReport {
    let found = linear.modes_below(f_max_hz);
    let (axis, source) = torque_axis;
    let shares: Vec<EnergyShares> = found
        .iter()
        .map(|m| decoupling::kinetic_energy_shares(linear, &m.2))
        .collect();
    let tra_shares: Vec<f64> = found
        .iter()
        .map(|m| decoupling::tra_roll_share(linear, &m.2, &axis))
        .collect();
    let frequencies: Vec<f64> = found.iter().map(|m| m.0).collect();
    let ranges = decoupling::near_degenerate_groups(&frequencies, group_gap);
    let mut groups = Vec::new();
    let mut group_of = vec![None; found.len()];
    for (g, range) in ranges.iter().enumerate() {
        let count = range.len() as f64;
        let mean = |f: &dyn Fn(&EnergyShares) -> Vec<f64>| -> Vec<f64> {
            let mut sum = vec![0.0; f(&shares[range.start]).len()];
            for s in &shares[range.clone()] {
                for (a, b) in sum.iter_mut().zip(f(s)) {
                    *a += b / count;
                }
            }
            sum
        };
        let engine = mean(&|s| s.engine.to_vec());
        let average = EnergyShares {
            engine: std::array::from_fn(|i| engine[i]),
            receiver: shares[range.start].receiver.map(|_| {
                let r = mean(&|s| s.receiver.map_or(vec![0.0; 6], |r| r.to_vec()));
                std::array::from_fn(|i| r[i])
            }),
            mounts: mean(&|s| s.mounts.clone()),
        };
        for i in range.clone() {
            group_of[i] = Some(g);
        }
        groups.push(GroupReport {
            modes: range.clone().collect(),
            from_hz: frequencies[range.start],
            to_hz: frequencies[range.end - 1],
            dominant: group_label(model, &average).0,
            energy: energy_report(&average),
            patterns: found[range.clone()]
                .iter()
                .map(|m| decoupling::mount_pattern(linear, &m.2))
                .collect(),
        });
    }
    let list: Vec<ModeReport> = found
        .iter()
        .enumerate()
        .map(|(i, (f, zeta, _, iterations))| {
            let (dominant, share) = match group_of[i] {
                Some(g) => {
                    let (name, share) = group_label(model, &average_of(&groups[g]));
                    (
                        format!("group {}: {name} {:.0} %", g + 1, 100.0 * share),
                        share,
                    )
                }
                None => dominant_of(model, &shares[i]),
            };
            ModeReport {
                frequency_hz: *f,
                damping_ratio: *zeta,
                dominant,
                share,
                energy: energy_report(&shares[i]),
                tra_roll_share: tra_shares[i],
                group: group_of[i],
                iterations: *iterations,
            }
        })
        .collect();
    let direction = decoupling::torque_roll_axis(&decoupling::engine_inertia_kg_m2(linear), &axis)
        .unwrap_or(axis);
    let roll = tra_shares
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i);
    let tra = TraReport {
        torque_axis: [axis.x, axis.y, axis.z],
        torque_axis_source: source,
        direction: [direction.x, direction.y, direction.z],
        angle_from_torque_axis_deg: decoupling::axis_angle_deg(&direction, &axis),
        roll_mode: roll,
        roll_frequency_hz: roll.map(|i| frequencies[i]),
        roll_tra_share: roll.map(|i| tra_shares[i]),
        roll_axis_angle_deg: roll.map(|i| {
            decoupling::axis_angle_deg(&decoupling::engine_rotation(&found[i].2), &direction)
        }),
    };
    ModesReport {
        modes: list,
        groups,
        tra,
        mount_names: model.mounts.iter().map(|m| m.name.clone()).collect(),
    }
}

/// A group's averaged distribution back as shares.
fn average_of(g: &GroupReport) -> EnergyShares {
    EnergyShares {
        engine: g.energy.engine,
        receiver: g.energy.receiver,
        mounts: g.energy.mounts.clone(),
    }
}

/// Runs `mountsim modes`.
pub fn run_modes(args: &ModesArgs) -> Result<()> {
    if !(args.group_within_percent.is_finite() && args.group_within_percent >= 0.0) {
        return Err(Error::argument(
            "--group-within-percent",
            format!(
                "must be finite and not negative (got {})",
                args.group_within_percent
            ),
        ));
    }
    let crate::CheckedScene { model, linear, .. } = crate::load(&args.scene)?;
    for c in closed_in_operating_range(&model, &linear) {
        eprintln!(
            "warning: {}: {} (the modes are those with every stop open)",
            args.scene.display(),
            c.describe()
        );
    }
    let axis = match args.torque_axis {
        Some(AxisArg(a)) => (a, "--torque-axis".to_string()),
        None => scene_torque_axis(&model),
    };
    let report = modes(
        &model,
        &linear,
        args.f_max,
        axis,
        args.group_within_percent / 100.0,
    );
    let viscoelastic = !linear.viscoelastic.is_empty();
    if args.json {
        return print_json(&report);
    }
    let v3 = |v: &[f64; 3]| format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2]);
    let tra = &report.tra;
    outln!(
        "torque axis {} ({}); torque roll axis {} through the engine's centre of mass, {:.2} deg from it",
        v3(&tra.torque_axis),
        tra.torque_axis_source,
        v3(&tra.direction),
        tra.angle_from_torque_axis_deg
    );
    if let (Some(i), Some(s), Some(a)) =
        (tra.roll_mode, tra.roll_tra_share, tra.roll_axis_angle_deg)
    {
        outln!(
            "roll mode: #{} at {:.4} Hz, {:.1} % of its kinetic energy is pure TRA roll; its rotation is {:.2} deg from the TRA",
            i + 1,
            report.modes[i].frequency_hz,
            100.0 * s,
            a
        );
    }
    outln!("kinetic energy, % of each mode's:");
    outln!(
        "{:>4} {:>12} {:>9} | {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>5} {:>6} | {:>5}  dominant",
        "#",
        "f Hz",
        "zeta",
        "x",
        "y",
        "z",
        "roll",
        "pitch",
        "yaw",
        "recv",
        "mounts",
        "TRA"
    );
    for (i, m) in report.modes.iter().enumerate() {
        let e = &m.energy;
        let pc = |x: f64| format!("{:>5.1}", 100.0 * x);
        let receiver: f64 = e.receiver.map_or(0.0, |r| r.iter().sum());
        outln!(
            "{:>4} {:>12.4} {:>9.5} | {} {} {} {} {} {} | {} {:>6.1} | {}  {}",
            i + 1,
            m.frequency_hz,
            m.damping_ratio,
            pc(e.engine[0]),
            pc(e.engine[1]),
            pc(e.engine[2]),
            pc(e.engine[3]),
            pc(e.engine[4]),
            pc(e.engine[5]),
            pc(receiver),
            100.0 * e.mounts.iter().sum::<f64>(),
            pc(m.tra_roll_share),
            if m.group.is_some() {
                m.dominant.clone()
            } else {
                format!("{} {:.0} %", m.dominant, 100.0 * m.share)
            }
        );
    }
    for (g, group) in report.groups.iter().enumerate() {
        let members: Vec<String> = group.modes.iter().map(|i| format!("#{}", i + 1)).collect();
        outln!(
            "group {}: modes {} within {:.3} to {:.3} Hz; averaged over the group, {}; per mount: {}",
            g + 1,
            members.join(" "),
            group.from_hz,
            group.to_hz,
            group.dominant,
            report
                .mount_names
                .iter()
                .zip(&group.energy.mounts)
                .map(|(n, s)| format!("{n} {:.1} %", 100.0 * s))
                .collect::<Vec<_>>()
                .join(", ")
        );
        for (i, pattern) in group.modes.iter().zip(&group.patterns) {
            outln!(
                "  #{} {:.4} Hz, mean chain displacement (largest +1): {}",
                i + 1,
                report.modes[*i].frequency_hz,
                report
                    .mount_names
                    .iter()
                    .zip(pattern)
                    .map(|(n, p)| format!("{n} {p:+.2}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    if viscoelastic {
        outln!(
            "viscoelastic springs at each mode's own frequency (fixed point f = f_i(K(f)), |df/f| < {:e}): at most {} iterations",
            crate::linear::MODE_TOLERANCE,
            report.modes.iter().map(|m| m.iterations).max().unwrap_or(0)
        );
    }
    Ok(())
}
