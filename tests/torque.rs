//! Torque excitation (docs/physics.md, section 11): the time domain against the steady solve
//! per order, and the static roll under a mean torque against the closed form of the linear
//! mount system.

use std::path::Path;

use mountsim::linear::LinearModel;
use mountsim::metrics::{harmonic, MetricsRecorder};
use mountsim::record::Recorder;
use mountsim::sim::{self, RunOptions, Simulation};
use serde_json::{json, Value};

fn scene_value(name: &str) -> Value {
    let text = std::fs::read_to_string(format!("scenes/{name}.json")).expect("shipped scene");
    serde_json::from_str(&text).expect("valid JSON")
}

/// Writes `v` into `dir` and loads it.
fn load(dir: &Path, v: &Value) -> mountsim::CheckedScene {
    let path = dir.join("scene.json");
    std::fs::write(&path, serde_json::to_string(v).expect("JSON")).expect("written");
    mountsim::load(&path).expect("a valid scene")
}

/// The standard periodic scene at 3000 rpm with its rotors replaced by a pure harmonic crank
/// torque about x: orders 2 and 4 (50 N m at 30 deg, 20 N m at -60 deg). Each mount's
/// transmitted acceleration per order from the time record (a Fourier projection over the
/// window) against the steady solve.
#[test]
fn harmonic_torque_run_matches_steady_per_order() {
    harmonic_case(None);
}

/// The same with a mean torque of 100 N m, which rolls the engine by 1.3 deg: the run starts
/// at the static balance and the steady solve is linearised about it. (Linearised about the
/// unloaded reference instead, left and right mounts differed from the run by +-8 %: at the
/// rolled pose a roll also moves the mount points vertically by `h theta_0 delta_theta`.)
#[test]
fn harmonic_torque_at_a_rolled_working_point_matches_steady_per_order() {
    harmonic_case(Some(100.0));
}

fn harmonic_case(mean_n_m: Option<f64>) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut v = scene_value("standard-periodic-3000rpm");
    v["rotors"] = json!([]);
    v["torques"] = json!([{
        "name": "firing",
        "axis": [1, 0, 0],

        "orders": [
            { "order": 2, "amplitude_n_m": 50.0, "phase_deg": 30.0 },
            { "order": 4, "amplitude_n_m": 20.0, "phase_deg": -60.0 }
        ]
    }]);
    if let Some(t) = mean_n_m {
        v["torques"][0]["mean"] = json!({ "constant_n_m": t });
    }
    for m in v["mounts"].as_array_mut().expect("mounts") {
        m["mount_file"] = json!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/mounts/fig10-material.json"
        ));
    }
    let scene = load(dir.path(), &v).with_test_window(true);
    let model = &scene.model;
    let mut metrics = MetricsRecorder::new(model.time.metrics_from_s, vec![]);
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
        sim::run(model, &mut recorders, &RunOptions::default(), &mut || {
            Value::Null
        })
        .expect("run completes");
    }
    let rpm = 3000.0;
    let steady = scene.linear.steady(model, rpm);
    assert_eq!(
        steady.orders.iter().map(|o| o.order).collect::<Vec<_>>(),
        [2.0, 4.0]
    );
    let period = 60.0 / rpm;
    for o in &steady.orders {
        for (i, expected) in o.transmitted_m_s2.iter().enumerate() {
            let got = harmonic(
                &metrics.times_s,
                &metrics.transmitted_m_s2[i],
                o.frequency_hz,
                period,
            );
            let err = (got.norm() - expected.norm()).abs() / expected.norm();
            eprintln!(
                "order {} mount {i}: run {:.6e}, steady {:.6e} m/s^2 ({:+.3} %)",
                o.order,
                got.norm(),
                expected.norm(),
                100.0 * (got.norm() - expected.norm()) / expected.norm()
            );
            assert!(err < 0.005, "order {} mount {i}: error {err:.2e}", o.order);
        }
    }
}

/// An engine of 120 kg on four plain rubber mounts (`k = E A / L` each, 8 elements) at
/// `(+-0.2, +-0.15, -h)` from its centre of mass, vertical, shear springs `k_s`, on a fixed
/// base, under a mean crank torque `T` about x. The block feels `-T`. In the coordinates
/// `(y, theta_x)` the mounts' shear gives `K_yy = 4 k_s`, `K_y theta = 4 k_s h`,
/// `K_theta theta = 4 k_s h^2 + 4 k b^2 - h W` (`b = 0.15`; the last term is the geometric
/// stiffness of the weight `W` the mounts carry, applied `h` below the centre of mass), so the
/// engine translates to take the shear and turns by
/// `theta_x = -T / (4 k b^2 - h W)`, whatever `k_s`.
fn static_roll_case(dir: &Path, height_m: f64, torque_n_m: f64) -> (f64, f64) {
    let corners = [
        ("front_left", 0.2, 0.15),
        ("front_right", 0.2, -0.15),
        ("rear_left", -0.2, 0.15),
        ("rear_right", -0.2, -0.15),
    ];
    let (diameter, length, modulus) = (0.043f64, 0.075, 2.45e6);
    let mut engine_points = serde_json::Map::new();
    let mut receiver_points = serde_json::Map::new();
    let mut mounts = Vec::new();
    for (name, x, y) in corners {
        engine_points.insert(name.into(), json!([x, y, -height_m]));
        receiver_points.insert(name.into(), json!([x, y, 0.4 - height_m - length]));
        mounts.push(json!({
            "name": name, "engine_point": name, "receiver_point": name, "axis": [0, 0, 1],
            "mount": { "cell": [{ "material": "rubber", "diameter_m": diameter, "length_m": length }], "cells": 1 },
            "lumping": { "cell": [8] },
            "lateral_stiffness_n_m": 20000.0,
            "damping_reference_hz": 50.0
        }));
    }
    let v = json!({
        "engine": {
            "mass_kg": 120.0,
            "inertia": { "uniform_box": { "size_m": [0.5, 0.4, 0.35] } },
            "position_m": [0, 0, 0.4],
            "points_m": engine_points
        },
        "torques": [{ "axis": [1, 0, 0], "mean": { "rpm_table": [[0, torque_n_m], [6000, torque_n_m]] } }],
        "speed": { "constant_rpm": 800.0 },
        "mounts": mounts,
        "receiver": { "fixed": { "points_m": receiver_points } },
        "time": { "duration_s": 0.3, "metrics_from_s": 0.1, "dt_s": 2e-5, "chain_substep_max_s": 2e-6 }
    });
    let scene = load(dir, &v);
    let k = modulus * std::f64::consts::PI * diameter * diameter / 4.0 / length;
    let weight = scene.model.engine.mass_kg * 9.81;
    let expected = -torque_n_m / (4.0 * k * 0.15 * 0.15 - height_m * weight);
    let rest = scene.equilibrium.engine.rotation.scaled_axis();
    // The time domain holds it: released at the equilibrium, 0.3 s later the engine has not
    // moved (it would ring at its roll mode if the start were not its rest).
    let mut sim = Simulation::at_rest(&scene.model, &scene.equilibrium);
    for _ in 0..15_000 {
        sim.step().expect("stable");
    }
    let linear = LinearModel::assemble(&scene.model);
    let later = sim.state_vector(&linear)[3];
    eprintln!(
        "h = {height_m} m, T = {torque_n_m} N m: static roll {:.6e} rad, after 0.3 s {later:.6e}, closed form {expected:.6e} ({:+.4} %)",
        rest.x,
        100.0 * (rest.x - expected) / expected
    );
    (rest.x / expected, later / expected)
}

#[test]
fn static_roll_under_a_mean_torque_matches_the_closed_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    for (height_m, torque_n_m) in [(0.0, 150.0), (0.175, 150.0), (0.175, -80.0)] {
        let (statics, later) = static_roll_case(dir.path(), height_m, torque_n_m);
        assert!((statics - 1.0).abs() < 0.005, "static ratio {statics}");
        assert!((later - 1.0).abs() < 0.005, "time-domain ratio {later}");
    }
}

/// The shipped inline-4 example holds the figures its description states: at each tabulated
/// speed, order 2 is `1.830 T_mean e^(-i 86.6 deg) + 1.850e-3 omega^2 e^(i 90 deg)` and order 4
/// `0.840 T_mean e^(-i 107.8 deg) + 8.76e-5 omega^2 e^(i 90 deg)` (the table rounds to
/// 0.01 N m and 0.01 deg). `steady` runs on it with the torque's orders.
#[test]
fn the_inline4_example_holds_its_stated_figures() {
    use num_complex::Complex64;
    let scene = mountsim::load(Path::new(
        "scenes/torque/standard-periodic-inline4-runup.json",
    ))
    .expect("shipped");
    let torque = &scene.model.torques[0];
    let mean = match &torque.mean {
        Some(mountsim::model::MeanTorque::AgainstRpm(t)) => t.clone(),
        other => panic!("a mean against rpm, got {other:?}"),
    };
    let part = |ratio: f64, phase_deg: f64, inertia: f64, rpm: f64| {
        let w = rpm * std::f64::consts::TAU / 60.0;
        Complex64::from_polar(ratio * mean.real_at(rpm), phase_deg.to_radians())
            + Complex64::new(0.0, inertia * w * w)
    };
    for rpm in [800.0, 1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0] {
        for (o, expected) in torque.orders.iter().zip([
            part(1.8297, -86.60, 1.8500e-3, rpm),
            part(0.8402, -107.76, 8.755e-5, rpm),
        ]) {
            let got = o.amplitude.at(rpm);
            assert!(
                (got - expected).norm() < 0.01 + 2e-4 * expected.norm(),
                "order {} at {rpm} rpm: {got} against {expected}",
                o.order
            );
        }
    }
    let steady = scene.linear.steady(&scene.model, 3000.0);
    assert_eq!(
        steady.orders.iter().map(|o| o.order).collect::<Vec<_>>(),
        [1.0, 2.0, 4.0, 6.0]
    );
}
