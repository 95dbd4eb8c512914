//! The energy balance of a run (docs/physics.md, section 14) against independent answers:
//! what a snubber's contact dissipates against the closed-form Hunt-Crossley restitution; a
//! free undamped system, whose balance must close with nothing dissipated; the mean input
//! power of a steady harmonic run against the linear steady solve; and the balance in
//! `run --json`.

mod common;

use mountsim::linear::LinearModel;
use mountsim::model::{Model, Receiver};
use mountsim::mount::hunt_crossley_restitution;
use mountsim::record::{ContactPhase, EnergyBalance};
use mountsim::scene::SceneFile;
use mountsim::sim::Simulation;
use nalgebra::Vector3;
use num_complex::Complex64;
use serde_json::{json, Value};

fn scene_value(path: &str) -> Value {
    let text = std::fs::read_to_string(common::root().join(path)).expect("scene");
    serde_json::from_str(&text).expect("valid JSON")
}

/// The model of `v`, its mount files read relative to `scenes/` (or the drop scene's folder).
fn model_of(v: &Value, beside: &str) -> Model {
    let file: SceneFile = serde_json::from_value(v.clone()).expect("scene parses");
    Model::from_scene(&file, &common::root().join(beside)).expect("valid scene")
}

/// (a) The drop of tests/snubber/drop.json (a 120 kg block on four very soft lossless mounts
/// meeting four compression stops together) with Hunt-Crossley damping `alpha`: the contact
/// takes `(1 - e^2) m v_in^2 / 2` of the block's kinetic energy, `e` the closed-form
/// restitution at the speed it arrives with. The run's balance must book that, within 1 %,
/// as the snubbers' dissipation, and nothing as the mounts'.
#[test]
fn snubber_contact_dissipates_the_closed_form_energy() {
    for (alpha, speed) in [(0.5, 0.3), (2.0, 0.3), (1.0, 0.8)] {
        let mut v = scene_value("tests/snubber/drop.json");
        for m in v["mounts"].as_array_mut().expect("mounts") {
            m["snubber"]["hunt_crossley_damping_s_m"] = json!(alpha);
        }
        let model = model_of(&v, "tests/snubber/drop.json");
        let mut sim = Simulation::new(&model).expect("at rest");
        sim.set_engine_velocity(Vector3::new(0.0, 0.0, -speed));
        let mut engage = None;
        let mut releases = 0;
        let mut after_release = 0;
        while after_release < 250 {
            sim.step().expect("stable");
            for e in &sim.last_outputs().contacts {
                match e.phase {
                    ContactPhase::Engage => {
                        engage.get_or_insert(e.penetration_rate_m_s);
                    }
                    ContactPhase::Release => releases += 1,
                }
            }
            if releases == 4 {
                after_release += 1;
            }
            assert!(sim.time_s() < 0.5, "the block never left the stops");
        }
        let v_in = engage.expect("the stops closed");
        let e = hunt_crossley_restitution(alpha, v_in);
        let closed_form_j = (1.0 - e * e) * 0.5 * model.engine.mass_kg * v_in * v_in;
        let b = sim.energy_balance();
        let error = b.dissipated_j.snubbers / closed_form_j - 1.0;
        println!(
            "alpha {alpha} s/m, v_in {v_in:.5} m/s, e {e:.5}: snubbers dissipated {:.6e} J, closed form {closed_form_j:.6e} J (error {error:.2e}); mounts {:.2e} J, residual {:.2e} J ({:.2e})",
            b.dissipated_j.snubbers, b.dissipated_j.mounts, b.residual_j, b.relative_residual
        );
        assert!(error.abs() < 0.01, "dissipation error {error:.3e}");
        assert!(b.dissipated_j.mounts.abs() < 1e-9 * closed_form_j);
        assert!(b.relative_residual.abs() < 1e-6, "{b:?}");
    }
}

/// The standard periodic scene without any damping (no loss factors, no ground dashpots) or
/// rotors.
fn undamped_scene() -> Value {
    let mut v = scene_value("scenes/standard-periodic-3000rpm.json");
    v["rotors"] = json!([]);
    for m in v["mounts"].as_array_mut().expect("mounts") {
        let file = m["mount_file"].as_str().expect("file").to_string();
        let mut mount = scene_value(&format!("scenes/{file}"));
        mount["materials"] = json!({
            "aluminium": { "based_on": "aluminium", "loss_factor": 0.0 },
            "rubber": { "based_on": "rubber", "loss_factor": 0.0 }
        });
        let m = m.as_object_mut().expect("object");
        m.remove("mount_file");
        m.insert("mount".into(), mount);
    }
    for g in v["receiver"]["body"]["ground"]
        .as_array_mut()
        .expect("ground")
    {
        g["damping_n_s_m"] = json!([0.0, 0.0, 0.0]);
    }
    v
}

/// (b) A free undamped system: the standard periodic scene without damping or rotors,
/// released from its static shape under an extra load (a lift and a roll moment on the
/// engine, a push on the receiver), so that the engine rolls and the rigid-body modes ring
/// and pass their energy to and fro between the bodies, the chains and the springs. Nothing
/// is dissipated, so the stored energy must not change: the residual over 1 s stays below
/// 1e-6 of the peak kinetic energy of the bodies at every instant. (The chains' share of the
/// balance is exact to rounding, and the bodies' translation too; what is left is second
/// order in the step: the rotations and the sub-stepped chains' coupling to the bodies.)
#[test]
fn undamped_run_conserves_energy() {
    let model = model_of(&undamped_scene(), "scenes/test-scene.json");
    let linear = LinearModel::assemble(&model);
    let q = common::loaded_static_shape(&linear);
    let mut sim = Simulation::at_state(&model, &linear, &q);
    let mut worst = EnergyBalance::default();
    let mut peak_stored_change_j: f64 = 0.0;
    for i in 0..50_000 {
        sim.step().expect("stable");
        if i % 50 == 0 {
            let b = sim.energy_balance();
            if b.relative_residual.abs() > worst.relative_residual.abs() {
                worst = b;
            }
            peak_stored_change_j = peak_stored_change_j.max(b.stored_change_j.abs());
        }
    }
    let end = sim.energy_balance();
    let exchanged_j = end.residual_j / end.relative_residual;
    println!(
        "undamped: energy exchanged (peak kinetic) {exchanged_j:.4e} J; worst residual {:.3e} J ({:.2e}) at {:.3} s; largest stored change {peak_stored_change_j:.3e} J; dissipated {:?}",
        worst.residual_j, worst.relative_residual, worst.window_s[1], end.dissipated_j
    );
    assert!(worst.relative_residual.abs() < 1e-6, "{worst:?}");
    assert_eq!(end.input_work_j, 0.0);
    assert!(end.dissipated_j.total.abs() < 1e-9 * exchanged_j, "{end:?}");
    assert!(end.dissipated_j.ground.abs() < 1e-12 * exchanged_j);
}

/// (c) A damped harmonic run: the standard periodic scene at 3000 rpm with its two rotors
/// moved to the engine's centre of mass (orders 1 and 2; the accessory shaft off the centre
/// left out), so that the excitation is a force without a moment. Once the start has rung down, the
/// run's input work over whole crank revolutions, divided by their time, is the mean input
/// power of the linear steady solve, `sum_n Re(F_n . conj(V_n)) / 2` with `V_n` the engine's
/// velocity phasor of order n; over the same revolutions the stored energy comes back, so
/// what the mounts and the ground dashpots dissipate is that power too, within 1 %.
#[test]
fn harmonic_run_dissipates_the_steady_input_power() {
    let mut v = scene_value("scenes/standard-periodic-3000rpm.json");
    v["rotors"] = json!(v["rotors"]
        .as_array()
        .expect("rotors")
        .iter()
        .filter(|r| r["point_m"] == json!([0, 0, 0]))
        .cloned()
        .collect::<Vec<_>>());
    let mut model = model_of(&v, "scenes/test-scene.json");
    assert_eq!(model.rotors.len(), 2);
    // The engine's centre of mass sits a little below the frame origin the rotors are given
    // at: the mounts' top node masses belong to the block.
    for r in &mut model.rotors {
        r.point_m = model.engine.center_of_mass_m;
    }
    let linear = LinearModel::assemble(&model);
    let rpm = 3000.0;
    let omega = rpm * std::f64::consts::TAU / 60.0;
    let steady = linear.steady(&model, rpm);
    let mut power_w = 0.0;
    for o in &steady.orders {
        let f = linear.excitation(&model, o.order, omega);
        assert!((3..6).all(|k| f[k].norm() < 1e-12 * f[2].norm().max(f[1].norm())));
        let w = o.order * omega;
        let velocity = o
            .engine_acceleration_m_s2
            .map(|a| a / Complex64::new(0.0, w));
        let p: f64 = (0..3).map(|k| 0.5 * (f[k] * velocity[k].conj()).re).sum();
        let reactive: f64 = (0..3).map(|k| 0.5 * f[k].norm() * velocity[k].norm()).sum();
        println!(
            "order {}: mean input power {p:.6e} W, {:.3e} of |F| |V| / 2",
            o.order,
            p / reactive
        );
        power_w += p;
    }
    let mut sim = Simulation::new(&model).expect("equilibrium");
    let dt = model.time.dt_s;
    let revolution_steps = ((60.0 / rpm) / dt).round() as usize;
    assert!(((60.0 / rpm) / dt - revolution_steps as f64).abs() < 1e-9);
    let settle = 150 * revolution_steps;
    let window = 50 * revolution_steps;
    for _ in 0..settle {
        sim.step().expect("stable");
    }
    let a = sim.energy_balance();
    for _ in 0..window {
        sim.step().expect("stable");
    }
    let b = sim.energy_balance();
    let span_s = b.window_s[1] - a.window_s[1];
    let input_w = (b.input_work_j - a.input_work_j) / span_s;
    let dissipated_w = (b.dissipated_j.total - a.dissipated_j.total) / span_s;
    let stored_j = b.stored_change_j - a.stored_change_j;
    println!(
        "steady input power {power_w:.6e} W; run over {span_s:.3} s: input {input_w:.6e} W ({:.2e}), dissipated {dissipated_w:.6e} W ({:.2e}: mounts {:.4e} J, ground {:.4e} J), stored change {stored_j:.3e} J, residual {:.3e} J",
        input_w / power_w - 1.0,
        dissipated_w / power_w - 1.0,
        b.dissipated_j.mounts - a.dissipated_j.mounts,
        b.dissipated_j.ground - a.dissipated_j.ground,
        b.residual_j - a.residual_j
    );
    assert!((input_w / power_w - 1.0).abs() < 0.01);
    assert!((dissipated_w / power_w - 1.0).abs() < 0.01);
    assert!(matches!(model.receiver, Receiver::Body { .. }));
}

/// The shipped key-off with snubbers through the binary: `run --json` reports the balance,
/// its parts add up, the stops dissipate, and the residual is small against what the run moved.
#[test]
fn run_json_reports_the_energy_balance() {
    let out = common::mountsim(&[
        "run",
        "scenes/snubbers/standard-periodic-keyoff-snubbers.json",
        "--quiet",
        "--json",
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let summary: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let e = &summary["energy"];
    let f = |v: &Value| v.as_f64().unwrap_or_else(|| panic!("a number: {e}"));
    let input = f(&e["input_work_j"]);
    let d = &e["dissipated_j"];
    let total = f(&d["total"]);
    assert!((total - f(&d["mounts"]) - f(&d["snubbers"]) - f(&d["ground"])).abs() <= 1e-12 * total);
    let residual = f(&e["residual_j"]);
    assert!((input - total - f(&e["stored_change_j"]) - residual).abs() <= 1e-9 * input.abs());
    println!("key-off with snubbers: {e}");
    assert!(f(&d["snubbers"]) > 0.0 && f(&d["mounts"]) > 0.0 && f(&d["ground"]) > 0.0);
    assert!(f(&e["relative_residual"]).abs() < 1e-3, "{e}");
    assert_eq!(e["window_s"][0], json!(0.0));
}
