//! Torque excitation: the engine's crank torque about an axis and its reaction on the block
//! (docs/physics.md, section 11).
//!
//! The crank torque of a torque entry is `T(t) = T_mean + sum_n A_n cos(n theta + phi_n)`
//! about its unit axis `a` (engine frame, right-handed), with `theta` the crank angle. The mean
//! `T_mean` is a constant, a table against rpm, or a table against time; each order's
//! `(A_n, phi_n)` is constant or a table against rpm. The block feels the reaction
//! `-T(t) a`, a pure moment (no force), whatever the point of action.
//!
//! Tables are piecewise linear and constant outside their range. A tabulated order
//! interpolates its complex amplitude `A e^(i phi)`, so the phase needs no unwrapping and the
//! amplitude stays continuous.
//!
//! For the steady solve at crank speed `omega` (crank angle `theta_0 + omega t`), order `n`
//! moves the block with the moment phasor `M_hat = -A_n e^(i (n theta_0 + phi_n)) a`:
//! `M(t) = Re(M_hat e^(i n omega t))`. The static equilibrium carries the mean torque's
//! reaction `-T_mean a` at the start of the run (time 0, the speed there).

use nalgebra::{Unit, Vector3};
use num_complex::Complex64;

/// A piecewise-linear table `x -> y`, `x` strictly increasing, constant outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    x: Vec<f64>,
    y: Vec<Complex64>,
}

impl Table {
    /// A table through `(x, y)` points, `x` strictly increasing and at least one point
    /// (checked by the caller).
    pub fn new(points: Vec<(f64, Complex64)>) -> Table {
        let (x, y) = points.into_iter().unzip();
        Table { x, y }
    }

    /// The value at `x`.
    pub fn at(&self, x: f64) -> Complex64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let i = self.x.partition_point(|&k| k <= x) - 1;
        let s = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        self.y[i] + (self.y[i + 1] - self.y[i]) * s
    }

    /// The value at `x` of a real table.
    pub fn real_at(&self, x: f64) -> f64 {
        self.at(x).re
    }
}

/// The mean crank torque of a torque entry.
#[derive(Debug, Clone, PartialEq)]
pub enum MeanTorque {
    /// Against crank speed, rpm -> N m.
    AgainstRpm(Table),
    /// Against time, s -> N m.
    AgainstTime(Table),
}

impl MeanTorque {
    /// The mean torque, N m, at time `t_s` and speed `rpm`.
    pub fn at(&self, t_s: f64, rpm: f64) -> f64 {
        match self {
            MeanTorque::AgainstRpm(t) => t.real_at(rpm),
            MeanTorque::AgainstTime(t) => t.real_at(t_s),
        }
    }
}

/// One harmonic order of a crank torque: its complex amplitude `A e^(i phi)` against rpm, N m.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueOrder {
    /// The order n (multiples of the crank speed), positive.
    pub order: f64,
    /// `A e^(i phi)` against rpm (one point: constant), N m.
    pub amplitude: Table,
}

/// A checked torque entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Torque {
    /// Name for reports.
    pub name: String,
    /// The axis `a` of the crank torque, unit, engine frame.
    pub axis: Unit<Vector3<f64>>,
    /// The mean crank torque (None: zero).
    pub mean: Option<MeanTorque>,
    /// The harmonic orders.
    pub orders: Vec<TorqueOrder>,
}

impl Torque {
    /// The crank torque `T(t)`, N m, at time `t_s`, crank angle `theta_rad` and speed `rpm`.
    pub fn crank_torque_n_m(&self, t_s: f64, theta_rad: f64, rpm: f64) -> f64 {
        let mean = self.mean.as_ref().map_or(0.0, |m| m.at(t_s, rpm));
        mean + self
            .orders
            .iter()
            .map(|o| (o.amplitude.at(rpm) * Complex64::from_polar(1.0, o.order * theta_rad)).re)
            .sum::<f64>()
    }

    /// The reaction on the block, `-T(t) a`, engine frame, N m.
    pub fn block_moment_n_m(&self, t_s: f64, theta_rad: f64, rpm: f64) -> Vector3<f64> {
        -self.axis.into_inner() * self.crank_torque_n_m(t_s, theta_rad, rpm)
    }

    /// The block's moment phasor of order `order` at `rpm`, engine frame:
    /// `-A e^(i (n theta_0 + phi)) a` (zero if the entry has no such order).
    pub fn block_moment_phasor(&self, order: f64, rpm: f64, theta0_rad: f64) -> Vector3<Complex64> {
        let a: Complex64 = self
            .orders
            .iter()
            .filter(|o| o.order == order)
            .map(|o| o.amplitude.at(rpm) * Complex64::from_polar(1.0, o.order * theta0_rad))
            .sum();
        self.axis.into_inner().map(|x| -a * x)
    }

    /// The mean torque's reaction on the block, `-T_mean a`, engine frame, N m.
    pub fn mean_block_moment_n_m(&self, t_s: f64, rpm: f64) -> Vector3<f64> {
        -self.axis.into_inner() * self.mean.as_ref().map_or(0.0, |m| m.at(t_s, rpm))
    }
}

/// Converts the scene's torque entries: axes non-zero, tables non-empty with strictly
/// increasing keys, every number finite, orders positive, constant amplitudes not negative.
pub(crate) fn torques_of(
    path: &std::path::Path,
    specs: &[crate::scene::TorqueSpec],
) -> crate::Result<Vec<Torque>> {
    use crate::scene::MeanTorqueSpec;
    let err = |field: String, reason: String| crate::Error::field(path, field, reason);
    let finite = |field: &str, x: f64| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(err(field.into(), format!("must be finite (got {x})")))
        }
    };
    // A table's keys strictly increasing, its values finite.
    let table = |field: String, rows: Vec<(f64, Complex64)>, key: &str| -> crate::Result<Table> {
        if rows.is_empty() {
            return Err(err(field, "the table has no rows".into()));
        }
        for (j, (x, y)) in rows.iter().enumerate() {
            if !(x.is_finite() && y.re.is_finite() && y.im.is_finite()) {
                return Err(err(
                    format!("{field}[{j}]"),
                    "must be finite numbers".into(),
                ));
            }
            if j > 0 && *x <= rows[j - 1].0 {
                return Err(err(
                    format!("{field}[{j}]"),
                    format!(
                        "{key} {x} is not above {} on the row before: the rows must be in strictly increasing {key}",
                        rows[j - 1].0
                    ),
                ));
            }
        }
        Ok(Table::new(rows))
    };
    let real = |rows: &[[f64; 2]]| -> Vec<(f64, Complex64)> {
        rows.iter()
            .map(|r| (r[0], Complex64::new(r[1], 0.0)))
            .collect()
    };
    specs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let f = |x: &str| format!("torques[{i}].{x}");
            let axis = s.axis;
            if axis.iter().any(|x| !x.is_finite()) {
                return Err(err(f("axis"), "must be finite numbers".into()));
            }
            let axis = Unit::try_new(Vector3::from(axis), 0.0)
                .ok_or_else(|| err(f("axis"), "must be a non-zero vector".into()))?;
            let mean = match &s.mean {
                None => None,
                Some(MeanTorqueSpec::ConstantNM(t)) => Some(MeanTorque::AgainstRpm(Table::new(
                    vec![(0.0, Complex64::new(finite(&f("mean.constant_n_m"), *t)?, 0.0))],
                ))),
                Some(MeanTorqueSpec::RpmTable(rows)) => {
                    for (j, r) in rows.iter().enumerate() {
                        if r[0] < 0.0 {
                            return Err(err(
                                format!("{}[{j}]", f("mean.rpm_table")),
                                format!("rpm {} is negative", r[0]),
                            ));
                        }
                    }
                    Some(MeanTorque::AgainstRpm(table(
                        f("mean.rpm_table"),
                        real(rows),
                        "rpm",
                    )?))
                }
                Some(MeanTorqueSpec::TimeTable(rows)) => Some(MeanTorque::AgainstTime(table(
                    f("mean.time_table"),
                    real(rows),
                    "time",
                )?)),
            };
            let orders = s
                .orders
                .iter()
                .enumerate()
                .map(|(k, o)| {
                    let g = |x: &str| f(&format!("orders[{k}].{x}"));
                    let order = finite(&g("order"), o.order)?;
                    if order <= 0.0 {
                        return Err(err(g("order"), format!("must be positive (got {order})")));
                    }
                    let amplitude = match (&o.amplitude_n_m, &o.rpm_table) {
                        (Some(a), None) => {
                            let a = finite(&g("amplitude_n_m"), *a)?;
                            if a < 0.0 {
                                return Err(err(
                                    g("amplitude_n_m"),
                                    format!("must not be negative (got {a}); use phase_deg for the sign"),
                                ));
                            }
                            let phase = finite(&g("phase_deg"), o.phase_deg.unwrap_or(0.0))?;
                            Table::new(vec![(0.0, Complex64::from_polar(a, phase.to_radians()))])
                        }
                        (None, Some(rows)) => {
                            if o.phase_deg.is_some() {
                                return Err(err(
                                    g("phase_deg"),
                                    "give the phase in rpm_table's third column, not here".into(),
                                ));
                            }
                            for (j, r) in rows.iter().enumerate() {
                                if r[0] < 0.0 || r[1] < 0.0 {
                                    return Err(err(
                                        format!("{}[{j}]", g("rpm_table")),
                                        format!(
                                            "rpm and amplitude must not be negative (got {} rpm, {} N m)",
                                            r[0], r[1]
                                        ),
                                    ));
                                }
                            }
                            table(
                                g("rpm_table"),
                                rows.iter()
                                    .map(|r| (r[0], Complex64::from_polar(r[1], r[2].to_radians())))
                                    .collect(),
                                "rpm",
                            )?
                        }
                        _ => {
                            return Err(err(
                                f(&format!("orders[{k}]")),
                                "give amplitude_n_m (with phase_deg) or rpm_table, not both or neither".into(),
                            ))
                        }
                    };
                    Ok(TorqueOrder { order, amplitude })
                })
                .collect::<crate::Result<Vec<_>>>()?;
            Ok(Torque {
                name: if s.name.is_empty() {
                    format!("torque{i}")
                } else {
                    s.name.clone()
                },
                axis,
                mean,
                orders,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The steady phasors and the time function are one law: at constant speed, the block
    /// moment less its mean is `Re(sum_n M_hat_n e^(i n omega t))`.
    #[test]
    fn phasors_reproduce_the_time_function() {
        let torque = Torque {
            name: "t".into(),
            axis: Unit::new_normalize(Vector3::new(1.0, 0.2, -0.1)),
            mean: Some(MeanTorque::AgainstRpm(Table::new(vec![
                (1000.0, Complex64::new(100.0, 0.0)),
                (3000.0, Complex64::new(160.0, 0.0)),
            ]))),
            orders: vec![
                TorqueOrder {
                    order: 2.0,
                    amplitude: Table::new(vec![
                        (1000.0, Complex64::from_polar(200.0, -1.5)),
                        (3000.0, Complex64::from_polar(120.0, -1.2)),
                    ]),
                },
                TorqueOrder {
                    order: 4.0,
                    amplitude: Table::new(vec![(0.0, Complex64::from_polar(40.0, 0.3))]),
                },
            ],
        };
        let (rpm, theta0) = (2200.0, 0.7);
        let omega = rpm * std::f64::consts::TAU / 60.0;
        let mean = torque.mean_block_moment_n_m(0.0, rpm);
        assert!((mean.norm() - 136.0).abs() < 1e-9);
        for k in 0..50 {
            let t = 1e-3 * k as f64;
            let direct = torque.block_moment_n_m(t, theta0 + omega * t, rpm) - mean;
            let from_phasors: Vector3<f64> = [2.0, 4.0]
                .iter()
                .map(|&n| {
                    torque
                        .block_moment_phasor(n, rpm, theta0)
                        .map(|c| (c * Complex64::from_polar(1.0, n * omega * t)).re)
                })
                .sum();
            assert!(
                (direct - from_phasors).norm() < 1e-9,
                "{direct} vs {from_phasors}"
            );
        }
    }
}
