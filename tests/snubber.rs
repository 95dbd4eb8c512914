//! Travel limiters (snubbers) against independent answers (docs/physics.md, section 12): a
//! single mass dropped onto its stops has the closed-form contact time `pi sqrt(m / k)` when
//! they are elastic and the Hunt-Crossley restitution when they are damped, and the energy
//! balance (kinetic + potential + dissipated = input work + the start's energy) closes; the
//! contact events reach `run --json`, MCAP and Rerun; `steady` and `modes` warn where a stop
//! would close; rapier's own contact, measured on the same drop, misses the closed form.
//!
//! The drop scene (`tests/snubber/drop.json`) is a 120 kg block on four very soft lossless
//! mounts (474 N/m each) with a compression stop of 4.0e6 N/m 1 mm away on each, a fixed
//! receiver and no gravity, so that the block meets the four stops together and nothing else
//! acts during the contact but the mounts, 1e-4 of the contact stiffness.

mod common;

use std::path::{Path, PathBuf};

use mountsim::model::Model;
use mountsim::mount::{hunt_crossley_restitution, ContactSide};
use mountsim::record::{ContactEvent, ContactPhase};
use mountsim::scene::SceneFile;
use mountsim::sim::Simulation;
use nalgebra::Vector3;

fn drop_scene_path() -> PathBuf {
    common::root().join("tests/snubber/drop.json")
}

/// The drop scene with the stops' Hunt-Crossley damping set to `alpha_s_m`.
fn drop_model(alpha_s_m: f64) -> Model {
    let path = drop_scene_path();
    let text = std::fs::read_to_string(&path).expect("drop scene");
    let mut scene: SceneFile = mountsim::scene::parse_json(&path, &text).expect("parses");
    for m in &mut scene.mounts {
        m.snubber
            .as_mut()
            .expect("a snubber")
            .hunt_crossley_damping_s_m = alpha_s_m;
    }
    Model::from_scene(&scene, &path).expect("a valid scene")
}

/// What one drop measured.
#[derive(Debug)]
struct Drop {
    /// The four mounts' events, in order.
    events: Vec<ContactEvent>,
    /// The block's mass, kg.
    mass_kg: f64,
    /// The largest |energy now + dissipated - energy at the start| over the run, J.
    worst_residual_j: f64,
    /// The energy at the start, J.
    start_energy_j: f64,
    /// The energy the stops dissipated by the end, J.
    dissipated_j: f64,
    /// Kinetic plus potential energy at the end, J.
    end_energy_j: f64,
    /// Each mount's largest stop force in its samples (`MountSample::snubber_force_n`), N.
    peak_sample_force_n: Vec<f64>,
}

/// Drops the block at `speed_m_s` (downwards, towards the stops) and steps until every stop
/// has opened again and 5 ms more. The energy is taken at each step's positions with the
/// average of the velocities before and after it (symplectic Euler's own energy to second
/// order, see `Simulation::mechanical_energy_j`).
fn drop_block(model: &Model, speed_m_s: f64) -> Drop {
    let mut sim = Simulation::new(model).expect("at rest");
    sim.set_engine_velocity(Vector3::new(0.0, 0.0, -speed_m_s));
    let mut events = Vec::new();
    let mut start_energy_j = None;
    let mut worst_residual_j: f64 = 0.0;
    let mut released_at = None;
    let dt = model.time.dt_s;
    let mut end_energy_j = 0.0;
    let mut peak_sample_force_n = vec![0.0f64; model.mounts.len()];
    for _ in 0..20_000 {
        let potential = sim.potential_energy_j();
        let before = sim.velocities();
        sim.step().expect("stable");
        let after = sim.velocities();
        let energy = sim.kinetic_energy_of(&before.average(&after)) + potential;
        // Energy dissipated by the stops up to the positions the step started from (the
        // potential energy holds what they store).
        let dissipated: f64 = sim.snubbers().iter().map(|s| s.dissipated_j()).sum();
        let start = *start_energy_j.get_or_insert(energy);
        worst_residual_j = worst_residual_j.max((energy + dissipated - start).abs());
        end_energy_j = energy;
        events.extend_from_slice(&sim.last_outputs().contacts);
        for (peak, m) in peak_sample_force_n
            .iter_mut()
            .zip(&sim.last_outputs().mounts)
        {
            *peak = peak.max(m.snubber_force_n.expect("every mount has a snubber"));
        }
        let releases = events
            .iter()
            .filter(|e| e.phase == ContactPhase::Release)
            .count();
        if releases == 4 && released_at.is_none() {
            released_at = Some(sim.time_s());
        }
        if released_at.is_some_and(|t| sim.time_s() > t + 250.0 * dt) {
            break;
        }
    }
    assert!(released_at.is_some(), "the block never left the stops");
    Drop {
        events,
        mass_kg: model.engine.mass_kg,
        worst_residual_j,
        start_energy_j: start_energy_j.unwrap_or(0.0),
        dissipated_j: sim.snubbers().iter().map(|s| s.dissipated_j()).sum(),
        end_energy_j,
        peak_sample_force_n,
    }
}

/// Each mount's one contact: (engage, release).
fn contacts(events: &[ContactEvent]) -> Vec<(ContactEvent, ContactEvent)> {
    (0..4)
        .map(|m| {
            let mine: Vec<_> = events.iter().filter(|e| e.mount == m).collect();
            assert_eq!(
                mine.len(),
                2,
                "mount {m}: one contact, engaged then released"
            );
            assert_eq!(mine[0].phase, ContactPhase::Engage);
            assert_eq!(mine[1].phase, ContactPhase::Release);
            assert_eq!(mine[0].side, ContactSide::Compression);
            (*mine[0], *mine[1])
        })
        .collect()
}

#[test]
fn elastic_drop_stays_in_contact_for_half_a_period() {
    let model = drop_model(0.0);
    let k = 4.0
        * model.mounts[0]
            .snubber
            .expect("snubber")
            .contact_stiffness_n_m;
    let d = drop_block(&model, 0.3);
    // The closed form of a mass on the four stops in parallel.
    let closed_form_s = std::f64::consts::PI * (d.mass_kg / k).sqrt();
    for (engage, release) in contacts(&d.events) {
        let t = release.duration_s.expect("a duration");
        let error = t / closed_form_s - 1.0;
        println!(
            "mount {}: contact {t:.6e} s, closed form {closed_form_s:.6e} s, error {error:.3e}; restitution {:.6}",
            engage.mount,
            -release.penetration_rate_m_s / engage.penetration_rate_m_s
        );
        assert!(error.abs() < 0.01, "contact time error {error:.3e}");
        // Elastic: it leaves as fast as it came.
        let e = -release.penetration_rate_m_s / engage.penetration_rate_m_s;
        assert!((e - 1.0).abs() < 0.01, "restitution {e}");
        // Peak force of a mass on a spring: v sqrt(k m), shared by four.
        let peak = engage.penetration_rate_m_s * (k * d.mass_kg).sqrt() / 4.0;
        let f = release.peak_force_n.expect("a peak");
        assert!(
            (f / peak - 1.0).abs() < 0.01,
            "peak force {f} N against {peak} N"
        );
        // The samples carry the same force the contact's peak was taken from.
        assert_eq!(d.peak_sample_force_n[engage.mount], f);
    }
    let residual = d.worst_residual_j / d.start_energy_j;
    println!(
        "energy: start {:.6e} J, end {:.6e} J, dissipated {:.3e} J, worst residual {residual:.3e} of the start",
        d.start_energy_j, d.end_energy_j, d.dissipated_j
    );
    assert!(residual < 1e-3, "energy residual {residual:.3e}");
    assert!(d.dissipated_j.abs() < 1e-3 * d.start_energy_j);
}

#[test]
fn damped_drop_rebounds_with_the_hunt_crossley_restitution() {
    for (alpha, speed) in [(0.5, 0.3), (2.0, 0.3), (1.0, 0.8)] {
        let model = drop_model(alpha);
        let d = drop_block(&model, speed);
        for (engage, release) in contacts(&d.events) {
            let v_in = engage.penetration_rate_m_s;
            let e = -release.penetration_rate_m_s / v_in;
            let closed = hunt_crossley_restitution(alpha, v_in);
            let error = e / closed - 1.0;
            println!(
                "alpha {alpha} s/m, v_in {v_in:.5} m/s, mount {}: restitution {e:.6}, closed form {closed:.6}, error {error:.3e}",
                engage.mount
            );
            assert!(error.abs() < 0.01, "restitution error {error:.3e}");
        }
        // The balance: what the stops dissipated is the kinetic energy lost.
        let residual = d.worst_residual_j / d.start_energy_j;
        let lost = d.start_energy_j - d.end_energy_j;
        println!(
            "alpha {alpha}: energy start {:.6e} J, end {:.6e} J, dissipated {:.6e} J, worst residual {residual:.3e} of the start",
            d.start_energy_j, d.end_energy_j, d.dissipated_j
        );
        assert!(residual < 1e-3, "energy residual {residual:.3e}");
        assert!(
            (d.dissipated_j / lost - 1.0).abs() < 1e-2,
            "dissipated {} J, lost {lost} J",
            d.dissipated_j
        );
    }
}

/// rapier's own contact on the same drop, measured to decide between it and the force
/// element: a 120 kg ball falls at 0.3 m/s onto a fixed floor with restitution 1 and the
/// contact softness set to the natural frequency of `k = 1.6e7 N/m` on 120 kg (58 Hz),
/// undamped. A spring of that stiffness holds the ball for `pi sqrt(m / k)` = 8.6 ms; rapier
/// resolves the impact as a velocity constraint and its softness only as a bias on the
/// penetration, so the contact lasts a few steps instead. This is why mountsim's snubber is
/// a force element and not rapier's contact (docs/physics.md, section 12).
#[test]
fn rapier_contact_does_not_follow_the_spring_law() {
    use rapier3d_f64::prelude::*;
    let mass = 120.0;
    let k = 1.6e7;
    let omega = (k / mass).sqrt();
    let dt = 2e-5;
    let params = IntegrationParameters {
        dt,
        contact_softness: SpringCoefficients::new(omega / std::f64::consts::TAU, 0.0),
        static_contact_softness: SpringCoefficients::new(omega / std::f64::consts::TAU, 0.0),
        ..IntegrationParameters::default()
    };
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let floor = bodies.insert(RigidBodyBuilder::fixed().build());
    colliders.insert_with_parent(
        ColliderBuilder::cuboid(1.0, 1.0, 0.1)
            .restitution(1.0)
            .friction(0.0)
            .build(),
        floor,
        &mut bodies,
    );
    let radius = 0.1;
    let ball = bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 0.1 + radius + 1e-3))
            .linvel(Vector::new(0.0, 0.0, -0.3))
            .can_sleep(false)
            .build(),
    );
    let ball_collider = ColliderBuilder::ball(radius)
        .restitution(1.0)
        .friction(0.0)
        .mass(mass)
        .build();
    colliders.insert_with_parent(ball_collider, ball, &mut bodies);
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad_phase = BroadPhaseBvh::new();
    let mut narrow_phase = NarrowPhase::new();
    let mut impulse_joints = ImpulseJointSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut soft_bodies = SoftBodySet::new();
    let mut ccd = CCDSolver::new();
    // Contact: the ball's surface below the floor's top (penetration), or its velocity
    // being changed by the floor.
    let mut first = None;
    let mut last = None;
    let mut deepest: f64 = 0.0;
    for i in 0..2_000 {
        let v_before = bodies[ball].linvel().z;
        pipeline.step(
            Vector::ZERO,
            &params,
            &mut islands,
            &mut broad_phase,
            &mut narrow_phase,
            &mut bodies,
            &mut colliders,
            &mut impulse_joints,
            &mut multibody_joints,
            &mut soft_bodies,
            &mut ccd,
            &(),
            &(),
        );
        let z = bodies[ball].translation().z;
        let v_after = bodies[ball].linvel().z;
        let penetration = 0.1 + radius - z;
        deepest = deepest.max(penetration);
        if penetration > 0.0 || (v_after - v_before).abs() > 1e-9 {
            first.get_or_insert(i);
            last = Some(i);
        }
    }
    let (Some(first), Some(last)) = (first, last) else {
        panic!("the ball never touched the floor");
    };
    let contact_s = (last - first + 1) as f64 * dt;
    let closed_form_s = std::f64::consts::PI / omega;
    let v_out = bodies[ball].linvel().z;
    let error = contact_s / closed_form_s - 1.0;
    println!(
        "rapier contact: {contact_s:.3e} s against the spring's {closed_form_s:.3e} s (error {error:.3e}), deepest penetration {deepest:.3e} m against the spring's {:.3e} m, rebound speed {v_out:.4} m/s",
        0.3 / omega
    );
    assert!(
        error.abs() > 0.5,
        "rapier's contact time is within 50 % of the spring law; reconsider the force element"
    );
}

/// The key-off scene with snubbers, through the real binary: `run --json` counts the contacts
/// per mount and side, and the MCAP and Rerun recordings carry each event (kept at
/// target/test-recordings/snubbers.{mcap,rrd} for tests/python/check_mcap.py and
/// check_rrd.py).
#[test]
fn keyoff_contacts_reach_the_summary_and_the_recordings() {
    let dir = common::root().join("target/test-recordings");
    std::fs::create_dir_all(&dir).expect("folder");
    let mcap = dir.join("snubbers.mcap");
    let rrd = dir.join("snubbers.rrd");
    let scene = "scenes/snubbers/standard-periodic-keyoff-snubbers.json";
    let out = common::mountsim(&[
        "run",
        scene,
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
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let snubbers = summary["snubbers"]
        .as_array()
        .expect("snubbers in the summary");
    assert_eq!(snubbers.len(), 4);
    let mut engaged = 0;
    for s in snubbers {
        for side in ["compression", "rebound"] {
            let c = &s[side];
            let n = c["contacts"].as_u64().expect("a count");
            engaged += n;
            if n > c["open_at_end"].as_u64().expect("a count") {
                assert!(c["peak_force_n"].as_f64().expect("a force") > 0.0);
                assert!(c["closed_s"].as_f64().expect("a time") > 0.0);
            }
        }
    }
    println!("key-off contacts: {engaged}");
    assert!(engaged > 0, "no stop closed during the key-off: {summary}");
    let file = common::McapFile::read(&mcap).expect("a valid MCAP file");
    assert_eq!(file.status(), "completed");
    let releases: u64 = snubbers
        .iter()
        .flat_map(|s| ["compression", "rebound"].map(|side| s[side].clone()))
        .map(|c| 2 * c["contacts"].as_u64().unwrap_or(0) - c["open_at_end"].as_u64().unwrap_or(0))
        .sum();
    assert_eq!(
        file.counts.get("/snubbers/contacts").copied(),
        Some(releases),
        "one message per engagement and per release"
    );
    assert!(rrd.exists());
}

#[test]
fn steady_and_modes_warn_where_a_stop_would_close() {
    let dir = tempdir();
    let base = common::root().join("scenes/snubbers/standard-periodic-keyoff-snubbers.json");
    let text = std::fs::read_to_string(&base).expect("scene");
    let mut scene: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    // Point the mount files at the shipped ones from the temporary folder.
    let mount = common::root().join("scenes/mounts/fig10-material.json");
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["mount_file"] = serde_json::Value::String(mount.display().to_string());
    }
    // Gaps of 50 mm: no steady state of the scene's speed range comes near them; 1 um: the
    // orders at idle close the compression stops.
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["snubber"]["compression_gap_m"] = serde_json::json!(0.05);
        m["snubber"]["rebound_gap_m"] = serde_json::json!(0.05);
    }
    let wide = common::write(&dir, "wide.json", &scene.to_string());
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["snubber"]["compression_gap_m"] = serde_json::json!(1e-6);
    }
    let narrow = common::write(&dir, "narrow.json", &scene.to_string());
    let steady =
        |p: &Path| common::mountsim(&["steady", p.to_str().expect("utf-8"), "--rpm", "800"]);
    let modes =
        |p: &Path| common::mountsim(&["modes", p.to_str().expect("utf-8"), "--f-max", "50"]);
    for out in [steady(&wide), modes(&wide)] {
        assert!(out.status.success(), "{}", common::stderr(&out));
        assert!(
            !common::stderr(&out).contains("warning"),
            "{}",
            common::stderr(&out)
        );
    }
    for out in [steady(&narrow), modes(&narrow)] {
        assert!(out.status.success(), "{}", common::stderr(&out));
        let err = common::stderr(&out);
        assert!(
            err.contains("snubber.compression_gap_m") && err.contains("would close"),
            "{err}"
        );
    }
}

fn tempdir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mountsim-snubber-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The stop check of `steady` and `modes` with a mean torque given against time: the drop
/// scene (no gravity, a fixed receiver) with stops 1 mm away on both sides and a roll torque
/// about x that is zero at `t = 0`, rises to `T` at 0.3 s and falls to `-T` at 0.6 s. At
/// `t = 0` nothing acts, so taking the table there (as the check once did) warned of nothing;
/// over the table, each mount reaches `T / (4 k b)` towards one stop and as far towards the
/// other: the roll `T / (4 k b^2)` on four mounts of axial stiffness `k` (the chain's springs
/// in series) at `b = 0.15 m` from the roll axis (the lateral springs carry nothing: the
/// engine slides sideways with the roll).
#[test]
fn the_stop_check_takes_the_worst_mean_torque_over_a_time_table() {
    let dir = tempdir();
    let text = std::fs::read_to_string(drop_scene_path()).expect("drop scene");
    let mut scene: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let torque_n_m = 0.5;
    scene["torques"] = serde_json::json!([{
        "name": "a drive torque against time",
        "axis": [1, 0, 0],
        "mean": { "time_table": [[0.0, 0.0], [0.3, torque_n_m], [0.6, -torque_n_m]] }
    }]);
    scene["time"]["duration_s"] = serde_json::json!(1.0);
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["snubber"]["rebound_gap_m"] = serde_json::json!(1e-3);
    }
    let path = common::write(&dir, "time-table.json", &scene.to_string());
    let checked = mountsim::load(&path).expect("a valid scene");
    let (model, linear) = (&checked.model, &checked.linear);
    let k_n_m = 1.0
        / model.mounts[0]
            .chain
            .springs()
            .iter()
            .map(|s| 1.0 / s.stiffness_n_m)
            .sum::<f64>();
    let reach_m = torque_n_m / (4.0 * k_n_m * 0.15);
    assert!(reach_m > 1e-3, "the test needs a reach beyond the gap");
    let points = vec![linear.steady(model, 0.0)];
    let at_zero = mountsim::linear::clearance::static_deflections_m(model, linear, 0.0, 0.0);
    assert!(at_zero.iter().all(|&c| c == 0.0), "{at_zero:?}");
    let closed = mountsim::linear::clearance::closed_stops(model, linear, &points);
    assert_eq!(closed.len(), 8, "{closed:#?}");
    for c in &closed {
        let rel = c.reach_m / reach_m - 1.0;
        println!(
            "{} {}: reach {:.6e} m, closed form {reach_m:.6e} m ({rel:+.2e})",
            c.mount,
            c.side.name(),
            c.reach_m
        );
        assert!(rel.abs() < 1e-9, "{c:?}");
        assert_eq!(c.static_deflection_m.abs(), c.reach_m);
    }
    // Through the binary: the warning names the field.
    let out = common::mountsim(&["steady", path.to_str().expect("utf-8"), "--rpm", "0"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let err = common::stderr(&out);
    assert!(
        err.contains("snubber.rebound_gap_m") && err.contains("snubber.compression_gap_m"),
        "{err}"
    );
}

/// A stop with no gap touches at rest without force: the standard key-off scene with
/// snubbers, its rotors and torques taken away and every gap zero, stays at rest to rounding
/// (transmitted RMS below 1e-9 m/s^2) and makes no contact. Without the rounding margin of
/// the contact module the stops closed and opened on the rounding of the rest compression
/// (41 contacts in 0.5 s on one mount).
#[test]
fn a_stop_with_no_gap_rests_without_contacts() {
    let dir = tempdir();
    let base = common::root().join("scenes/snubbers/standard-periodic-keyoff-snubbers.json");
    let mut scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&base).expect("scene")).expect("JSON");
    let mount = common::root().join("scenes/mounts/fig10-material.json");
    scene["rotors"] = serde_json::json!([]);
    scene["torques"] = serde_json::json!([]);
    scene["speed"] = serde_json::json!({ "constant_rpm": 0.0 });
    scene["time"]["duration_s"] = serde_json::json!(0.5);
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["mount_file"] = serde_json::Value::String(mount.display().to_string());
        m["snubber"]["compression_gap_m"] = serde_json::json!(0.0);
        m["snubber"]["rebound_gap_m"] = serde_json::json!(0.0);
    }
    let path = common::write(&dir, "no-gap.json", &scene.to_string());
    let out = common::mountsim(&["run", path.to_str().expect("utf-8"), "--json", "--quiet"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let rms = summary["transmitted_rms_m_s2"].as_f64().expect("rms");
    println!("zero gaps at rest: transmitted RMS {rms:.3e} m/s^2");
    assert!(rms < 1e-9, "{summary}");
    for s in summary["snubbers"].as_array().expect("snubbers") {
        for side in ["compression", "rebound"] {
            assert_eq!(s[side]["contacts"].as_u64(), Some(0), "{s}");
        }
    }
}
