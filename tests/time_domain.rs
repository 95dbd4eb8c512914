//! Level 3 and 4 of the validation ladder: the time domain (rapier bodies, symplectic
//! chains) against the linear model's direct frequency-domain solve, and against physical
//! invariants (static deflection, energy, modes, determinism).

use std::path::Path;

use mountsim::linear::LinearModel;
use mountsim::metrics::{harmonic, MetricsRecorder};
use mountsim::model::Model;
use mountsim::record::Recorder;
use mountsim::scene::SceneFile;
use mountsim::sim::{self, RunOptions, Simulation};
use serde_json::{json, Value};

mod common;
#[path = "common/swept_response.rs"]
mod swept_response;

fn scene_value(name: &str) -> Value {
    let text = std::fs::read_to_string(format!("scenes/{name}.json")).expect("shipped scene");
    serde_json::from_str(&text).expect("valid JSON")
}

fn model_of(v: &Value) -> Model {
    let file: SceneFile = serde_json::from_value(v.clone()).expect("scene parses");
    Model::from_scene(&file, Path::new("scenes/test-scene.json")).expect("valid scene")
}

fn run(model: &Model) -> MetricsRecorder {
    let mut m = MetricsRecorder::new(model.time.metrics_from_s, vec![]);
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut m];
        sim::run(model, &mut recorders, &RunOptions::default(), &mut || {
            Value::Null
        })
        .expect("run completes");
    }
    m
}

/// Harmonic amplitudes per mount and order from the time record against the steady solve,
/// and the RMS over the window against the steady RMS.
fn compare_with_steady(name: &str, amplitude_tolerance: f64) {
    let model = model_of(&scene_value(name));
    let m = run(&model);
    let linear = LinearModel::assemble(&model);
    let rpm = 3000.0;
    let steady = linear.steady(&model, rpm);
    let period = 60.0 / rpm;
    let mut worst = 0.0f64;
    for o in &steady.orders {
        for (i, expected) in o.transmitted_m_s2.iter().enumerate() {
            let got = harmonic(&m.times_s, &m.transmitted_m_s2[i], o.frequency_hz, period);
            // Amplitudes: the explicit dashpots act on the half-step velocity, which shifts
            // the phase of damped responses by about omega dt / 2 (0.02 rad at 300 Hz) while
            // leaving the amplitude within a few 1e-3.
            let err = (got.norm() - expected.norm()).abs() / expected.norm();
            worst = worst.max(err);
            assert!(
                err < amplitude_tolerance,
                "{name}: mount {i} order {}: time domain {got:.6e} ({:.6e}), steady {expected:.6e} ({:.6e}): error {err:.2e}",
                o.order, got.norm(), expected.norm()
            );
        }
    }
    let summary = m.summary();
    let expected_rms = steady.overall_transmitted_rms_m_s2(model.mounts.len());
    let rms_err = (summary.transmitted_rms_m_s2 - expected_rms).abs() / expected_rms;
    eprintln!("{name}: worst order amplitude error {worst:.2e}, RMS {:.6e} against steady {expected_rms:.6e} ({rms_err:.2e})", summary.transmitted_rms_m_s2);
    assert!(rms_err < 0.01, "{name}: RMS error {rms_err}");
}

#[test]
fn periodic_scene_time_domain_matches_steady_solve() {
    compare_with_steady("standard-periodic-3000rpm", 0.005);
}

#[test]
fn plain_scene_time_domain_matches_steady_solve() {
    compare_with_steady("standard-plain-3000rpm", 0.005);
}

/// The condensed steady solve (chains through their transfer matrices) against the dense
/// solve of the full system: the same numbers by two routes.
#[test]
fn condensed_steady_solve_equals_full_solve() {
    for name in ["standard-periodic-3000rpm", "standard-plain-3000rpm"] {
        let model = model_of(&scene_value(name));
        let linear = LinearModel::assemble(&model);
        for rpm in [1000.0, 3000.0, 5500.0] {
            let a = linear.steady(&model, rpm);
            let b = linear.steady_full(&model, rpm);
            for (oa, ob) in a.orders.iter().zip(&b.orders) {
                for (x, y) in oa
                    .transmitted_m_s2
                    .iter()
                    .zip(&ob.transmitted_m_s2)
                    .chain(oa.bottom_force_n.iter().zip(&ob.bottom_force_n))
                {
                    assert!(
                        (x - y).norm() <= 1e-8 * y.norm(),
                        "{name} {rpm} rpm order {}: {x} against {y}",
                        oa.order
                    );
                }
            }
        }
    }
}

/// Four identical mounts under a block on a fixed base, a harmonic force through the centre
/// of mass: each mount carries a quarter of the block and of the force, so the transmitted
/// force of one mount is the force transmissibility `1 / (T11 + omega^2 M T12)` of its
/// lumped chain (end masses included, viscous damping as in the time domain).
#[test]
fn fixed_base_force_transmissibility_matches_lumped_chain() {
    let mut v = scene_value("standard-periodic-3000rpm");
    let points = v["receiver"]["body"]["points_m"].clone();
    v["receiver"] = json!({ "fixed": { "points_m": points } });
    v["engine"]["position_m"] = json!([0.0, 0.0, 0.40]);
    let block_mass = 20.0;
    v["engine"]["mass_kg"] = json!(block_mass);
    let amplitude = 10.0;
    for (f_hz, in_pass_band) in [(200.0, true), (300.0, true), (900.0, false)] {
        v["rotors"] = json!([{ "name": "shaker", "type": "harmonic", "amplitude_n": amplitude, "order": 1, "direction": [0, 0, 1], "point_m": [0, 0, 0] }]);
        v["speed"] = json!({ "constant_rpm": f_hz * 60.0 });
        v["time"] = json!({ "duration_s": 1.0, "dt_s": 2.0e-5, "record_rate_hz": 10000.0, "metrics_from_s": 0.5 });
        let model = model_of(&v);
        let m = run(&model);
        let got = harmonic(&m.times_s, &m.bottom_force_n[0], f_hz, 1.0 / f_hz).norm();
        let mount = &model.mounts[0];
        let w = std::f64::consts::TAU * f_hz;
        let t = mount.chain.transfer_matrix(
            w,
            mountsim::tmm::Damping::Viscous {
                reference_omega_rad_s: std::f64::consts::TAU * mount.damping_reference_hz,
            },
        );
        let tr = mountsim::tmm::transmissibility(
            &t,
            mountsim::tmm::TransmissibilityKind::Force,
            mountsim::tmm::EndCondition::Mass {
                mass_kg: block_mass / 4.0,
            },
            w,
        );
        let expected = (tr * (amplitude / 4.0)).norm();
        let db = 20.0 * (got / expected).log10();
        eprintln!("{f_hz} Hz: transmitted force {got:.6e} N, lumped chain {expected:.6e} N ({db:+.4} dB), transmissibility {:.2} dB", 20.0 * tr.norm().log10());
        if in_pass_band {
            assert!(
                (got - expected).abs() < 0.005 * expected,
                "{f_hz} Hz: {got} against {expected}"
            );
        } else {
            assert!(
                20.0 * tr.norm().log10() < -40.0,
                "900 Hz is in the stop band"
            );
            assert!(db.abs() < 1.0, "{f_hz} Hz: {db} dB off");
        }
    }
}

/// The engine on four mounts on a fixed base sinks by its weight over the static stiffness,
/// plus each chain's own weight (node i's weight compresses the springs below it); with the
/// rotors off, nothing moves for a second.
#[test]
fn static_deflection_and_rest() {
    let mut v = scene_value("standard-periodic-3000rpm");
    let points = v["receiver"]["body"]["points_m"].clone();
    v["receiver"] = json!({ "fixed": { "points_m": points } });
    v["rotors"] = json!([]);
    v["time"] = json!({ "duration_s": 1.0, "dt_s": 2.0e-5, "record_rate_hz": 10000.0, "metrics_from_s": 0.0 });
    let model = model_of(&v);
    let mount = &model.mounts[0];
    let g = 9.81;
    let springs: Vec<f64> = mount
        .chain
        .springs()
        .iter()
        .map(|s| s.stiffness_n_m)
        .collect();
    let compliance_below = |node: usize| springs[node..].iter().map(|k| 1.0 / k).sum::<f64>();
    let masses = mount.chain.node_masses_kg();
    let weight_per_mount = model.engine.mass_kg * g / 4.0;
    let mut expected = weight_per_mount * compliance_below(0);
    for (i, m) in masses.iter().enumerate().take(masses.len() - 1).skip(1) {
        expected += m * g * compliance_below(i);
    }
    let mut sim = Simulation::new(&model).expect("equilibrium");
    let z0 = sim.engine_com_m().z;
    let sag = model.engine.world_com().z - z0;
    eprintln!("static deflection {sag:.9e} m, closed form {expected:.9e} m (weight/stiffness alone {:.9e} m)", weight_per_mount / mount.mount.static_stiffness_n_m());
    assert!(
        (sag - expected).abs() < 1e-9 * expected.max(1e-3) + 1e-12,
        "{sag} against {expected}"
    );
    let mut worst = 0.0f64;
    for _ in 0..50_000 {
        sim.step().expect("stable");
        worst = worst.max((sim.engine_com_m().z - z0).abs());
    }
    eprintln!("largest drift over 1 s: {worst:.3e} m");
    assert!(worst < 1e-9, "the engine moved {worst} m");
}

/// An undamped scene (no loss factors, no ground dashpots), rotors off, released from a
/// displaced position: the mechanical energy stays within 0.1 % over 1 s, and the energy of
/// the last 0.2 s is not lower or higher on average than that of the first 0.2 s by more than
/// the oscillation (no drift).
#[test]
fn undamped_energy_is_conserved() {
    let v = undamped_scene();
    let model = model_of(&v);
    let linear = LinearModel::assemble(&model);
    energy_test(&model, &linear);
}

/// The standard periodic scene without any damping or rotors.
fn undamped_scene() -> Value {
    let mut v = scene_value("standard-periodic-3000rpm");
    v["rotors"] = json!([]);
    for m in v["mounts"].as_array_mut().expect("mounts") {
        let mount_file = m["mount_file"].as_str().expect("file").to_string();
        let text = std::fs::read_to_string(format!("scenes/{mount_file}")).expect("mount");
        let mut mount: Value = serde_json::from_str(&text).expect("json");
        mount["materials"] = json!({
            "aluminium": { "based_on": "aluminium", "loss_factor": 0.0 },
            "rubber": { "based_on": "rubber", "loss_factor": 0.0 }
        });
        m.as_object_mut().expect("object").remove("mount_file");
        m["mount"] = mount;
    }
    for g in v["receiver"]["body"]["ground"]
        .as_array_mut()
        .expect("ground")
    {
        g["damping_n_s_m"] = json!([0.0, 0.0, 0.0]);
    }
    v
}

fn energy_test(model: &Model, linear: &LinearModel) {
    // Released from the static shape under an extra load (an upward force and a roll
    // moment on the engine, a sideways push on the receiver), so that the chains start in
    // their static shapes and the rigid-body modes ring.
    let q = common::loaded_static_shape(linear);
    // The energy of vibration is measured above the static equilibrium's.
    let equilibrium = Simulation::at_state(
        model,
        linear,
        &linear.static_equilibrium().expect("equilibrium"),
    )
    .potential_energy_j();
    let mut sim = Simulation::at_state(model, linear, &q);
    let mut energies = Vec::new();
    for _ in 0..150_000 {
        let before = sim.velocities();
        let potential = sim.potential_energy_j();
        sim.step().expect("stable");
        let kinetic = sim.kinetic_energy_of(&before.average(&sim.velocities()));
        energies.push(potential + kinetic - equilibrium);
    }
    let e0 = energies[0];
    let deviation = |range: std::ops::Range<usize>| {
        energies[range]
            .iter()
            .fold(0.0f64, |m, e| m.max((e - e0).abs()))
    };
    let first_second = deviation(0..50_000);
    let third_second = deviation(100_000..150_000);
    eprintln!("vibration energy {e0:.6e} J: largest deviation {:.3e} relative in the first second, {:.3e} in the third", first_second / e0, third_second / e0);
    assert!(
        first_second < 1e-3 * e0,
        "energy moved by {first_second} J of {e0} J in 1 s"
    );
    // No drift: the deviation stays bounded, it does not grow with time.
    assert!(
        third_second < 1e-3 * e0 && third_second < 2.0 * first_second + 1e-6 * e0,
        "energy drifts: {first_second} J then {third_second} J"
    );
}

/// The rigid-body modes of `mountsim modes` against free vibration: released along each
/// mode's shape (undamped), the motion's projection on that shape oscillates at the mode's
/// frequency, found as the peak of its Hann-windowed spectrum.
#[test]
fn free_vibration_peaks_match_the_modes() {
    let model = model_of(&undamped_scene());
    let linear = LinearModel::assemble(&model);
    let q_eq = linear.static_equilibrium().expect("equilibrium");
    let modes = linear.modes();
    for (f_mode, _, phi) in modes.iter().take(12) {
        let scale = 1e-4 / phi.rows(0, 12).amax();
        let q0 = &q_eq + phi * scale;
        let mut sim = Simulation::at_state(&model, &linear, &q0);
        let m_phi = &linear.mass * phi;
        let dt = model.time.dt_s;
        let (mut times, mut values) = (Vec::new(), Vec::new());
        let steps = (4.0 / dt) as usize;
        for i in 0..steps {
            if i % 5 == 0 {
                times.push(sim.time_s());
                values.push((sim.state_vector(&linear) - &q_eq).dot(&m_phi));
            }
            sim.step().expect("stable");
        }
        // The peak of |X(f)| by golden-section search around the mode.
        let magnitude = |f: f64| harmonic(&times, &values, f, times.len() as f64 * 5.0 * dt).norm();
        let (mut a, mut b) = (0.8 * f_mode, 1.2 * f_mode);
        let gr = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..80 {
            let c = b - gr * (b - a);
            let d = a + gr * (b - a);
            if magnitude(c) > magnitude(d) {
                b = d
            } else {
                a = c
            }
        }
        let f_peak = 0.5 * (a + b);
        eprintln!(
            "mode {f_mode:.4} Hz: free-vibration peak {f_peak:.4} Hz ({:+.3} %)",
            100.0 * (f_peak - f_mode) / f_mode
        );
        assert!(
            (f_peak - f_mode).abs() < 0.01 * f_mode,
            "mode {f_mode} Hz, peak {f_peak} Hz"
        );
    }
}

/// The same scene twice gives bit-identical metrics.
#[test]
fn runs_are_deterministic() {
    let mut v = scene_value("standard-periodic-3000rpm");
    v["time"]["duration_s"] = json!(0.3);
    v["time"]["metrics_from_s"] = json!(0.1);
    let model = model_of(&v);
    let a = run(&model);
    let b = run(&model);
    assert_eq!(a.summary(), b.summary());
    for (x, y) in a.transmitted_m_s2.iter().zip(&b.transmitted_m_s2) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}

/// The viscous standard run-ups from 1000 to 6000 rpm over 5 s (plain: the 3000 rpm scene run
/// up; periodic: the shipped one) against the linear model's exact response to the same swept
/// excitation (a direct frequency-domain solve, `tests/common/swept_response.rs`), in 500 rpm
/// bands from 1500 rpm: within 1 % in every band, and sample by sample (the RMS of the
/// difference over the reference's) within 1 % (measured: 0.17 % and 0.78 % at worst, both
/// in the periodic mount's crossing bands). Against the steady solve averaged over each
/// band's speeds, from 2000 rpm (t = 1 s, the start of the metric window, docs/physics.md
/// section 5: before it the sudden start still rings in the lightly damped rigid-body modes,
/// which the swept reference has and no steady solve can): within 1 % where the sweep is
/// quasi-steady. The periodic mount's dashpots give its first surge mode (115 Hz) a loss factor
/// of only 0.023, a half-power bandwidth of 2.7 Hz that order 2 sweeps through in 0.08 s, about
/// its decay time: the bands either side of the crossing (about 3460 rpm) are far from steady
/// (the swept response lags and rings), and the run follows the swept reference there too.
#[test]
fn run_up_matches_the_swept_response_in_rpm_bands() {
    let mut plain = scene_value("standard-plain-3000rpm");
    plain["speed"] = json!({ "run_up": { "start_rpm": 1000.0, "end_rpm": 6000.0, "start_s": 0.0, "end_s": 5.0 } });
    plain["time"] = json!({ "duration_s": 5.0, "dt_s": 2.0e-5, "record_rate_hz": 10000.0, "metrics_from_s": 0.0 });
    let mut periodic = scene_value("standard-periodic-runup");
    periodic["time"]["metrics_from_s"] = json!(0.0);
    for (name, v, crossing) in [
        ("plain", plain, None),
        ("periodic", periodic, Some((3500.0, 4500.0))),
    ] {
        let model = model_of(&v);
        let m = run(&model);
        let bands = swept_response::run_up_against_swept_reference(
            name,
            &v,
            &model,
            &m.times_s,
            &m.transmitted_m_s2,
        );
        for b in &bands {
            let quasi_steady = match crossing {
                Some((from, to)) => b.hi_rpm <= from || b.lo_rpm >= to,
                None => true,
            };
            if b.lo_rpm >= 2000.0 && quasi_steady {
                assert!(
                    b.run_vs_steady().abs() < 0.01,
                    "{name} {}-{} rpm: run against steady {:+.4}",
                    b.lo_rpm,
                    b.hi_rpm,
                    b.run_vs_steady()
                );
            }
        }
    }
}

/// The start from rest of a lightly damped, sub-stepped scene (the fig8 geometric mounts, two
/// chain sub-steps per body step) at a constant 3000 rpm against the linear model's exact
/// response to the forces switched on at t = 0 (`tests/common/swept_response.rs`, sampled at
/// the record rate): the transmitted RMS over 0.6-1.2 s, where the start-up still rings,
/// within 1e-3 (measured 1.0e-4), and sample by sample within 2 % (measured 0.92 %). Before
/// the chain's sub-steps were centred on the body instant, their forces led the bodies by
/// half a sub-step, a dashpot that shortened the ringing: 1.3 % off in RMS here.
#[test]
fn start_up_from_rest_matches_the_linear_response() {
    let mut v = scene_value("standard-fig8-3000rpm");
    v["time"]["metrics_from_s"] = json!(0.0);
    v["time"]["duration_s"] = json!(1.2);
    let model = model_of(&v);
    assert_eq!(model.time.chain_substeps, 2);
    let m = run(&model);
    let linear = LinearModel::assemble(&model);
    let rotors = swept_response::scene_rotors(&v);
    let rpm = v["speed"]["constant_rpm"]
        .as_f64()
        .expect("a constant speed");
    let constant = swept_response::SceneRunUp {
        start_rpm: rpm,
        end_rpm: rpm,
        start_s: 0.0,
        end_s: 1.0,
    };
    let rate = model.time.record_rate_hz;
    let reference = swept_response::swept_response(
        &linear,
        |t| swept_response::engine_force(&rotors, &constant, t),
        1.2,
        rate,
        12.0,
    );
    let (mut run_ms, mut reference_ms, mut difference_ms) = (0.0, 0.0, 0.0);
    for (k, &t) in m.times_s.iter().enumerate() {
        if !(0.6..1.2).contains(&t) {
            continue;
        }
        let j = (t * rate).round() as usize;
        for (run_i, reference_i) in m.transmitted_m_s2.iter().zip(&reference.transmitted_m_s2) {
            run_ms += run_i[k] * run_i[k];
            reference_ms += reference_i[j] * reference_i[j];
            difference_ms += (run_i[k] - reference_i[j]).powi(2);
        }
    }
    let rms_error = (run_ms / reference_ms).sqrt() - 1.0;
    let difference = (difference_ms / reference_ms).sqrt();
    eprintln!("fig8 from rest, 0.6-1.2 s: RMS {rms_error:+.2e}, difference {difference:.2e}");
    assert!(
        rms_error.abs() < 1e-3 && difference < 0.02,
        "{rms_error} {difference}"
    );
}
