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
//!
//! **Transients** (docs/physics.md, section 13). An entry may act only over an interval
//! `[t_on, t_off)` (a gas torque that fires from a stated crank speed, or stops at a fuel
//! cut), and may be scaled by a load step `g(t)` from `g_0` to `g_1` over a rise time `t_r`
//! from `t_s`: `g = g_0 + (g_1 - g_0) s((t - t_s) / t_r)`, `s(u) = u` (linear) or
//! `(1 - cos(pi u)) / 2` (cosine), `u` clamped to `[0, 1]`. The entry's whole torque is
//! multiplied by `c(t) = [t_on <= t < t_off] g(t)`. The steady solve and the static
//! equilibrium take the entry as it acts at time 0, `c(0)`.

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

    /// The table's keys `x`, increasing.
    pub fn keys(&self) -> &[f64] {
        &self.x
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

/// The shape of a load step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepShape {
    /// `s(u) = u`.
    Linear,
    /// `s(u) = (1 - cos(pi u)) / 2`: zero slope at both ends.
    Cosine,
}

/// A load step on a torque entry: the factor goes from `from_factor` to `to_factor` over
/// `rise_time_s` from `start_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadStep {
    /// Start of the step, s.
    pub start_s: f64,
    /// Duration from the old to the new factor, s (positive).
    pub rise_time_s: f64,
    /// The factor before.
    pub from_factor: f64,
    /// The factor after.
    pub to_factor: f64,
    /// The shape.
    pub shape: StepShape,
}

impl LoadStep {
    /// The factor at `t_s`.
    pub fn factor_at(&self, t_s: f64) -> f64 {
        // The ends exactly: (t - t_s) / t_r may round just below 1 at the end of the rise.
        if t_s >= self.start_s + self.rise_time_s {
            return self.to_factor;
        }
        let u = ((t_s - self.start_s) / self.rise_time_s).clamp(0.0, 1.0);
        let s = match self.shape {
            StepShape::Linear => u,
            StepShape::Cosine => 0.5 * (1.0 - (std::f64::consts::PI * u).cos()),
        };
        self.from_factor + (self.to_factor - self.from_factor) * s
    }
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
    /// The entry acts for `active_s.0 <= t < active_s.1`, s (infinite ends: always).
    pub active_s: (f64, f64),
    /// A load step scaling the whole entry (None: factor 1).
    pub load_step: Option<LoadStep>,
}

impl Torque {
    /// The factor `c(t)` on the entry's whole torque at `t_s`: zero outside its active
    /// interval, else its load step's factor (1 without one).
    pub fn factor_at(&self, t_s: f64) -> f64 {
        if t_s < self.active_s.0 || t_s >= self.active_s.1 {
            return 0.0;
        }
        self.load_step.map_or(1.0, |s| s.factor_at(t_s))
    }

    /// The crank torque `T(t)`, N m, at time `t_s`, crank angle `theta_rad` and speed `rpm`.
    pub fn crank_torque_n_m(&self, t_s: f64, theta_rad: f64, rpm: f64) -> f64 {
        let factor = self.factor_at(t_s);
        if factor == 0.0 {
            return 0.0;
        }
        let mean = self.mean.as_ref().map_or(0.0, |m| m.at(t_s, rpm));
        factor
            * (mean
                + self
                    .orders
                    .iter()
                    .map(|o| {
                        (o.amplitude.at(rpm) * Complex64::from_polar(1.0, o.order * theta_rad)).re
                    })
                    .sum::<f64>())
    }

    /// The reaction on the block, `-T(t) a`, engine frame, N m.
    pub fn block_moment_n_m(&self, t_s: f64, theta_rad: f64, rpm: f64) -> Vector3<f64> {
        -self.axis.into_inner() * self.crank_torque_n_m(t_s, theta_rad, rpm)
    }

    /// The block's moment phasor of order `order` at `rpm`, engine frame:
    /// `-c(0) A e^(i (n theta_0 + phi)) a` (zero if the entry has no such order), with the
    /// entry as it acts at time 0.
    pub fn block_moment_phasor(&self, order: f64, rpm: f64, theta0_rad: f64) -> Vector3<Complex64> {
        let a: Complex64 = self
            .orders
            .iter()
            .filter(|o| o.order == order)
            .map(|o| o.amplitude.at(rpm) * Complex64::from_polar(1.0, o.order * theta0_rad))
            .sum::<Complex64>()
            * self.factor_at(0.0);
        self.axis.into_inner().map(|x| -a * x)
    }

    /// The mean torque's reaction on the block, `-c(t) T_mean a`, engine frame, N m.
    pub fn mean_block_moment_n_m(&self, t_s: f64, rpm: f64) -> Vector3<f64> {
        -self.axis.into_inner()
            * (self.factor_at(t_s) * self.mean.as_ref().map_or(0.0, |m| m.at(t_s, rpm)))
    }
}

/// Converts the scene's torque entries: axes non-zero, tables non-empty with strictly
/// increasing keys, every number finite, orders positive, constant amplitudes not negative.
pub(crate) fn torques_of(
    path: &std::path::Path,
    specs: &[crate::scene::TorqueSpec],
    speed: &super::SpeedProfile,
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
            let active_s = match &s.active {
                None => (f64::NEG_INFINITY, f64::INFINITY),
                Some(a) => active_interval(path, &f("active"), a, speed)?,
            };
            let load_step = s
                .load_step
                .as_ref()
                .map(|l| load_step_of(path, &f("load_step"), l))
                .transpose()?;
            Ok(Torque {
                name: if s.name.is_empty() {
                    format!("torque{i}")
                } else {
                    s.name.clone()
                },
                axis,
                mean,
                orders,
                active_s,
                load_step,
            })
        })
        .collect()
}

/// The interval `[t_on, t_off)` in which an entry acts, from its `active` fields: an
/// instant, or the first instant the crank speed is at or above a speed.
fn active_interval(
    path: &std::path::Path,
    field: &str,
    a: &crate::scene::TorqueActiveSpec,
    speed: &super::SpeedProfile,
) -> crate::Result<(f64, f64)> {
    let err = |f: &str, reason: String| crate::Error::field(path, format!("{field}.{f}"), reason);
    let time = |f: &str, t: f64| {
        if t.is_finite() && t >= 0.0 {
            Ok(t)
        } else {
            Err(err(f, format!("must be finite and not negative (got {t})")))
        }
    };
    let reached = |f: &str, rpm: f64| -> crate::Result<Option<f64>> {
        if !(rpm.is_finite() && rpm >= 0.0) {
            return Err(err(
                f,
                format!("must be finite and not negative (got {rpm})"),
            ));
        }
        Ok(speed.first_time_at_or_above_rpm(rpm))
    };
    let top_rpm = speed.max_omega_rad_s() * 60.0 / std::f64::consts::TAU;
    let on = match (a.from_rpm, a.from_s) {
        (Some(_), Some(_)) => {
            return Err(crate::Error::field(
                path,
                field.to_string(),
                "gives both from_rpm and from_s: give one start",
            ))
        }
        (Some(rpm), None) => reached("from_rpm", rpm)?.ok_or_else(|| {
            err(
                "from_rpm",
                format!(
                    "the crank never reaches {rpm} rpm (the speed profile's highest is {top_rpm:.1} rpm), so the entry would never act"
                ),
            )
        })?,
        (None, Some(t)) => time("from_s", t)?,
        (None, None) => f64::NEG_INFINITY,
    };
    let off = match (a.until_rpm, a.until_s) {
        (Some(_), Some(_)) => {
            return Err(crate::Error::field(
                path,
                field.to_string(),
                "gives both until_rpm and until_s: give one end",
            ))
        }
        (Some(rpm), None) => reached("until_rpm", rpm)?.unwrap_or(f64::INFINITY),
        (None, Some(t)) => time("until_s", t)?,
        (None, None) => f64::INFINITY,
    };
    if on == f64::NEG_INFINITY && off == f64::INFINITY {
        return Err(crate::Error::field(
            path,
            field.to_string(),
            "gives no start or end: give from_rpm or from_s, until_rpm or until_s (or leave active out)",
        ));
    }
    if off <= on {
        return Err(crate::Error::field(
            path,
            field.to_string(),
            format!("the entry would start at {on:.6} s and stop at {off:.6} s: it must start before it stops"),
        ));
    }
    Ok((on, off))
}

/// A checked load step: start not negative, rise time positive, factors finite.
fn load_step_of(
    path: &std::path::Path,
    field: &str,
    l: &crate::scene::LoadStepSpec,
) -> crate::Result<LoadStep> {
    let err = |f: &str, reason: String| crate::Error::field(path, format!("{field}.{f}"), reason);
    if !(l.start_s.is_finite() && l.start_s >= 0.0) {
        return Err(err(
            "start_s",
            format!("must be finite and not negative (got {})", l.start_s),
        ));
    }
    if !(l.rise_time_s.is_finite() && l.rise_time_s > 0.0) {
        return Err(err(
            "rise_time_s",
            format!(
                "must be positive and finite (got {}); an abrupt step still needs a short rise time, such as one body step",
                l.rise_time_s
            ),
        ));
    }
    for (f, x) in [("from_factor", l.from_factor), ("to_factor", l.to_factor)] {
        if !x.is_finite() {
            return Err(err(f, format!("must be finite (got {x})")));
        }
    }
    Ok(LoadStep {
        start_s: l.start_s,
        rise_time_s: l.rise_time_s,
        from_factor: l.from_factor,
        to_factor: l.to_factor,
        shape: match l.shape {
            crate::scene::StepShapeSpec::Linear => StepShape::Linear,
            crate::scene::StepShapeSpec::Cosine => StepShape::Cosine,
        },
    })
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
            active_s: (f64::NEG_INFINITY, f64::INFINITY),
            load_step: None,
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

#[cfg(test)]
mod transient_tests {
    use super::*;

    /// The load step's shapes at their defining points: both end at their factors, the
    /// cosine is half-way at mid-rise with zero slope at both ends, and reaches 10 % and
    /// 90 % at `acos(+-0.8) / pi` of the rise time (0.590 of it between them).
    #[test]
    fn load_step_shapes() {
        let step = |shape| LoadStep {
            start_s: 0.5,
            rise_time_s: 0.1,
            from_factor: 0.2,
            to_factor: 1.0,
            shape,
        };
        for shape in [StepShape::Linear, StepShape::Cosine] {
            let s = step(shape);
            assert_eq!(s.factor_at(0.0), 0.2);
            assert_eq!(s.factor_at(0.5), 0.2);
            assert_eq!(s.factor_at(0.6), 1.0);
            assert_eq!(s.factor_at(7.0), 1.0);
            assert!((s.factor_at(0.55) - 0.6).abs() < 1e-12);
        }
        let c = step(StepShape::Cosine);
        let slope = |t: f64| (c.factor_at(t + 1e-7) - c.factor_at(t - 1e-7)) / 2e-7;
        assert!(slope(0.5 + 1e-6).abs() < 1e-3 && slope(0.6 - 1e-6).abs() < 1e-3);
        let u10 = 0.8f64.acos() / std::f64::consts::PI;
        let u90 = (-0.8f64).acos() / std::f64::consts::PI;
        assert!((c.factor_at(0.5 + 0.1 * u10) - (0.2 + 0.08)).abs() < 1e-12);
        assert!((c.factor_at(0.5 + 0.1 * u90) - (0.2 + 0.72)).abs() < 1e-12);
        assert!((u90 - u10 - 0.590).abs() < 5e-4);
    }
}
