//! Order cuts of a scene: each mount's transmitted acceleration per engine order against
//! rpm, tracked from the time-domain run on its crank angle and solved directly by the
//! steady solve at the same speeds (metrics::orders; docs/physics.md, "Order tracking").

use std::fmt;
use std::path::{Path, PathBuf};

use num_complex::Complex64;
use serde::Serialize;

use crate::error::Error;
use crate::export::uff::Dataset58;
use crate::metrics::orders::{tracked_cuts, OrderPoint};
use crate::metrics::MetricsRecorder;
use crate::plot::{OrderPanel, OrderSeries};
use crate::CheckedScene;

/// One mount's cut of one order, tracked and steady at the same speeds.
#[derive(Debug, Clone, Serialize)]
pub struct OrderCut {
    /// The scene's file, as given.
    pub scene: String,
    /// The order.
    pub order: f64,
    /// The mount's name.
    pub mount: String,
    /// Tracked from the run.
    pub tracked: Vec<OrderPoint>,
    /// From the steady solve, at the tracked speeds.
    pub steady: Vec<OrderPoint>,
}

/// Every mount's cut of every order, and how they were tracked.
#[derive(Debug, Clone, Serialize)]
pub struct OrderCuts {
    /// Crank revolutions the tracking window spans.
    pub revolutions: f64,
    /// Its noise bandwidth, orders (`1.5 / revolutions`).
    pub bandwidth_orders: f64,
    /// The cuts, order by order, mount by mount.
    pub cuts: Vec<OrderCut>,
}

/// The order cuts of `scene`'s run `metrics` at `speeds_rpm` (those the run passes with a
/// whole window), for each of `orders`; `scene_name` names the scene in each cut.
pub fn order_cuts(
    scene_name: &str,
    scene: &CheckedScene,
    metrics: &MetricsRecorder,
    orders: &[f64],
    speeds_rpm: &[f64],
    revolutions: f64,
) -> OrderCuts {
    let model = &scene.model;
    let theta0 = model.speed.theta0_rad();
    let mut cuts = Vec::new();
    for &order in orders {
        let tracked = tracked_cuts(metrics, order, speeds_rpm, revolutions);
        let speeds: Vec<f64> = tracked
            .first()
            .map(|c| c.iter().map(|p| p.rpm).collect())
            .unwrap_or_default();
        let steady: Vec<Vec<Complex64>> = speeds
            .iter()
            .map(|&rpm| {
                let point = scene.linear.steady(model, rpm);
                match point.orders.iter().find(|o| o.order == order) {
                    // x(t) = Re(X e^(i n omega t)) with theta = theta0 + omega t.
                    Some(o) => o
                        .transmitted_m_s2
                        .iter()
                        .map(|x| x * Complex64::from_polar(1.0, -order * theta0))
                        .collect(),
                    None => vec![Complex64::new(0.0, 0.0); model.mounts.len()],
                }
            })
            .collect();
        for (i, (mount, tracked)) in model.mounts.iter().zip(tracked).enumerate() {
            cuts.push(OrderCut {
                scene: scene_name.to_string(),
                order,
                mount: mount.name.clone(),
                steady: speeds
                    .iter()
                    .zip(&steady)
                    .map(|(&rpm, x)| OrderPoint::of(order, rpm, x[i]))
                    .collect(),
                tracked,
            });
        }
    }
    OrderCuts {
        revolutions,
        bandwidth_orders: 1.5 / revolutions,
        cuts,
    }
}

/// How a run's orders are cut.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderTracking {
    /// The orders to cut; `None`: each scene's rotor orders.
    pub orders: Option<Vec<f64>>,
    /// Spacing of the speeds the cuts are given at, rpm (positive).
    pub rpm_step: f64,
    /// Crank revolutions the tracking window spans (positive).
    pub revolutions: f64,
}

/// Why a scene's orders could not be cut.
#[derive(Debug, thiserror::Error)]
pub enum OrdersError {
    /// The run failed.
    #[error(transparent)]
    Run(#[from] Error),
    /// No speed of the grid has the tracking window's whole revolutions around it.
    #[error("{scene}: the run ({lo_rpm:.0} to {hi_rpm:.0} rpm) has no speed on the {rpm_step} rpm grid with {revolutions} whole revolutions around it")]
    NoWholeWindow {
        /// The scene's file.
        scene: String,
        /// The run's lowest speed, rpm.
        lo_rpm: f64,
        /// Its highest, rpm.
        hi_rpm: f64,
        /// The grid's spacing, rpm.
        rpm_step: f64,
        /// The window's revolutions.
        revolutions: f64,
    },
}

impl OrderCuts {
    /// Runs each scene over its whole duration (the scenes in parallel, `paths[i]` the file
    /// of `scenes[i]`) and cuts its orders on the `tracking.rpm_step` grid; the cuts of the
    /// scenes follow one another in their order. The first scene that fails, in that order,
    /// is the error.
    pub fn of_runs(
        paths: &[PathBuf],
        scenes: &[CheckedScene],
        tracking: &OrderTracking,
    ) -> std::result::Result<OrderCuts, OrdersError> {
        use rayon::prelude::*;
        let per_scene: Vec<std::result::Result<OrderCuts, OrdersError>> = paths
            .par_iter()
            .zip(scenes.par_iter())
            .map(|(path, scene)| cuts_of_run(tracking, path, scene))
            .collect();
        let per_scene = per_scene
            .into_iter()
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(OrderCuts {
            revolutions: tracking.revolutions,
            bandwidth_orders: 1.5 / tracking.revolutions,
            cuts: per_scene.into_iter().flat_map(|c| c.cuts).collect(),
        })
    }

    /// The figure's panels: one per order (in the order first met), each scene's tracked and
    /// steady cut of `mount` in the colour of its place in `paths`.
    pub fn panels(&self, paths: &[PathBuf], mount: &str) -> Vec<OrderPanel> {
        let mut panels: Vec<OrderPanel> = Vec::new();
        for c in self.cuts.iter().filter(|c| c.mount == mount) {
            let color = paths
                .iter()
                .position(|p| p.display().to_string() == c.scene)
                .unwrap_or(0);
            let label = Path::new(&c.scene)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| c.scene.clone());
            let panel = match panels.iter().position(|p| p.order == c.order) {
                Some(i) => &mut panels[i],
                None => {
                    panels.push(OrderPanel {
                        order: c.order,
                        series: Vec::new(),
                    });
                    let last = panels.len() - 1;
                    &mut panels[last]
                }
            };
            for (what, points, dashed) in
                [("tracked", &c.tracked, false), ("steady", &c.steady, true)]
            {
                panel.series.push(OrderSeries {
                    label: format!("{label} {what}"),
                    color,
                    dashed,
                    points: points
                        .iter()
                        .map(|p| (p.rpm, p.level_db, p.phase_deg))
                        .collect(),
                });
            }
        }
        panels
    }

    /// The tracked cuts as UFF order functions, scene by scene (`paths[i]` the file of
    /// `scenes[i]`).
    pub fn uff_datasets(&self, paths: &[PathBuf], scenes: &[CheckedScene]) -> Vec<Dataset58> {
        let mut datasets = Vec::new();
        for (path, scene) in paths.iter().zip(scenes) {
            let name = path.display().to_string();
            let of_scene: Vec<_> = self.cuts.iter().filter(|c| c.scene == name).collect();
            datasets.extend(crate::export::tracked_order_functions(
                &name,
                &scene.model,
                &of_scene,
                self.revolutions,
            ));
        }
        datasets
    }
}

/// Runs one scene and cuts its orders on the rpm grid.
fn cuts_of_run(
    tracking: &OrderTracking,
    path: &Path,
    scene: &CheckedScene,
) -> std::result::Result<OrderCuts, OrdersError> {
    let orders = tracking
        .orders
        .clone()
        .unwrap_or_else(|| scene.model.orders());
    let run = crate::study::run_model(path, scene.clone())?;
    let m = &run.metrics;
    let lo = m.rpm.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = m.rpm.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let first = (lo / tracking.rpm_step).ceil() as i64;
    let last = (hi / tracking.rpm_step).floor() as i64;
    let speeds: Vec<f64> = (first..=last)
        .map(|k| k as f64 * tracking.rpm_step)
        .collect();
    let cuts = order_cuts(
        &path.display().to_string(),
        scene,
        m,
        &orders,
        &speeds,
        tracking.revolutions,
    );
    if cuts.cuts.iter().all(|c| c.tracked.is_empty()) {
        return Err(OrdersError::NoWholeWindow {
            scene: path.display().to_string(),
            lo_rpm: lo,
            hi_rpm: hi,
            rpm_step: tracking.rpm_step,
            revolutions: tracking.revolutions,
        });
    }
    Ok(cuts)
}

impl OrderCuts {
    /// The table `mountsim orders` prints: per scene, the tracked and steady level and phase
    /// of each order at each mount and speed.
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            let mut scene = None;
            for c in &self.cuts {
                if scene != Some(&c.scene) {
                    scene = Some(&c.scene);
                    writeln!(
                        f,
                        "{}: order tracking over {} crank revolutions (bandwidth {:.3} orders)",
                        c.scene, self.revolutions, self.bandwidth_orders
                    )?;
                    writeln!(
                        f,
                        "{:>6} {:<14} {:>8} {:>11} {:>11} {:>10} {:>10}",
                        "order", "mount", "rpm", "tracked dB", "steady dB", "tracked °", "steady °"
                    )?;
                }
                for (t, s) in c.tracked.iter().zip(&c.steady) {
                    writeln!(
                        f,
                        "{:>6} {:<14} {:>8.0} {:>11.2} {:>11.2} {:>10.1} {:>10.1}",
                        c.order, c.mount, t.rpm, t.level_db, s.level_db, t.phase_deg, s.phase_deg
                    )?;
                }
            }
            Ok(())
        })
    }

    /// Every cut as CSV: scene, order, mount, rpm, tracked and steady RMS, level and phase.
    pub fn csv(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(f, "scene,order,mount,rpm,frequency_hz,tracked_rms_m_s2,tracked_level_db,tracked_phase_deg,steady_rms_m_s2,steady_level_db,steady_phase_deg")?;
            for c in &self.cuts {
                let mut scene = String::new();
                crate::record::columnar::csv_field(&c.scene, &mut scene);
                for (t, s) in c.tracked.iter().zip(&c.steady) {
                    writeln!(
                        f,
                        "{scene},{},{},{},{},{},{},{},{},{},{}",
                        c.order,
                        c.mount,
                        t.rpm,
                        t.frequency_hz,
                        t.rms_m_s2,
                        t.level_db,
                        t.phase_deg,
                        s.rms_m_s2,
                        s.level_db,
                        s.phase_deg
                    )?;
                }
            }
            Ok(())
        })
    }
}
