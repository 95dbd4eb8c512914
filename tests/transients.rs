//! Transients (docs/physics.md, section 13): key-on, key-off, tip-in and tip-out on the
//! standard scene, checked against independent answers.
//!
//! - Key-off: the time domain's decaying response through the roll mode against the linear
//!   model's modal response under the same force history, computed by modal superposition
//!   (each mode integrated exactly over each step with the force held, no time stepping of
//!   the coupled system).
//! - The transient metrics against two-pass computations from the recorded series, and the
//!   static deflection and working-point roll against their closed forms.
//! - The scene fields: firing from a stated rpm, a fuel cut, a load step.

use std::path::Path;

mod common;

use mountsim::metrics::{transient::RunningMeanSquares, TransientRecorder};
use mountsim::record::{Recorder, RunInfo, RunOutcome, Sample};
use mountsim::sim::{self, RunOptions};
use nalgebra::{DMatrix, DVector, Matrix2, UnitQuaternion, Vector2, Vector3};

/// What the test keeps of a run: times, the engine's roll about x, the transmitted
/// acceleration of every mount.
#[derive(Default)]
struct Trace {
    times_s: Vec<f64>,
    roll_rad: Vec<f64>,
    transmitted_m_s2: Vec<Vec<f64>>,
}

impl Recorder for Trace {
    fn start(&mut self, info: &RunInfo) -> mountsim::Result<()> {
        self.transmitted_m_s2 = vec![Vec::new(); info.mount_names.len()];
        Ok(())
    }
    fn record(&mut self, s: &Sample<'_>) -> mountsim::Result<()> {
        let q = s.engine.orientation_xyzw;
        let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
        self.times_s.push(s.time_s);
        self.roll_rad.push(r.scaled_axis().x);
        for (v, m) in self.transmitted_m_s2.iter_mut().zip(s.mounts) {
            v.push(m.transmitted_acceleration_m_s2);
        }
        Ok(())
    }
    fn finish(&mut self, _: &RunOutcome) -> mountsim::Result<()> {
        Ok(())
    }
}

fn run(scene: &mountsim::CheckedScene, extra: &mut [&mut dyn Recorder]) -> Trace {
    let mut trace = Trace::default();
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut trace];
        for r in extra.iter_mut() {
            recorders.push(&mut **r);
        }
        sim::run_from(
            &scene.model,
            &scene.equilibrium,
            &mut recorders,
            &RunOptions::default(),
            &mut || serde_json::Value::Null,
        )
        .expect("the run completes");
    }
    trace
}

/// The linear model's response to the scene's rotors and torques by modal superposition:
/// `M q'' + C q' + K q = f(t)` about the static balance, from rest, with the mass-normalised
/// undamped modes `phi_i` and their modal damping `c_i = phi_i^T C phi_i` (the off-diagonal
/// terms of `Phi^T C Phi` left out; their largest relative size is returned). Each modal
/// equation `eta'' + c_i eta' + w_i^2 eta = phi_i^T f` is advanced exactly over each body
/// step with the force of the step's start held, as the time domain holds it:
/// `z+ = e^(A h) z + A^-1 (e^(A h) - I) b p`. Returns the roll change about x and each
/// mount's transmitted acceleration at every `record_every`-th step.
fn modal_response(scene: &mountsim::CheckedScene) -> (Trace, f64) {
    let model = &scene.model;
    let linear = &scene.linear;
    let modes = linear.modes();
    let h = model.time.dt_s;
    let steps = (model.time.duration_s / h).round() as usize;
    let every = model.time.record_every;
    let turn = scene.equilibrium.engine.rotation;
    let com = model.engine.center_of_mass_m;
    let n = modes.len();
    // Per mode: the step matrices and the engine rows of the shape.
    struct Mode {
        phi: DVector<f64>,
        phi_engine: [f64; 6],
        decay: Matrix2<f64>,
        load: Vector2<f64>,
        omega2: f64,
        c: f64,
    }
    let mut worst_coupling = 0.0f64;
    let shapes: Vec<&DVector<f64>> = modes.iter().map(|m| &m.2).collect();
    let omegas: Vec<f64> = modes.iter().map(|m| std::f64::consts::TAU * m.0).collect();
    let low: Vec<usize> = (0..low_count(&modes)).collect();
    for &i in &low {
        for &j in &low {
            if i != j {
                let cij = shapes[i].dot(&(&linear.damping * shapes[j]));
                worst_coupling =
                    worst_coupling.max(cij.abs() / (2.0 * (omegas[i] * omegas[j]).sqrt()));
            }
        }
    }
    // The modes below COUPLED_HZ form one block coupled through their modal damping
    // matrix, `y' = A y + B p` with `y = (eta, eta')`; the others are decoupled.
    let low_n = low_count(&modes);
    let phi_low: Vec<DVector<f64>> = modes[..low_n].iter().map(|m| m.2.clone()).collect();
    let mut a = DMatrix::<f64>::zeros(2 * low_n, 2 * low_n);
    for i in 0..low_n {
        a[(i, low_n + i)] = 1.0;
        a[(low_n + i, i)] = -omegas[i] * omegas[i];
        for j in 0..low_n {
            a[(low_n + i, low_n + j)] = -phi_low[i].dot(&(&linear.damping * &phi_low[j]));
        }
    }
    let block_decay = (&a * h).exp();
    let block_load = a.clone().try_inverse().expect("no free modes")
        * (&block_decay - DMatrix::<f64>::identity(2 * low_n, 2 * low_n));
    let mut y = DVector::<f64>::zeros(2 * low_n);
    let modes: Vec<Mode> = modes
        .iter()
        .map(|(f, _, phi)| {
            let w = std::f64::consts::TAU * f;
            let mass = phi.dot(&(&linear.mass * phi));
            assert!((mass - 1.0).abs() < 1e-9, "mass-normalised shapes");
            let c = phi.dot(&(&linear.damping * phi));
            let a = Matrix2::new(0.0, 1.0, -w * w, -c);
            let decay = (a * h).exp();
            let inverse = a.try_inverse().expect("no free modes");
            let load = inverse * (decay - Matrix2::identity()) * Vector2::new(0.0, 1.0);
            Mode {
                phi: phi.clone(),
                phi_engine: [phi[0], phi[1], phi[2], phi[3], phi[4], phi[5]],
                decay,
                load,
                omega2: w * w,
                c,
            }
        })
        .collect();
    let mut z = vec![Vector2::zeros(); n];
    let mut trace = Trace {
        transmitted_m_s2: vec![Vec::new(); model.mounts.len()],
        ..Trace::default()
    };
    let nb = linear.dofs.bodies();
    for k in 0..steps {
        let t = k as f64 * h;
        let (theta, omega, omega_dot) = model.speed.state(t);
        let mut force = Vector3::zeros();
        let mut moment = turn * model.engine_torque_n_m(t, theta, omega);
        for r in &model.rotors {
            let f = turn * r.force_n(theta, omega, omega_dot);
            force += f;
            moment += (turn * (r.point_m - com)).cross(&f);
        }
        let generalised = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
        let p: Vec<f64> = modes
            .iter()
            .map(|m| (0..6).map(|d| m.phi_engine[d] * generalised[d]).sum())
            .collect();
        if k % every == 0 {
            // The state and the accelerations at the start of the step, as the run records.
            let mut roll = 0.0;
            let mut acc = DVector::<f64>::zeros(nb);
            for (i, m) in modes.iter().enumerate() {
                let (eta, eta_ddot) = if i < low_n {
                    let ydot = &a * &y;
                    (y[i], ydot[low_n + i] + p[i])
                } else {
                    (z[i][0], p[i] - m.c * z[i][1] - m.omega2 * z[i][0])
                };
                roll += m.phi[3] * eta;
                for d in 0..nb {
                    acc[d] += m.phi[d] * eta_ddot;
                }
            }
            trace.times_s.push(t);
            trace.roll_rad.push(roll);
            for (mi, maps) in linear.mounts.iter().enumerate() {
                let row = maps.receiver_axial.expect("a receiver body");
                let a: f64 = (0..6).map(|d| row[d] * acc[6 + d]).sum();
                trace.transmitted_m_s2[mi].push(a);
            }
        }
        let mut forcing = DVector::<f64>::zeros(2 * low_n);
        for i in 0..low_n {
            forcing[low_n + i] = p[i];
        }
        y = &block_decay * &y + &block_load * forcing;
        for (i, m) in modes.iter().enumerate().skip(low_n) {
            z[i] = m.decay * z[i] + m.load * p[i];
        }
    }
    (trace, worst_coupling)
}

/// The modes below this are integrated as one block coupled through their modal damping
/// (the rigid-body modes and the receiver's), Hz.
const COUPLED_HZ: f64 = 100.0;

fn low_count(modes: &[(f64, f64, DVector<f64>)]) -> usize {
    modes.iter().take_while(|m| m.0 < COUPLED_HZ).count()
}

fn peak_between(times: &[f64], values: &[f64], from_s: f64, to_s: f64) -> f64 {
    times
        .iter()
        .zip(values)
        .filter(|(t, _)| **t >= from_s - 1e-12 && **t <= to_s + 1e-12)
        .map(|(_, v)| v.abs())
        .fold(0.0, f64::max)
}

/// Key-off on the standard scene, plain and periodic: fuel cut at 0.2 s, run-down to rest
/// at 0.8 s, then the roll mode rings down. The engine's roll change and the transmitted
/// accelerations of the run against the modal response of the linear model under the same
/// force history: peaks within 2 % over the run-down and over the ring-down after the stop.
#[test]
fn key_off_decay_matches_the_modal_response() {
    let mut worst = Vec::new();
    let mut means = Vec::new();
    for name in ["standard-plain-key-off", "standard-periodic-key-off"] {
        let path = format!("scenes/transients/{name}.json");
        let scene = mountsim::load(Path::new(&path)).expect("shipped scene");
        let run = run(&scene, &mut []);
        let (modal, coupling) = modal_response(&scene);
        assert_eq!(run.times_s.len(), modal.times_s.len());
        let roll0 = run.roll_rad[0];
        let roll: Vec<f64> = run.roll_rad.iter().map(|r| r - roll0).collect();
        for (what, from, to) in [("run-down", 0.2, 0.8), ("ring-down", 0.8, 2.0)] {
            let td = peak_between(&run.times_s, &roll, from, to);
            let lin = peak_between(&modal.times_s, &modal.roll_rad, from, to);
            let rel = td / lin - 1.0;
            println!("{name} {what}: peak roll change {td:.6e} rad (run) vs {lin:.6e} rad (modal), {:+.3} %", 100.0 * rel);
            worst.push((format!("{name} {what} roll"), rel));
            let mean = |trace: &Trace| {
                trace
                    .transmitted_m_s2
                    .iter()
                    .map(|a| peak_between(&trace.times_s, a, from, to))
                    .sum::<f64>()
                    / trace.transmitted_m_s2.len() as f64
            };
            let rel = mean(&run) / mean(&modal) - 1.0;
            println!(
                "{name} {what}: mean of the mounts' transmitted peaks {:+.3} % against modal",
                100.0 * rel
            );
            means.push((format!("{name} {what} mean transmitted peak"), rel));
            for (mi, (a, b)) in run
                .transmitted_m_s2
                .iter()
                .zip(&modal.transmitted_m_s2)
                .enumerate()
            {
                let td = peak_between(&run.times_s, a, from, to);
                let lin = peak_between(&modal.times_s, b, from, to);
                let rel = td / lin - 1.0;
                println!("{name} {what}: mount {mi} peak transmitted {td:.6e} vs {lin:.6e} m/s^2, {:+.3} %", 100.0 * rel);
                worst.push((format!("{name} {what} mount {mi}"), rel));
            }
        }
        println!(
            "{name}: largest damping coupling of the modes below {COUPLED_HZ} Hz {coupling:.3e}"
        );
    }
    // The roll within 2 %; each mount's transmitted peak within 5 %, and their mean over the
    // four mounts within 2 %: the left and right mounts differ from the linear model by
    // about +-3 % in opposite senses, the geometric nonlinearity of a roll of 0.9 deg (a roll
    // theta moves the mount points by h theta sideways, so a further roll also moves them
    // vertically, docs/physics.md section 11), which cancels between the sides.
    for (what, rel) in &worst {
        let bound = if what.ends_with("roll") { 0.02 } else { 0.05 };
        assert!(rel.abs() < bound, "{what}: {:+.3} %", 100.0 * rel);
    }
    for (what, rel) in &means {
        assert!(rel.abs() < 0.02, "{what}: {:+.3} %", 100.0 * rel);
    }
}

/// The transient metrics of a run against two-pass computations from its recorded series:
/// the peak and RMS over the event window, the largest fast running RMS by a direct sum of
/// `a^2 exp(-(t - s)/tau)`, and the MTVV by the mean square over each 1 s window.
#[test]
fn transient_metrics_match_two_pass_computations() {
    let path = "scenes/transients/standard-periodic-tip-in.json";
    let scene = mountsim::load(Path::new(path)).expect("shipped scene");
    let window = scene.model.time.event_window_s.expect("an event window");
    let mut metrics = TransientRecorder::new(&scene.model, window, true);
    let trace = run(&scene, &mut [&mut metrics]);
    let summary = metrics.summary();
    let dt = 1.0 / scene.model.time.record_rate_hz;
    let inside: Vec<usize> = (0..trace.times_s.len())
        .filter(|&k| trace.times_s[k] >= window.0 - 1e-12 && trace.times_s[k] <= window.1 + 1e-12)
        .collect();
    assert_eq!(summary.samples, inside.len());
    let tau = mountsim::metrics::transient::FAST_TIME_CONSTANT_S;
    let len = (1.0 / dt).round() as usize;
    for (mi, a) in trace.transmitted_m_s2.iter().enumerate() {
        let m = &summary.mounts[mi];
        let peak = inside.iter().map(|&k| a[k].abs()).fold(0.0, f64::max);
        assert_eq!(m.transmitted_peak_m_s2, peak);
        let ms = inside.iter().map(|&k| a[k] * a[k]).sum::<f64>() / inside.len() as f64;
        assert!((m.transmitted_rms_m_s2 / ms.sqrt() - 1.0).abs() < 1e-12);
        // The exponential average as the direct sum of its weights over the past samples.
        let w = 1.0 - (-dt / tau).exp();
        let mut fast_max = 0.0f64;
        let mut mtvv_max = 0.0f64;
        for &k in inside.iter().step_by(7) {
            let fast: f64 = (0..=k)
                .map(|j| a[j] * a[j] * w * (-((k - j) as f64) * dt / tau).exp())
                .sum();
            fast_max = fast_max.max(fast);
            let start = (k + 1).saturating_sub(len);
            let linear = (start..=k).map(|j| a[j] * a[j]).sum::<f64>() / len as f64;
            mtvv_max = mtvv_max.max(linear);
        }
        // Every 7th sample only: the recorder's maxima over all samples are at least these.
        assert!(m.max_fast_rms_m_s2 >= fast_max.sqrt() * (1.0 - 1e-9));
        assert!(m.mtvv_m_s2 >= mtvv_max.sqrt() * (1.0 - 1e-9));
        assert!(
            m.max_fast_rms_m_s2 <= fast_max.sqrt() * 1.01,
            "{} vs {}",
            m.max_fast_rms_m_s2,
            fast_max.sqrt()
        );
        assert!(m.mtvv_m_s2 <= mtvv_max.sqrt() * 1.001);
    }
    // The running RMS of the series kept equals the recorder's.
    let series = metrics.series.as_ref().expect("kept");
    let mut r = RunningMeanSquares::new(dt);
    let fast: Vec<f64> = series.transmitted_m_s2[0]
        .iter()
        .map(|a| r.push(*a).0)
        .collect();
    let max_fast = inside.iter().map(|&k| fast[k]).fold(0.0, f64::max);
    assert_eq!(summary.mounts[0].max_fast_rms_m_s2, max_fast.sqrt());
}

/// The static compression of a mount's chain under a quarter of the engine's weight `W`:
/// its springs in series, spring `j` carrying `W/4 + g sum_(0<i<=j) m_i` (the interior
/// nodes above it), `sum_j` of that over `k_j`.
fn closed_form_deflection(mount: &mountsim::model::MountModel, weight_n: f64, g: f64) -> f64 {
    let masses = mount.chain.node_masses_kg();
    let mut carried = weight_n / 4.0;
    let mut deflection = 0.0;
    for (j, spring) in mount.chain.springs().iter().enumerate() {
        if j > 0 {
            carried += g * masses[j];
        }
        deflection += carried / spring.stiffness_n_m;
    }
    deflection
}

/// The deflection and roll at the start of a run against the closed forms of the static
/// balance: each mount of the symmetric key-off scene (no mean torque at t = 0) is
/// compressed by [`closed_form_deflection`], and under the tip-in's part-load mean torque
/// the engine rolls to `-T / (4 k b^2 - h W)` (docs/physics.md, section 11) while the mean
/// of the four deflections stays the unrolled one.
#[test]
fn static_deflection_and_working_point_roll_match_closed_forms() {
    let g = 9.81;
    let start = |path: &str| {
        let scene = mountsim::load(Path::new(path))
            .expect("shipped scene")
            .with_duration(0.01, 0.0);
        let mut metrics = TransientRecorder::new(&scene.model, (0.0, 0.0), false);
        run(&scene, &mut [&mut metrics]);
        (scene, metrics.summary())
    };
    for path in [
        "scenes/transients/standard-plain-key-off.json",
        "scenes/transients/standard-periodic-key-off.json",
    ] {
        let (scene, s) = start(path);
        let weight = scene.model.engine.mass_kg * g;
        for (m, mm) in s.mounts.iter().zip(&scene.model.mounts) {
            let closed = closed_form_deflection(mm, weight, g);
            let rel = m.deflection_start_m / closed - 1.0;
            println!(
                "{path} {}: static deflection {:.9e} m vs closed form {closed:.9e} m ({rel:+.2e})",
                m.name, m.deflection_start_m
            );
            assert!(
                rel.abs() < 1e-6,
                "{}: {} vs {closed}",
                m.name,
                m.deflection_start_m
            );
            assert_eq!(m.deflection_peak_change_m, 0.0);
        }
        assert!(s.engine_roll.start_rad.abs() < 1e-12);
    }
    // The closed form holds the receiver still: the same scene on a fixed receiver.
    let dir = tempfile::tempdir().expect("temp dir");
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("scenes/transients/standard-plain-tip-in.json").expect("scene"),
    )
    .expect("JSON");
    let points = v["receiver"]["body"]["points_m"].clone();
    v["receiver"] = serde_json::json!({ "fixed": { "points_m": points } });
    for m in v["mounts"].as_array_mut().expect("mounts") {
        m["mount_file"] = serde_json::json!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/mounts/plain-rubber.json"
        ));
    }
    let fixed = dir.path().join("tip-in-fixed.json");
    std::fs::write(&fixed, v.to_string()).expect("written");
    let (scene, s) = start(fixed.to_str().expect("utf-8"));
    let model = &scene.model;
    let weight = model.engine.mass_kg * g;
    let mean = s.mounts.iter().map(|m| m.deflection_start_m).sum::<f64>() / 4.0;
    let closed = closed_form_deflection(&model.mounts[0], weight, g);
    println!("tip-in: mean static deflection {mean:.9e} m vs {closed:.9e} m");
    assert!((mean / closed - 1.0).abs() < 1e-3);
    // Working-point roll: T = 0.15 x 165 N m at t = 0.
    let t_mean = 0.15 * 165.0;
    let k = model.mounts[0].mount.static_stiffness_n_m();
    let (b, h) = (0.15, 0.175);
    let theta = -t_mean / (4.0 * k * b * b - h * weight);
    let rel = s.engine_roll.start_rad / theta - 1.0;
    println!(
        "working-point roll {:.6e} rad vs closed form {theta:.6e} rad ({rel:+.2e})",
        s.engine_roll.start_rad
    );
    assert!(rel.abs() < 5e-3);
}

/// The scene fields of the transients: the key-on's gas torque fires from 300 rpm, reached
/// at `0.1 + 0.3 x 300 / 800 = 0.2125 s` on its linear ramp, and the cranking compression
/// torque stops there; the key-off's gas torque stops at the fuel cut; the tip-in's load
/// factor follows its cosine step.
#[test]
fn firing_fuel_cut_and_load_step_act_when_stated() {
    let on = mountsim::load(Path::new("scenes/transients/standard-plain-key-on.json"))
        .expect("shipped scene");
    let torques = &on.model.torques;
    let t_fire = 0.1 + 0.3 * 300.0 / 800.0;
    assert!(
        (torques[1].active_s.0 - t_fire).abs() < 1e-12,
        "{:?}",
        torques[1].active_s
    );
    assert!((torques[0].active_s.1 - t_fire).abs() < 1e-12);
    assert_eq!(torques[1].factor_at(t_fire - 1e-6), 0.0);
    assert_eq!(torques[1].factor_at(t_fire + 1e-6), 1.0);
    assert_eq!(torques[0].factor_at(t_fire - 1e-6), 1.0);
    assert_eq!(torques[0].factor_at(t_fire + 1e-6), 0.0);
    let off = mountsim::load(Path::new("scenes/transients/standard-plain-key-off.json"))
        .expect("shipped scene");
    assert_eq!(off.model.torques[0].factor_at(0.2 - 1e-9), 1.0);
    assert_eq!(off.model.torques[0].factor_at(0.2), 0.0);
    assert_eq!(off.model.torques[1].factor_at(0.2), 1.0);
    assert_eq!(off.model.torques[1].factor_at(0.8), 0.0);
    let tip = mountsim::load(Path::new("scenes/transients/standard-plain-tip-in.json"))
        .expect("shipped scene");
    let gas = &tip.model.torques[0];
    assert_eq!(gas.factor_at(0.0), 0.15);
    assert!((gas.factor_at(0.35) - 0.575).abs() < 1e-12);
    assert_eq!(gas.factor_at(0.4), 1.0);
    // The static balance carries the part-load mean torque of t = 0.
    let moment = tip.model.static_engine_torque_n_m();
    assert!((moment.x + 0.15 * 165.0).abs() < 1e-9, "{moment}");
}

/// `compare` on the key-off (the shipped comparison, with the test window): the order and
/// rpm-band figures, meaningless once the crank has stopped (every order at 0 Hz gave
/// -3.02 dB), are left out with the reason stated, in the JSON and the tables; the transient
/// insertion losses equal `20 log10(reference / periodic)` of each scene's transient metrics
/// from a run of its own through the library (the reference against itself 0 dB exactly).
#[test]
fn compare_scores_a_key_off_by_its_transient_metrics() {
    let file = "scenes/transients/compare-key-off.json";
    let out = common::mountsim(&["compare", file, "--test-duration", "--json"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let scenes = v["scenes"].as_array().expect("scenes");
    assert_eq!(scenes.len(), 2);
    let own = |stem: &str| {
        let scene = mountsim::load(Path::new(&format!("scenes/transients/{stem}.json")))
            .expect("shipped scene")
            .with_test_window(true);
        let d = scene.model.time.duration_s;
        let (a, b) = scene.model.time.event_window_s.expect("an event window");
        let mut t = TransientRecorder::new(&scene.model, (a.min(d), b.min(d)), false);
        run(&scene, &mut [&mut t]);
        t.summary()
    };
    let (plain, periodic) = (
        own("standard-plain-key-off"),
        own("standard-periodic-key-off"),
    );
    for s in scenes {
        for field in [
            "orders",
            "rpm_bands",
            "order_insertion_loss_db",
            "rpm_band_insertion_loss_db",
            "rpm_band_order_insertion_loss_db",
        ] {
            assert_eq!(
                s[field].as_array().map(Vec::len),
                Some(0),
                "{field}: {}",
                s[field]
            );
        }
        let why = s["left_out"].as_str().expect("the reason");
        assert!(why.contains("orders and rpm bands left out"), "{why}");
    }
    let score = |i: usize, key: &str| scenes[i]["transient_score"][key].as_f64().expect(key);
    for key in [
        "peak_insertion_loss_db",
        "rms_insertion_loss_db",
        "fast_insertion_loss_db",
        "mtvv_insertion_loss_db",
    ] {
        assert_eq!(score(0, key), 0.0, "{key}");
    }
    assert_eq!(score(0, "roll_change_ratio"), 1.0);
    let il = |r: f64, x: f64| 20.0 * (r / x).log10();
    let (r, x) = (&plain.all_mounts, &periodic.all_mounts);
    let expected = [
        (
            "peak_insertion_loss_db",
            il(r.transmitted_peak_m_s2, x.transmitted_peak_m_s2),
        ),
        (
            "rms_insertion_loss_db",
            il(r.transmitted_rms_m_s2, x.transmitted_rms_m_s2),
        ),
        (
            "fast_insertion_loss_db",
            il(r.max_fast_rms_m_s2, x.max_fast_rms_m_s2),
        ),
        ("mtvv_insertion_loss_db", il(r.mtvv_m_s2, x.mtvv_m_s2)),
        (
            "roll_change_ratio",
            periodic.engine_roll.peak_change_rad / plain.engine_roll.peak_change_rad,
        ),
    ];
    for (key, want) in expected {
        let got = score(1, key);
        eprintln!("key-off, periodic against plain: {key} {got:.4}");
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{key}: {got} vs {want}"
        );
    }
    // The tables say the same.
    let out = common::mountsim(&["compare", file, "--test-duration"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("orders and rpm bands left out"), "{text}");
    assert!(
        !text.contains("order 2 IL") && !text.contains("rpm bands, all orders"),
        "{text}"
    );
    assert!(text.contains("transient over the event window"), "{text}");
}

/// The transient metrics reach the recordings: `run --json` of the periodic key-off (test
/// window) against the summary in its MCAP file's `summary` metadata, equal as JSON (the
/// transient block included, every figure bit for bit); the Rerun recording of the same run
/// is kept with the JSON beside it (target/test-recordings/key-off.{rrd,json}) for
/// tests/python/check_rrd.py --expect-summary, which reads the `run` document back.
#[test]
fn transient_metrics_reach_the_mcap_and_rerun_summaries() {
    let dir = common::root().join("target/test-recordings");
    std::fs::create_dir_all(&dir).expect("folder");
    let (mcap, rrd, json) = (
        dir.join("key-off.mcap"),
        dir.join("key-off.rrd"),
        dir.join("key-off.json"),
    );
    let out = common::mountsim(&[
        "run",
        "scenes/transients/standard-periodic-key-off.json",
        "--test-duration",
        "--quiet",
        "--force",
        "--json",
        "--mcap",
        mcap.to_str().expect("utf-8"),
        "--rerun",
        &format!("save={}", rrd.display()),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    std::fs::write(&json, &out.stdout).expect("write");
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let transient = &printed["transient"];
    for key in ["window_s", "mounts", "all_mounts", "engine_roll"] {
        assert!(
            !transient[key].is_null(),
            "run --json lacks transient.{key}: {printed}"
        );
    }
    let bytes = std::fs::read(&mcap).expect("the MCAP file");
    let meta = common::mcap_metadata(&bytes, "summary").expect("a summary record");
    let recorded: serde_json::Value =
        serde_json::from_str(meta.get("json").expect("json")).expect("JSON");
    assert_eq!(
        recorded["transient"], *transient,
        "the MCAP summary's transient block"
    );
    assert_eq!(recorded, printed, "the MCAP summary against run --json");
    assert!(rrd.exists());
}
