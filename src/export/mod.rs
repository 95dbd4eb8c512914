//! Exchange formats other tools read: Universal File Format dataset 58 ([`uff`]).

pub mod uff;

use crate::metrics::MetricsRecorder;
use crate::model::Model;
use crate::study::orders::OrderCut;
use uff::{AxisQuantity, Dataset58, Dof, FunctionType, Ordinates};

/// A run's time histories as UFF datasets 58 (function type 1, abscissa time in s, real
/// ordinates), two per mount: the transmitted acceleration (m/s^2) and the bottom force (N)
/// at its receiver end (node 2), along its axis. `m` holds the recorded samples.
pub fn run_time_histories(scene: &str, model: &Model, m: &MetricsRecorder) -> Vec<Dataset58> {
    let mut datasets = Vec::new();
    for (i, mount) in model.mounts.iter().enumerate() {
        let d = mount.direction.into_inner();
        let response = Dof {
            entity: mount.name.clone(),
            node: 2,
            direction: uff::direction_code([d.x, d.y, d.z]),
        };
        for (what, quantity, values) in [
            (
                "transmitted acceleration",
                AxisQuantity::Acceleration,
                &m.transmitted_m_s2[i],
            ),
            (
                "bottom force",
                AxisQuantity::ReactionForce,
                &m.bottom_force_n[i],
            ),
        ] {
            datasets.push(Dataset58 {
                ids: vec![
                    format!("mountsim run: {what}, mount {}", mount.name),
                    format!(
                        "mount {} ({}), receiver end, along the mount axis",
                        mount.name, mount.source
                    ),
                    format!("scene {scene}"),
                    format!(
                        "{} samples at {} Hz",
                        m.times_s.len(),
                        model.time.record_rate_hz
                    ),
                    format!("mountsim {}", env!("CARGO_PKG_VERSION")),
                ],
                function: FunctionType::TimeResponse,
                response: response.clone(),
                reference: Dof::none(),
                abscissa: AxisQuantity::Time,
                ordinate: quantity,
                denominator: AxisQuantity::None,
                x: m.times_s.clone(),
                data: Ordinates::Real(values.clone()),
            });
        }
    }
    datasets
}

/// A run's tracked order cuts as UFF datasets 58, one per cut (in the order given): function
/// type 27 (order function), abscissa rpm, complex ordinates `A` in m/s^2 with the
/// transmitted acceleration `Re(A e^(i n theta))`, the same codes as the steady solve's
/// order functions. The mount is the entity, node 2 its receiver end, the direction its
/// axis; cuts of mounts `model` does not have are left out.
pub fn tracked_order_functions(
    scene: &str,
    model: &Model,
    cuts: &[&OrderCut],
    revolutions: f64,
) -> Vec<Dataset58> {
    let mut datasets = Vec::new();
    for cut in cuts {
        let Some(mount) = model.mounts.iter().find(|m| m.name == cut.mount) else {
            continue;
        };
        let d = mount.direction.into_inner();
        let order = cut.order;
        datasets.push(Dataset58 {
            ids: vec![
                format!(
                    "mountsim orders: tracked transmitted acceleration, order {order}, mount {}",
                    mount.name
                ),
                format!(
                    "mount {} ({}), receiver end, along the mount axis",
                    mount.name, mount.source
                ),
                format!("scene {scene}"),
                format!(
                    "order {order}: phasor A, acceleration Re(A exp(i {order} theta)); Hann window of {revolutions} crank revolutions"
                ),
                format!("mountsim {}", env!("CARGO_PKG_VERSION")),
            ],
            function: FunctionType::OrderFunction,
            response: Dof {
                entity: mount.name.clone(),
                node: 2,
                direction: uff::direction_code([d.x, d.y, d.z]),
            },
            reference: Dof::none(),
            abscissa: AxisQuantity::Rpm,
            ordinate: AxisQuantity::Acceleration,
            denominator: AxisQuantity::None,
            x: cut.tracked.iter().map(|p| p.rpm).collect(),
            data: Ordinates::Complex(
                cut.tracked
                    .iter()
                    .map(|p| crate::tmm::C64::new(p.re_m_s2, p.im_m_s2))
                    .collect(),
            ),
        });
    }
    datasets
}
