//! The Campbell diagram of a run, the workflow behind `mountsim campbell`: short-time
//! spectra of the transmitted acceleration against rpm ([`crate::metrics::campbell`]), the
//! map's level along each engine order beside the steady solve's order level at the same
//! speed, and the natural frequencies below the top of the map (docs/physics.md, section 10).

use std::fmt;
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

impl CampbellReport {
    /// The table `mountsim campbell` prints for `scene` shown up to `f_max_hz`: the frames,
    /// then the map's level along each order (every 8th frame) against the steady solve's,
    /// over all mounts.
    pub fn table<'a>(&'a self, scene: &'a str, f_max_hz: f64) -> impl fmt::Display + 'a {
        fmt::from_fn(move |f| {
            let map = &self.map;
            writeln!(
                f,
                "{}: {} frames of {:.4} s (Hann, {:.0} % overlap), resolution {:.2} Hz, spectrum every {:.3} Hz up to {} Hz",
                scene,
                map.times_s.len(),
                map.frame_s,
                100.0 * map.overlap,
                map.resolution_hz,
                map.bin_spacing_hz,
                f_max_hz
            )?;
            writeln!(f, "map level along each order against the steady order level (all mounts), dB re 1e-6 m/s^2:")?;
            writeln!(
                f,
                "{:>6} {:>8} {:>10} {:>10} {:>10}",
                "order", "rpm", "f Hz", "map dB", "steady dB"
            )?;
            for line in self.order_lines.iter().filter(|l| l.map == "all mounts") {
                for p in line.points.iter().step_by(8) {
                    writeln!(
                        f,
                        "{:>6} {:>8.0} {:>10.1} {:>10.2} {:>10.2}",
                        line.order, p[0], p[1], p[2], p[3]
                    )?;
                }
            }
            Ok(())
        })
    }

    /// Map number `map`'s grid as CSV (the mounts', then their RMS): rpm, time, frequency and
    /// level per cell.
    pub fn csv(&self, map: usize) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(f, "rpm,time_s,frequency_hz,level_db")?;
            let m = &self.map;
            for (i, row) in m.levels_db[map].iter().enumerate() {
                for (k, v) in row.iter().enumerate() {
                    writeln!(
                        f,
                        "{},{},{},{}",
                        m.rpm[i], m.times_s[i], m.frequencies_hz[k], v
                    )?;
                }
            }
            Ok(())
        })
    }
}
