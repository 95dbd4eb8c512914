//! Exchange formats other tools read: Universal File Format dataset 58 ([`uff`]).

pub mod uff;

use crate::metrics::MetricsRecorder;
use crate::model::Model;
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
