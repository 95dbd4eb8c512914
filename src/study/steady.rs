//! The steady-state sweep of a scene: the linearised model's response per rotor order at each
//! crank speed of a list, summarised per speed as the transmitted RMS over all mounts and
//! orders, per mount and per order, with each mount's transmitted phasor per order
//! (docs/physics.md, sections 4 and 5). `mountsim steady` prints it.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::Serialize;

use crate::export::uff::{self, AxisQuantity, Dataset58, Dof, FunctionType, Ordinates};
use crate::linear::clearance::{closed_stops, ClosedStop};
use crate::linear::{LinearModel, SteadyPoint};
use crate::metrics::{acceleration_level_db, rms_over_mounts};
use crate::model::Model;
use crate::plot::FrfSeries;
use crate::tmm::C64;

/// Most speeds in one [`RpmRange`]: each is a steady solve per order.
pub const MAX_RANGE_SPEEDS: f64 = 1.0e7;

/// Crank speeds `from, from + step, ...` up to `to` (inclusive within 1e-9 of a step), rpm;
/// written `FROM:TO:STEP`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RpmRange {
    /// The first speed, rpm (finite, not negative).
    pub from_rpm: f64,
    /// The last speed at most, rpm (not below `from_rpm`).
    pub to_rpm: f64,
    /// The step, rpm (positive).
    pub step_rpm: f64,
    /// The number of speeds (1 to [`MAX_RANGE_SPEEDS`]).
    count: usize,
}

/// Why a `FROM:TO:STEP` text is not an [`RpmRange`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RpmRangeError {
    /// Not three parts.
    #[error("expected FROM:TO:STEP (got \"{0}\")")]
    Shape(String),
    /// A part is not a number.
    #[error("\"{0}\" is not a number")]
    NotANumber(String),
    /// A part is infinite or negative.
    #[error("\"{0}\" must be finite and not negative")]
    Negative(String),
    /// TO below FROM.
    #[error("TO ({to}) is below FROM ({from})")]
    Reversed {
        /// FROM, rpm.
        from: f64,
        /// TO, rpm.
        to: f64,
    },
    /// STEP zero.
    #[error("STEP must be positive")]
    ZeroStep,
    /// More than [`MAX_RANGE_SPEEDS`] speeds.
    #[error("{0:.3e} points is too many (at most 1e7)")]
    TooMany(f64),
}

impl FromStr for RpmRange {
    type Err = RpmRangeError;

    fn from_str(s: &str) -> Result<Self, RpmRangeError> {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(RpmRangeError::Shape(s.to_string()));
        }
        let mut v = [0.0f64; 3];
        for (i, p) in parts.iter().enumerate() {
            v[i] = p
                .trim()
                .parse()
                .map_err(|_| RpmRangeError::NotANumber(p.to_string()))?;
            if !v[i].is_finite() || v[i] < 0.0 {
                return Err(RpmRangeError::Negative(p.to_string()));
            }
        }
        let [from, to, step] = v;
        if to < from {
            return Err(RpmRangeError::Reversed { from, to });
        }
        if step <= 0.0 {
            return Err(RpmRangeError::ZeroStep);
        }
        // Counted in floating point first: a huge count must not overflow the integer.
        let count = ((to - from) / step + 1e-9).floor() + 1.0;
        if count > MAX_RANGE_SPEEDS {
            return Err(RpmRangeError::TooMany(count));
        }
        Ok(RpmRange {
            from_rpm: from,
            to_rpm: to,
            step_rpm: step,
            count: count as usize,
        })
    }
}

impl RpmRange {
    /// The speeds, rpm, ascending.
    pub fn speeds_rpm(&self) -> Vec<f64> {
        (0..self.count)
            .map(|i| self.from_rpm + self.step_rpm * i as f64)
            .collect()
    }
}

/// One mount at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct MountRms {
    /// Mount name.
    pub name: String,
    /// Transmitted acceleration RMS, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Dynamic bottom-force RMS, N.
    pub bottom_force_rms_n: f64,
}

/// One order at one speed.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
pub struct MountPhasor {
    /// Mount name.
    pub name: String,
    /// Re a, m/s^2.
    pub transmitted_re_m_s2: f64,
    /// Im a, m/s^2.
    pub transmitted_im_m_s2: f64,
}

/// The steady state at one speed, summarised.
#[derive(Debug, Clone, Serialize)]
pub struct SteadySpeed {
    /// rpm.
    pub rpm: f64,
    /// Over all mounts and orders, m/s^2.
    pub transmitted_rms_m_s2: f64,
    /// Engine acceleration RMS, m/s^2.
    pub engine_rms_m_s2: f64,
    /// Per mount.
    pub mounts: Vec<MountRms>,
    /// Per order, in the order of [`Model::orders`].
    pub orders: Vec<OrderRms>,
}

impl SteadySpeed {
    /// Summarises the steady point `p` of `model`.
    pub fn of(model: &Model, p: &SteadyPoint) -> SteadySpeed {
        let n = model.mounts.len();
        SteadySpeed {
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
}

/// The steady state of a scene at each speed of a list.
#[derive(Debug, Clone, Serialize)]
pub struct SteadySweep {
    /// One summary per speed, in the order given.
    pub points: Vec<SteadySpeed>,
    /// The snubber stops the linear steady state would close at these speeds (its answer
    /// there is that of the mounts with every stop open).
    pub closed_snubbers: Vec<ClosedStop>,
}

impl SteadySweep {
    /// Solves `linear` (the model about its rest state) at each speed of `rpms`.
    pub fn run(model: &Model, linear: &LinearModel, rpms: &[f64]) -> SteadySweep {
        let points: Vec<SteadyPoint> = rpms.iter().map(|&r| linear.steady(model, r)).collect();
        SteadySweep {
            closed_snubbers: closed_stops(model, linear, &points),
            points: points.iter().map(|p| SteadySpeed::of(model, p)).collect(),
        }
    }

    /// Each mount's transmitted acceleration per order against rpm as UFF dataset 58: function
    /// type 27 (order function), abscissa rpm, complex ordinates in m/s^2; the mount is the
    /// entity, node 2 its receiver end, the direction its axis where that is a coordinate
    /// axis. `scene` is the file named in the headers.
    pub fn order_functions(&self, scene: &Path, model: &Model) -> Vec<Dataset58> {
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
                    x: self.points.iter().map(|r| r.rpm).collect(),
                    data: Ordinates::Complex(
                        self.points
                            .iter()
                            .map(|r| {
                                let p = &r.orders[k].mounts[i];
                                C64::new(p.transmitted_re_m_s2, p.transmitted_im_m_s2)
                            })
                            .collect(),
                    ),
                });
            }
        }
        datasets
    }
}

impl SteadySweep {
    /// The sweep as the JSON value `mountsim steady --json` prints: `points`, and
    /// `closed_snubbers` when a stop closes. Through a JSON value, whose objects' keys are
    /// sorted: the form this output has.
    pub fn to_json(&self) -> serde_json::Value {
        match self.closed_snubbers.as_slice() {
            [] => serde_json::json!({ "points": self.points }),
            closed => serde_json::json!({ "points": self.points, "closed_snubbers": closed }),
        }
    }

    /// The levels against rpm for the plot: all orders (solid), then each of `model`'s
    /// orders (dashed).
    pub fn level_series(&self, model: &Model) -> Vec<FrfSeries> {
        let curve = |label: String, dashed: bool, rms: &dyn Fn(usize) -> f64| FrfSeries {
            label,
            points: (0..self.points.len())
                .map(|i| (self.points[i].rpm, acceleration_level_db(rms(i))))
                .collect(),
            dashed,
        };
        let mut series = vec![curve("all orders".into(), false, &|i| {
            self.points[i].transmitted_rms_m_s2
        })];
        for (k, o) in model.orders().iter().enumerate() {
            series.push(curve(format!("order {o}"), true, &|i| {
                self.points[i].orders[k].transmitted_rms_m_s2
            }));
        }
        series
    }

    /// The table `mountsim steady` prints: one row per speed, the overall RMS and each of
    /// `model`'s orders'.
    pub fn table<'a>(&'a self, model: &'a Model) -> impl fmt::Display + 'a {
        fmt::from_fn(move |f| {
            write!(f, "{:>8} {:>14}", "rpm", "RMS m/s^2")?;
            for o in model.orders() {
                write!(f, " {:>14}", format!("order {o}"))?;
            }
            writeln!(f)?;
            for r in &self.points {
                write!(f, "{:>8.1} {:>14.6e}", r.rpm, r.transmitted_rms_m_s2)?;
                for o in &r.orders {
                    write!(f, " {:>14.6e}", o.transmitted_rms_m_s2)?;
                }
                writeln!(f)?;
            }
            Ok(())
        })
    }

    /// CSV: one row per speed with the overall, engine and per-order RMS and each mount's
    /// transmitted and bottom-force RMS.
    pub fn csv<'a>(&'a self, model: &'a Model) -> impl fmt::Display + 'a {
        fmt::from_fn(move |f| {
            write!(f, "rpm,transmitted_rms_m_s2,engine_rms_m_s2")?;
            for o in model.orders() {
                write!(f, ",order_{o}_transmitted_rms_m_s2")?;
            }
            for m in &model.mounts {
                write!(
                    f,
                    ",{0}_transmitted_rms_m_s2,{0}_bottom_force_rms_n",
                    m.name
                )?;
            }
            writeln!(f)?;
            for r in &self.points {
                write!(
                    f,
                    "{},{},{}",
                    r.rpm, r.transmitted_rms_m_s2, r.engine_rms_m_s2
                )?;
                for o in &r.orders {
                    write!(f, ",{}", o.transmitted_rms_m_s2)?;
                }
                for m in &r.mounts {
                    write!(f, ",{},{}", m.transmitted_rms_m_s2, m.bottom_force_rms_n)?;
                }
                writeln!(f)?;
            }
            Ok(())
        })
    }
}
