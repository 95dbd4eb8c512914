//! The modal survey of a scene: its natural modes below a frequency with their damping
//! ratios and kinetic energy distributions, near-degenerate groups of modes (averaged, with
//! each member's pattern over the mounts), and the torque roll axis with the mode closest to
//! pure roll about it (docs/physics.md, section 4). `mountsim modes` prints it.

use std::fmt;

use nalgebra::{Unit, Vector3};
use serde::Serialize;

use crate::decoupling::{self, EnergyShares};
use crate::linear::clearance::{closed_stops, ClosedStop};
use crate::linear::{LinearModel, SteadyPoint};
use crate::model::{Model, RotorKind};

/// One mode.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
pub struct EnergyReport {
    /// The engine's x, y, z, rotation about x, y, z.
    pub engine: [f64; 6],
    /// The receiver's (None if fixed).
    pub receiver: Option<[f64; 6]>,
    /// Each mount's chain, in the scene's order.
    pub mounts: Vec<f64>,
}

/// The torque roll axis and the roll mode.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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

impl ModesReport {
    /// The modes of a model below `f_max_hz` with their energy distributions, near-degenerate
    /// groups (relative gap `group_gap`) and the torque roll axis of `torque_axis`.
    pub fn of(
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
        let direction =
            decoupling::torque_roll_axis(&decoupling::engine_inertia_kg_m2(linear), &axis)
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
}

/// A group's averaged distribution back as shares.
fn average_of(g: &GroupReport) -> EnergyShares {
    EnergyShares {
        engine: g.energy.engine,
        receiver: g.energy.receiver,
        mounts: g.energy.mounts.clone(),
    }
}

/// The stops the linear steady state would close anywhere in the scene's own speed range
/// (from its lowest to its highest speed, every 50 rpm and at both ends): the modes are
/// those with every stop open.
pub fn closed_in_operating_range(model: &Model, linear: &LinearModel) -> Vec<ClosedStop> {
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

impl ModesReport {
    /// The table `mountsim modes` prints: the torque roll axis and its roll mode, each
    /// mode's kinetic energy distribution, the groups with their patterns over the mounts,
    /// and, for a model with `viscoelastic` springs, how their fixed points converged.
    pub fn table(&self, viscoelastic: bool) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            let v3 = |v: &[f64; 3]| format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2]);
            let tra = &self.tra;
            writeln!(
                f,
                "torque axis {} ({}); torque roll axis {} through the engine's centre of mass, {:.2} deg from it",
                v3(&tra.torque_axis),
                tra.torque_axis_source,
                v3(&tra.direction),
                tra.angle_from_torque_axis_deg
            )?;
            if let (Some(i), Some(s), Some(a)) =
                (tra.roll_mode, tra.roll_tra_share, tra.roll_axis_angle_deg)
            {
                writeln!(
                    f,
                    "roll mode: #{} at {:.4} Hz, {:.1} % of its kinetic energy is pure TRA roll; its rotation is {:.2} deg from the TRA",
                    i + 1,
                    self.modes[i].frequency_hz,
                    100.0 * s,
                    a
                )?;
            }
            writeln!(f, "kinetic energy, % of each mode's:")?;
            writeln!(
                f,
                "{:>4} {:>12} {:>9} | {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} | {:>5} {:>6} | {:>5}  dominant",
                "#", "f Hz", "zeta", "x", "y", "z", "roll", "pitch", "yaw", "recv", "mounts", "TRA"
            )?;
            for (i, m) in self.modes.iter().enumerate() {
                let e = &m.energy;
                let pc = |x: f64| format!("{:>5.1}", 100.0 * x);
                let receiver: f64 = e.receiver.map_or(0.0, |r| r.iter().sum());
                let engine: Vec<String> = e.engine.iter().map(|x| pc(*x)).collect();
                writeln!(
                    f,
                    "{:>4} {:>12.4} {:>9.5} | {} | {} {:>6.1} | {}  {}",
                    i + 1,
                    m.frequency_hz,
                    m.damping_ratio,
                    engine.join(" "),
                    pc(receiver),
                    100.0 * e.mounts.iter().sum::<f64>(),
                    pc(m.tra_roll_share),
                    if m.group.is_some() {
                        m.dominant.clone()
                    } else {
                        format!("{} {:.0} %", m.dominant, 100.0 * m.share)
                    }
                )?;
            }
            for (g, group) in self.groups.iter().enumerate() {
                let members: Vec<String> =
                    group.modes.iter().map(|i| format!("#{}", i + 1)).collect();
                let per_mount: Vec<String> = self
                    .mount_names
                    .iter()
                    .zip(&group.energy.mounts)
                    .map(|(n, s)| format!("{n} {:.1} %", 100.0 * s))
                    .collect();
                writeln!(
                    f,
                    "group {}: modes {} within {:.3} to {:.3} Hz; averaged over the group, {}; per mount: {}",
                    g + 1,
                    members.join(" "),
                    group.from_hz,
                    group.to_hz,
                    group.dominant,
                    per_mount.join(", ")
                )?;
                for (i, pattern) in group.modes.iter().zip(&group.patterns) {
                    let pattern: Vec<String> = self
                        .mount_names
                        .iter()
                        .zip(pattern)
                        .map(|(n, p)| format!("{n} {p:+.2}"))
                        .collect();
                    writeln!(
                        f,
                        "  #{} {:.4} Hz, mean chain displacement (largest +1): {}",
                        i + 1,
                        self.modes[*i].frequency_hz,
                        pattern.join(", ")
                    )?;
                }
            }
            if viscoelastic {
                writeln!(
                    f,
                    "viscoelastic springs at each mode's own frequency (fixed point f = f_i(K(f)), |df/f| < {:e}): at most {} iterations",
                    crate::linear::MODE_TOLERANCE,
                    self.modes.iter().map(|m| m.iterations).max().unwrap_or(0)
                )?;
            }
            Ok(())
        })
    }
}
