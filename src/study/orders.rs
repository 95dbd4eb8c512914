//! Order cuts of a scene: each mount's transmitted acceleration per engine order against
//! rpm, tracked from the time-domain run on its crank angle and solved directly by the
//! steady solve at the same speeds (metrics::orders; docs/physics.md, "Order tracking").

use num_complex::Complex64;
use serde::Serialize;

use crate::metrics::orders::{tracked_cuts, OrderPoint};
use crate::metrics::MetricsRecorder;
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
