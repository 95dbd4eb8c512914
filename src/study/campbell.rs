//! The Campbell diagram of a run, the workflow behind `mountsim campbell`: short-time
//! spectra of the transmitted acceleration against rpm ([`crate::metrics::campbell`]), the
//! map's level along each engine order beside the steady solve's order level at the same
//! speed, and the natural frequencies below the top of the map (docs/physics.md, section 10).

use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::metrics::acceleration_level_db;
use crate::metrics::campbell::{campbell, CampbellMap, CampbellSettings};
use crate::CheckedScene;

/// The map's level along one order, frame by frame, beside the steady solve's.
#[derive(Debug, Serialize)]
pub struct OrderLine {
    /// The order.
    pub order: f64,
    /// The map ("all mounts" or a mount's name).
    pub map: String,
    /// Per frame: rpm, the order's frequency (Hz), the map's level there and the steady
    /// order level at that speed (dB re 1e-6 m/s^2).
    pub points: Vec<[f64; 4]>,
}

/// A run's Campbell diagram, its order lines and the modes below its top frequency.
#[derive(Debug, Serialize)]
pub struct CampbellReport {
    /// The maps.
    pub map: CampbellMap,
    /// The model's natural frequencies below `f_max`, Hz.
    pub natural_frequencies_hz: Vec<f64>,
    /// Every map's level along every order.
    pub order_lines: Vec<OrderLine>,
    /// The scene's orders, drawn as lines.
    #[serde(skip)]
    pub orders: Vec<f64>,
}

impl CampbellReport {
    /// Runs `scene` (read from `path`) over its whole duration and maps each mount's
    /// transmitted acceleration and their RMS with `settings`. A run shorter than one frame
    /// gives a map without frames (and order lines without points).
    pub fn compute(
        path: &Path,
        scene: &CheckedScene,
        settings: CampbellSettings,
    ) -> Result<CampbellReport> {
        let f_max_hz = settings.f_max_hz;
        let scene = {
            let d = scene.model.time.duration_s;
            scene.clone().with_duration(d, 0.0)
        };
        let names: Vec<String> = scene.model.mounts.iter().map(|m| m.name.clone()).collect();
        let run = crate::study::run_model(path, scene.clone())?;
        let map = campbell(&run.metrics, &names, settings);
        let natural: Vec<f64> = scene
            .linear
            .modes()
            .iter()
            .map(|m| m.0)
            .filter(|f| *f <= f_max_hz)
            .collect();
        let orders = scene.model.orders();
        let steady: Vec<_> = map
            .rpm
            .iter()
            .map(|&r| scene.linear.steady(&scene.model, r))
            .collect();
        let mut order_lines = Vec::new();
        for (m, name) in map.names.iter().enumerate() {
            for &order in &orders {
                let points = map
                    .rpm
                    .iter()
                    .enumerate()
                    .filter_map(|(f, &rpm)| {
                        let hz = order * rpm / 60.0;
                        let level = map.level_at(m, f, hz)?;
                        let o = steady[f].orders.iter().find(|o| o.order == order)?;
                        let rms_of =
                            |i: usize| o.transmitted_m_s2[i].norm() / std::f64::consts::SQRT_2;
                        let rms = if m < names.len() {
                            rms_of(m)
                        } else {
                            crate::metrics::rms_over_mounts(
                                (0..names.len()).map(|i| rms_of(i).powi(2)),
                            )
                        };
                        Some([rpm, hz, level, acceleration_level_db(rms)])
                    })
                    .collect();
                order_lines.push(OrderLine {
                    order,
                    map: name.clone(),
                    points,
                });
            }
        }
        Ok(CampbellReport {
            map,
            natural_frequencies_hz: natural,
            order_lines,
            orders,
        })
    }
}
