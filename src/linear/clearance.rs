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

use nalgebra::DVector;

use crate::linear::{LinearModel, SteadyPoint};
use crate::model::Model;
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
    /// The static deflection `c_s` at the speed of the farthest reach, m.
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

/// Each mount's static deflection from the balance at `rpm`, m: the compression under the
/// change of the mean crank torques' reaction from the start of the run (time 0, the speed
/// there) to `rpm`, by the linear stiffness about the balance. Zero without a mean torque
/// that changes with speed.
pub fn static_deflections_m(model: &Model, linear: &LinearModel, rpm: f64) -> Vec<f64> {
    let zero = vec![0.0; model.mounts.len()];
    let now: nalgebra::Vector3<f64> = model
        .torques
        .iter()
        .map(|q| q.mean_block_moment_n_m(0.0, rpm))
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
        let statics = static_deflections_m(model, linear, p.rpm);
        for (mi, m) in model.mounts.iter().enumerate() {
            let Some(snubber) = &m.snubber else { continue };
            let c0 = statics[mi];
            let amplitude: f64 = p.orders.iter().map(|o| o.compression_m[mi].norm()).sum();
            for side in [ContactSide::Compression, ContactSide::Rebound] {
                let Some(gap) = snubber.gap_m(side) else {
                    continue;
                };
                let reach = match side {
                    ContactSide::Compression => c0 + amplitude,
                    ContactSide::Rebound => -(c0 - amplitude),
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
