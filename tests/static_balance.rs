//! The static balance of the full nonlinear model (docs/physics.md, "The static balance of
//! the full model") on an asymmetric scene: an offset centre of mass, uneven attachment
//! points and tilted mount axes, so that the engine sits tilted at rest.
//!
//! Independent answers: an invariant (a scene without rotors released at its balance stays
//! at rest), a finite-difference Jacobian of the residual (the tangent stiffness Newton and
//! the linearisation use), and a long harmonic run (the steady state linearised about the
//! balance against the time domain, the orders fitted by least squares on the tail).

use std::path::PathBuf;

use mountsim::linear::{LinearModel, RestState};
use mountsim::metrics::{rms, MetricsRecorder};
use mountsim::record::Recorder;
use mountsim::sim::{self, RunOptions};
use mountsim::CheckedScene;
use nalgebra::{DMatrix, DVector, Vector3};
use serde_json::{json, Value};

/// The standard plain-rubber scene made asymmetric. The engine's centre of mass is offset,
/// its four attachment points are uneven, and each mount's axis is tilted (by 8 to 15
/// degrees), with the receiver points placed one mount length down each axis.
fn asymmetric_scene(rotors: bool, dt_s: f64, duration_s: f64) -> Value {
    let text = std::fs::read_to_string("scenes/standard-plain-3000rpm.json").expect("scene");
    let mut v: Value = serde_json::from_str(&text).expect("json");
    let mount_text = std::fs::read_to_string("scenes/mounts/plain-rubber.json").expect("mount");
    let mount: Value = serde_json::from_str(&mount_text).expect("json");
    let length_m: f64 = mount["cell"]
        .as_array()
        .expect("cell")
        .iter()
        .map(|s| s["length_m"].as_f64().expect("length"))
        .sum::<f64>()
        * mount["cells"].as_f64().expect("cells");
    v["engine"]["center_of_mass_m"] = json!([0.04, -0.03, 0.02]);
    let position = |body: &Value| {
        let p = &body["position_m"];
        Vector3::new(
            p[0].as_f64().expect("x"),
            p[1].as_f64().expect("y"),
            p[2].as_f64().expect("z"),
        )
    };
    let engine_position = position(&v["engine"]);
    let receiver_position = position(&v["receiver"]["body"]);
    let points = [
        ("front_left", [0.22, 0.16, -0.175], [0.25, 0.1, 1.0]),
        ("front_right", [0.18, -0.14, -0.16], [0.25, -0.1, 1.0]),
        ("rear_left", [-0.21, 0.13, -0.19], [-0.2, 0.05, 1.0]),
        ("rear_right", [-0.19, -0.155, -0.175], [-0.15, -0.12, 1.0]),
    ];
    for (i, (name, p, axis)) in points.iter().enumerate() {
        let a = Vector3::from(*axis).normalize();
        let top = engine_position + Vector3::from(*p);
        let bottom = top - a * length_m - receiver_position;
        v["engine"]["points_m"][name] = json!(p);
        v["receiver"]["body"]["points_m"][name] = json!([bottom.x, bottom.y, bottom.z]);
        let m = &mut v["mounts"][i];
        m["axis"] = json!(axis);
        m.as_object_mut().expect("mount").remove("mount_file");
        m["mount"] = mount.clone();
    }
    if !rotors {
        v["rotors"] = json!([]);
    }
    v["time"]["dt_s"] = json!(dt_s);
    v["time"]["chain_substep_max_s"] = json!(dt_s);
    v["time"]["record_rate_hz"] = json!(1.0 / (5.0 * dt_s));
    v["time"]["duration_s"] = json!(duration_s);
    v["time"]["metrics_from_s"] = json!(0.0);
    let time = v["time"].as_object_mut().expect("time");
    time.remove("test_duration_s");
    time.remove("test_metrics_from_s");
    v
}

fn load(v: &Value, name: &str) -> CheckedScene {
    let path: PathBuf = std::env::temp_dir().join(format!(
        "mountsim-static-balance-{}-{name}.json",
        std::process::id()
    ));
    std::fs::write(&path, serde_json::to_string_pretty(v).expect("json")).expect("write");
    let scene = mountsim::load(&path).expect("the asymmetric scene loads");
    let _ = std::fs::remove_file(&path);
    scene
}

fn run_from(model: &mountsim::model::Model, start: Option<&RestState>) -> MetricsRecorder {
    let mut m = MetricsRecorder::new(model.time.metrics_from_s, vec![]);
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut m];
        let options = RunOptions::default();
        match start {
            Some(s) => sim::run_from(model, s, &mut recorders, &options, &mut || Value::Null),
            None => sim::run(model, &mut recorders, &options, &mut || Value::Null),
        }
        .expect("run completes");
    }
    m
}

/// Released at the nonlinear balance, the scene without rotors stays at rest: every mount's
/// transmitted acceleration has an RMS below 1e-9 m/s^2 over 0.5 s. Started from the linear
/// equilibrium instead, it moves (the engine sits tilted by several mrad).
#[test]
fn an_asymmetric_scene_without_rotors_stays_at_rest() {
    let scene = load(&asymmetric_scene(false, 2e-5, 0.5), "rest");
    let tilt = scene.equilibrium.engine.rotation.angle();
    let m = run_from(&scene.model, Some(&scene.equilibrium));
    let worst = m
        .transmitted_m_s2
        .iter()
        .map(|x| rms(x))
        .fold(0.0, f64::max);
    let engine_rms = rms(&m.engine_m_s2);
    let linear_start = run_from(&scene.model, None);
    let worst_linear = linear_start
        .transmitted_m_s2
        .iter()
        .map(|x| rms(x))
        .fold(0.0, f64::max);
    eprintln!(
        "engine tilted {tilt:.4e} rad at rest; transmitted RMS from the nonlinear balance {worst:.3e} m/s^2 (engine {engine_rms:.3e}), from the linear equilibrium {worst_linear:.3e} m/s^2"
    );
    assert!(tilt > 1e-3, "the scene is meant to sit tilted ({tilt} rad)");
    assert!(worst < 1e-9, "transmitted RMS {worst} m/s^2 at rest");
    assert!(engine_rms < 1e-9, "engine RMS {engine_rms} m/s^2 at rest");
    assert!(
        worst_linear > 1e3 * worst.max(1e-15),
        "the linear start moves too little ({worst_linear}) for this test to tell the two apart"
    );
}

/// The residual vanishes at the balance (1e-12 of the weight), and the tangent stiffness
/// about it (`LinearModel::about`) is the Jacobian of the residual, checked by central
/// differences on every body DOF.
#[test]
fn the_balance_is_a_zero_of_the_residual_and_the_tangent_its_jacobian() {
    let scene = load(&asymmetric_scene(false, 2e-5, 0.5), "tangent");
    let (model, rest, linear) = (&scene.model, &scene.equilibrium, &scene.linear);
    let r = rest.residual(model, &linear.dofs);
    let weight: f64 = linear.gravity_load.iter().map(|g| g.abs()).sum();
    eprintln!("residual {:.3e} N of the weight {weight:.3e} N", r.amax());
    assert!(r.amax() < 1e-12 * weight, "residual {}", r.amax());
    let nb = linear.dofs.bodies();
    let mut worst = 0.0f64;
    for j in 0..nb {
        let h = if j % 6 < 3 { 1e-7 } else { 1e-6 };
        let shifted = |s: f64| {
            let mut dq = DVector::zeros(linear.dofs.total);
            dq[j] = s * h;
            rest.moved_by(model, &dq, &linear.dofs)
                .residual(model, &linear.dofs)
        };
        let column = (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
        for i in 0..linear.dofs.total {
            let scale = linear.stiffness.column(j).amax();
            let err = (-column[i] - linear.stiffness[(i, j)]).abs() / scale;
            worst = worst.max(err);
        }
    }
    eprintln!(
        "tangent against central differences: worst {worst:.3e} of each column's largest entry"
    );
    assert!(worst < 1e-6, "the tangent misses the Jacobian by {worst}");
}

/// The amplitude of each order in `x` (sampled at `t`), fitted by least squares together
/// with a constant and the free modes below `nuisance_hz`, whose start-up transient is still
/// ringing: columns `cos(w t)`, `sin(w t)` for each frequency.
fn fitted_amplitudes(t: &[f64], x: &[f64], orders_hz: &[f64], nuisance_hz: &[f64]) -> Vec<f64> {
    let freqs: Vec<f64> = orders_hz.iter().chain(nuisance_hz).copied().collect();
    let cols = 1 + 2 * freqs.len();
    // Hann weights on the rows: the window's side lobes fall off fast, so what the fit's
    // sinusoids do not capture (the slow decay of the free modes) leaks little into the
    // orders.
    let n = t.len();
    let weight =
        |i: usize| 0.5 * (1.0 - (std::f64::consts::TAU * (i as f64 + 0.5) / n as f64).cos());
    let a = DMatrix::from_fn(t.len(), cols, |i, j| {
        weight(i)
            * if j == 0 {
                1.0
            } else {
                let w = std::f64::consts::TAU * freqs[(j - 1) / 2];
                if (j - 1) % 2 == 0 {
                    (w * t[i]).cos()
                } else {
                    (w * t[i]).sin()
                }
            }
    });
    let b = DVector::from_fn(n, |i, _| weight(i) * x[i]);
    let c = a.svd(true, true).solve(&b, 1e-12).expect("least squares");
    (0..orders_hz.len())
        .map(|k| (c[1 + 2 * k].powi(2) + c[2 + 2 * k].powi(2)).sqrt())
        .collect()
}

/// The steady state linearised about the nonlinear balance against a long harmonic run of
/// the asymmetric scene at 3000 rpm: each mount's transmitted amplitude per order within
/// 0.05 %. The orders are fitted by Hann-weighted least squares on the last 2 s of a 3 s
/// run, with the slowly decaying free modes below 40 Hz as further sinusoids of the fit (the
/// start-up transient). The steady state about the unloaded geometry is printed beside it
/// (measured 2.2 % off on one order, against 2.9e-4 about the balance).
#[test]
fn steady_about_the_balance_matches_a_long_run() {
    // A step of 5e-6 s: the explicit dashpots' error is first order in the step (measured
    // 6e-4 on order 6 at 1e-5 s, 2.9e-4 at 5e-6 s).
    let dt = 5e-6;
    let v = asymmetric_scene(true, dt, 3.0);
    let scene = load(&v, "steady");
    let model = &scene.model;
    let rpm = 3000.0;
    let steady = scene.linear.steady(model, rpm);
    let unloaded = LinearModel::assemble(model).steady(model, rpm);
    let nuisance: Vec<f64> = scene
        .linear
        .modes()
        .iter()
        .map(|m| m.0)
        .filter(|f| *f < 40.0)
        .collect();
    let m = run_from(model, Some(&scene.equilibrium));
    let from = m.times_s.iter().position(|t| *t >= 1.0).expect("tail");
    let t = &m.times_s[from..];
    let orders_hz: Vec<f64> = steady.orders.iter().map(|o| o.frequency_hz).collect();
    let mut worst = 0.0f64;
    let mut worst_unloaded = 0.0f64;
    for i in 0..model.mounts.len() {
        let got = fitted_amplitudes(t, &m.transmitted_m_s2[i][from..], &orders_hz, &nuisance);
        for (k, o) in steady.orders.iter().enumerate() {
            let expected = o.transmitted_m_s2[i].norm();
            let err = (got[k] - expected).abs() / expected;
            let err_unloaded =
                (got[k] - unloaded.orders[k].transmitted_m_s2[i].norm()).abs() / expected;
            eprintln!(
                "mount {i} order {}: run {:.6e}, steady about the balance {expected:.6e} ({err:.2e}), about the unloaded geometry ({err_unloaded:.2e})",
                o.order, got[k]
            );
            worst = worst.max(err);
            worst_unloaded = worst_unloaded.max(err_unloaded);
        }
    }
    eprintln!("worst per order: {worst:.2e} about the balance, {worst_unloaded:.2e} about the unloaded geometry");
    assert!(worst < 5e-4, "worst order error {worst}");
}
