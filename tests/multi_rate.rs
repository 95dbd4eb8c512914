//! Multi-rate stepping (docs/physics.md, section 4): rapier steps the bodies at `dt_s`, each
//! chain takes `ceil(dt_s / chain_substep_max_s)` sub-steps inside it. The independent answer
//! is the steady solve: the time domain's order amplitudes on the viscoelastic standard scenes
//! at 3000 rpm, for body steps of 1, 2, 3 and 5 chain steps. The shipped viscoelastic scenes
//! use 3 (a body step of 5e-5 s).

use std::path::Path;

use mountsim::metrics::{harmonic, MetricsRecorder};
use mountsim::model::Model;
use mountsim::record::Recorder;
use mountsim::scene::SceneFile;
use mountsim::sim::{self, RunOptions};
use serde_json::{json, Value};

/// The chain step of every case, s (the shipped scenes' `chain_substep_max_s`).
const CHAIN_STEP_S: f64 = 2e-5;

/// The most chain steps per body step that keep every order within 0.5 %.
const ALLOWED_RATIO: usize = 5;

fn scene(name: &str, dt_s: f64, record_rate_hz: f64) -> Model {
    let text = std::fs::read_to_string(format!("scenes/{name}.json")).expect("shipped scene");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    v["time"]["dt_s"] = json!(dt_s);
    v["time"]["chain_substep_max_s"] = json!(CHAIN_STEP_S);
    v["time"]["record_rate_hz"] = json!(record_rate_hz);
    let file: SceneFile = serde_json::from_value(v).expect("scene parses");
    Model::from_scene(&file, Path::new(&format!("scenes/{name}.json"))).expect("valid scene")
}

/// The worst relative error of any mount's order amplitude against the steady solve.
fn worst_order_error(model: &Model) -> f64 {
    let mut m = MetricsRecorder::new(model.time.metrics_from_s, vec![]);
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut m];
        sim::run(model, &mut recorders, &RunOptions::default(), &mut || {
            Value::Null
        })
        .expect("run completes");
    }
    let linear = mountsim::linear::LinearModel::assemble(model);
    let rpm = 3000.0;
    let steady = linear.steady(model, rpm);
    let mut worst = 0.0f64;
    for o in &steady.orders {
        for (i, expected) in o.transmitted_m_s2.iter().enumerate() {
            let got = harmonic(
                &m.times_s,
                &m.transmitted_m_s2[i],
                o.frequency_hz,
                60.0 / rpm,
            );
            worst = worst.max((got.norm() - expected.norm()).abs() / expected.norm());
        }
    }
    worst
}

/// Body steps of 2e-5, 4e-5, 5e-5 and 1e-4 s (1, 2, 3 and 5 chain steps of at most 2e-5 s)
/// on the viscoelastic standard scenes at 3000 rpm: up to 5 chain steps per body step,
/// every mount's order amplitudes stay within 0.5 % of the steady solve (measured, periodic:
/// 7.1e-4, 1.3e-3, 1.5e-3 and 4.4e-3; before the sub-steps were centred on the body
/// instant, 7.1e-4, 2.2e-3, 3.6e-3 and 1.45e-2, and 3 was the most).
#[test]
fn multi_rate_stepping_keeps_the_orders_within_half_a_percent() {
    for name in ["standard-periodic-ve-3000rpm", "standard-plain-ve-3000rpm"] {
        let mut errors = Vec::new();
        for (dt, rate) in [
            (2e-5, 10_000.0),
            (4e-5, 12_500.0),
            (5e-5, 10_000.0),
            (1e-4, 10_000.0),
        ] {
            let model = scene(name, dt, rate);
            let ratio = model.time.chain_substeps;
            let err = worst_order_error(&model);
            eprintln!("{name}: body step {dt:e} s, {ratio} chain steps per body step: worst order error {err:.2e}");
            errors.push((ratio, err));
        }
        for (ratio, err) in errors {
            if ratio <= ALLOWED_RATIO {
                assert!(err < 0.005, "{name}: ratio {ratio}: {err}");
            }
        }
    }
}
