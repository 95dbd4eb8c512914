//! Whether the linear answer stays clear of the snubbers (docs/physics.md, section 12).
//!
//! `steady` and `modes` are linear: they know nothing of a stop that closes. The gaps are
//! measured from the static balance, where every stop is open. At a speed `rpm` the mount's
//! compression moves from there by the static deflection `c_s` under the change of the mean
//! crank torque since the start of the run (`K c_s = delta f`, solved with the linear
//! stiffness about the balance) and oscillates about it by the orders. A stop stays open in
//! the steady state if `c_s + sum_n |C_n|` (`C_n` the compression phasor of order `n`) stays
//! within the compression gap and `-(c_s - sum_n |C_n|)` within the rebound gap. The sum of
//! the amplitudes bounds the peak of any sum of harmonics, so a scene this check passes
//! never closes a stop in its linear steady state; one it flags may, at some phase of the
//! orders.
//!
//! A mean torque given against time (`mean.time_table`) has no single value at a speed: the
//! check takes the worst case over the table. `c_s` is linear in the mean moment, and the
//! moment is piecewise linear in time between the table's rows, so its extremes over the run
//! are at the rows (and at `t = 0` and the run's end): `c_s` is evaluated at each of those
//! instants, and the largest is taken towards the compression stop, the least towards the
//! rebound stop. Each entry's factor (its active interval and load step) is taken at
//! `t = 0`, as the steady solve takes it.

use nalgebra::DVector;

use crate::linear::{LinearModel, SteadyPoint};
use crate::model::{MeanTorque, Model};
use crate::mount::ContactSide;

/// A stop the linear steady state would close.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ClosedStop {
    /// The mount's name.
    pub mount: String,
    /// The mount's index in the scene.
    pub mount_index: usize,
    /// Which stop.
    pub side: ContactSide,
    /// The speeds at which it closes: the lowest and highest of those checked, rpm.
    pub rpm_range: [f64; 2],
    /// The farthest reach from the static balance towards the stop over those speeds,
    /// `c_s + sum |C_n|` (compression) or `-(c_s - sum |C_n|)` (rebound), m.
    pub reach_m: f64,
    /// The stop's gap, m.
    pub gap_m: f64,
    /// The static deflection `c_s` at the speed of the farthest reach, m (with a mean torque
    /// against time, the worst over the run towards this stop).
    pub static_deflection_m: f64,
}

impl ClosedStop {
    /// A sentence for a warning, naming the scene's field.
    pub fn describe(&self) -> String {
        let side = self.side.name();
        format!(
            "mounts[{}].snubber.{side}_gap_m: mount {}: the linear steady state reaches {:.4e} m towards the {side} stop (a static deflection of {:.4e} m under the mean torque plus the orders' amplitudes) against a gap of {:.4e} m at {:.0} to {:.0} rpm; the stop would close there, which a linear answer ignores: run the scene in the time domain",
            self.mount_index,
            self.mount,
            self.reach_m,
            self.static_deflection_m,
            self.gap_m,
            self.rpm_range[0],
            self.rpm_range[1]
        )
    }
}

/// The instants at which [`static_deflection_range_m`] evaluates the mean torques: `t = 0`,
/// the run's end, and every row of a mean torque given against time inside the run.
fn mean_torque_instants_s(model: &Model) -> Vec<f64> {
    let end = model.time.duration_s;
    let mut instants = vec![0.0, end];
    for q in &model.torques {
        if let Some(MeanTorque::AgainstTime(table)) = &q.mean {
            instants.extend(table.keys().iter().copied().filter(|&t| t > 0.0 && t < end));
        }
    }
    instants.sort_by(f64::total_cmp);
    instants.dedup();
    instants
}

/// Each mount's static deflection from the balance at `rpm`, m: the compression under the
/// change of the mean crank torques' reaction from the balance (time 0, the speed there) to
/// the mean at `rpm` and time `t_s`, by the linear stiffness about the balance, with each
/// entry's factor at `t = 0`. Zero without a mean torque that changes.
pub fn static_deflections_m(model: &Model, linear: &LinearModel, rpm: f64, t_s: f64) -> Vec<f64> {
    let zero = vec![0.0; model.mounts.len()];
    let now: nalgebra::Vector3<f64> = model
        .torques
        .iter()
        .map(|q| {
            -q.axis.into_inner()
                * (q.factor_at(0.0) * q.mean.as_ref().map_or(0.0, |m| m.at(t_s, rpm)))
        })
        .sum();
    let mut moment = now - model.static_engine_torque_n_m();
    if moment.norm() == 0.0 {
        return zero;
    }
    if let Some(turn) = &linear.engine_rotation {
        moment = turn * moment;
    }
    let mut f = DVector::zeros(linear.dofs.total);
    for i in 0..3 {
        f[3 + i] = moment[i];
    }
    let Some(q) = linear.stiffness.clone().lu().solve(&f) else {
        return zero;
    };
    linear
        .mounts
        .iter()
        .map(|maps| {
            let top: f64 = (0..6).map(|i| maps.engine_axial[i] * q[i]).sum();
            let bottom: f64 = maps
                .receiver_axial
                .map_or(0.0, |r| (0..6).map(|i| r[i] * q[6 + i]).sum());
            top - bottom
        })
        .collect()
}

/// Each mount's least and largest static deflection at `rpm` over the run, `[min, max]`, m:
/// [`static_deflections_m`] at the instants a mean torque against time can reach its
/// extremes (the module documentation).
pub fn static_deflection_range_m(model: &Model, linear: &LinearModel, rpm: f64) -> Vec<[f64; 2]> {
    let mut range = vec![[f64::INFINITY, f64::NEG_INFINITY]; model.mounts.len()];
    for t in mean_torque_instants_s(model) {
        for (r, c) in range
            .iter_mut()
            .zip(static_deflections_m(model, linear, rpm, t))
        {
            r[0] = r[0].min(c);
            r[1] = r[1].max(c);
        }
    }
    range
}

/// The stops of `model` that its linear steady states `points` (of `linear`, about the
/// static balance) would close, one entry per mount and side, over the speeds that close it.
pub fn closed_stops(
    model: &Model,
    linear: &LinearModel,
    points: &[SteadyPoint],
) -> Vec<ClosedStop> {
    let mut found: Vec<ClosedStop> = Vec::new();
    if model.mounts.iter().all(|m| m.snubber.is_none()) {
        return found;
    }
    for p in points {
        let statics = static_deflection_range_m(model, linear, p.rpm);
        for (mi, m) in model.mounts.iter().enumerate() {
            let Some(snubber) = &m.snubber else { continue };
            let amplitude: f64 = p.orders.iter().map(|o| o.compression_m[mi].norm()).sum();
            for side in [ContactSide::Compression, ContactSide::Rebound] {
                let Some(gap) = snubber.gap_m(side) else {
                    continue;
                };
                let (c0, reach) = match side {
                    ContactSide::Compression => (statics[mi][1], statics[mi][1] + amplitude),
                    ContactSide::Rebound => (statics[mi][0], -(statics[mi][0] - amplitude)),
                };
                if reach <= gap {
                    continue;
                }
                match found
                    .iter_mut()
                    .find(|f| f.mount_index == mi && f.side == side)
                {
                    Some(f) => {
                        f.rpm_range[0] = f.rpm_range[0].min(p.rpm);
                        f.rpm_range[1] = f.rpm_range[1].max(p.rpm);
                        if reach > f.reach_m {
                            f.reach_m = reach;
                            f.static_deflection_m = c0;
                        }
                    }
                    None => found.push(ClosedStop {
                        mount: m.name.clone(),
                        mount_index: mi,
                        side,
                        rpm_range: [p.rpm, p.rpm],
                        reach_m: reach,
                        gap_m: gap,
                        static_deflection_m: c0,
                    }),
                }
            }
        }
    }
    found
}
