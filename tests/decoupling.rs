//! The torque roll axis and the decoupling report of `mountsim modes` (docs/physics.md,
//! section 9) against closed forms and symmetry.

use std::path::Path;

mod common;

use mountsim::decoupling::{axis_angle_deg, torque_roll_axis};
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde_json::{json, Value};

fn modes_json(scene: &Path, extra: &[&str]) -> Value {
    let out = common::bin()
        .arg("modes")
        .arg(scene)
        .arg("--json")
        .args(extra)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// The principal moments of a uniform box of mass `m` and edges `(a, b, c)`, kg m^2.
fn box_moments(m: f64, [a, b, c]: [f64; 3]) -> Vector3<f64> {
    Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (m / 12.0)
}

/// An engine of `inertia` on four plain rubber mounts (8 light elements each) at
/// `(+-0.2, +-0.15, height_m)` from its centre of mass, vertical, on a fixed receiver.
fn scene(inertia: &Matrix3<f64>, height_m: f64, lateral_n_m: f64) -> Value {
    let corners = [
        ("front_left", 0.2, 0.15),
        ("front_right", 0.2, -0.15),
        ("rear_left", -0.2, 0.15),
        ("rear_right", -0.2, -0.15),
    ];
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| inertia[(i, j)]).collect())
        .collect();
    let mut engine_points = serde_json::Map::new();
    let mut receiver_points = serde_json::Map::new();
    let mut mounts = Vec::new();
    for (name, x, y) in corners {
        engine_points.insert(name.into(), json!([x, y, height_m]));
        receiver_points.insert(name.into(), json!([x, y, 0.4 + height_m - 0.075]));
        mounts.push(json!({
            "name": name,
            "engine_point": name,
            "receiver_point": name,
            "axis": [0, 0, 1],
            "mount": {
                "cell": [{ "material": "rubber", "diameter_m": 0.043, "length_m": 0.075 }],
                "cells": 1
            },
            "lumping": { "cell": [8] },
            "lateral_stiffness_n_m": lateral_n_m,
            "damping_reference_hz": 500.0
        }));
    }
    json!({
        "engine": {
            "mass_kg": 120.0,
            "inertia": { "tensor": { "kg_m2": rows } },
            "position_m": [0, 0, 0.4],
            "points_m": engine_points
        },
        "speed": { "constant_rpm": 3000.0 },
        "mounts": mounts,
        "receiver": { "fixed": { "points_m": receiver_points } },
        "time": { "duration_s": 0.1, "metrics_from_s": 0.05, "dt_s": 1e-5, "chain_substep_max_s": 1e-6 }
    })
}

fn write(dir: &Path, name: &str, v: &Value) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(v).expect("JSON")).expect("written");
    path
}

/// A box whose principal axis 1 is turned by `beta` about y, under a torque about x: in its
/// principal frame `t = cos(beta) p1 + sin(beta) p3`, so `I^-1 t` makes the angle
/// `gamma = atan(tan(beta) I1 / I3)` with `p1`, and `beta - gamma` with the torque axis.
fn tilted_box(beta_rad: f64) -> (Matrix3<f64>, f64) {
    let moments = box_moments(120.0, [0.5, 0.4, 0.35]);
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), beta_rad);
    let inertia = r.matrix() * Matrix3::from_diagonal(&moments) * r.matrix().transpose();
    let gamma = (beta_rad.tan() * moments.x / moments.z).atan();
    (inertia, (beta_rad - gamma).to_degrees())
}

#[test]
fn tra_of_a_tilted_box_matches_the_closed_form() {
    for beta_deg in [10.0f64, 25.0, 40.0] {
        let (inertia, expected_deg) = tilted_box(beta_deg.to_radians());
        let tra = torque_roll_axis(&inertia, &Vector3::x_axis()).expect("regular");
        let got = axis_angle_deg(&tra, &Vector3::x());
        eprintln!("beta {beta_deg} deg: TRA {got:.6} deg from x, closed form {expected_deg:.6}");
        assert!((got - expected_deg).abs() < 1e-9, "{got} vs {expected_deg}");
        // It leans in the x-z plane, towards the axis of least inertia.
        assert!(tra.y.abs() < 1e-12);
    }
}

/// Through `modes --json`: the scene's engine is a tilted box. Its mounts' chain end nodes
/// (half a rubber element, 8 g each, bolted to the engine 0.25 m from its centre of mass) add
/// about 2e-3 kg m^2 to moments of about 3 kg m^2, which moves the TRA by 0.004 deg
/// (measured); the test allows 0.02 deg.
#[test]
fn modes_reports_the_tra_of_a_tilted_box() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (inertia, expected_deg) = tilted_box(25f64.to_radians());
    let path = write(dir.path(), "tilted.json", &scene(&inertia, 0.0, 20_000.0));
    let v = modes_json(&path, &["--f-max", "50", "--torque-axis", "1,0,0"]);
    let tra = &v["tra"];
    let got = tra["angle_from_torque_axis_deg"].as_f64().expect("angle");
    eprintln!("modes: TRA {got:.5} deg from the torque axis, closed form {expected_deg:.5}");
    assert!((got - expected_deg).abs() < 0.02, "{got} vs {expected_deg}");
    assert_eq!(tra["torque_axis_source"], "--torque-axis");
}

/// Four equal mounts symmetric about the centre of mass and in its plane: vertical motion and
/// rotation about x (the torque axis, a principal axis) decouple from everything else. The
/// vertical mode and the roll mode each hold over 99 % of their kinetic energy in one
/// coordinate (the rest is in the chains), and the roll mode is TRA roll.
#[test]
fn a_symmetric_layout_decouples_vertical_and_roll() {
    let dir = tempfile::tempdir().expect("temp dir");
    let moments = box_moments(120.0, [0.5, 0.4, 0.35]);
    let path = write(
        dir.path(),
        "symmetric.json",
        &scene(&Matrix3::from_diagonal(&moments), 0.0, 20_000.0),
    );
    let v = modes_json(&path, &["--f-max", "50"]);
    let modes = v["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 6, "six rigid-body modes below 50 Hz");
    let share = |m: &Value, k: usize| m["energy"]["engine"][k].as_f64().expect("share");
    let best = |k: usize| {
        modes
            .iter()
            .map(|m| share(m, k))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let vertical = best(2);
    let roll = best(3);
    let roll_index = v["tra"]["roll_mode"].as_u64().expect("a roll mode") as usize;
    let tra_share = v["tra"]["roll_tra_share"].as_f64().expect("share");
    eprintln!("symmetric: vertical {vertical:.6}, roll {roll:.6}, TRA roll share {tra_share:.6}");
    assert!(vertical > 0.99, "vertical share {vertical}");
    assert!(roll > 0.99, "roll share {roll}");
    assert!(tra_share > 0.99, "TRA roll share {tra_share}");
    assert!((share(&modes[roll_index], 3) - roll).abs() < 1e-12);
    assert!(v["tra"]["roll_axis_angle_deg"].as_f64().expect("angle") < 1e-6);

    // The same mounts 0.175 m below the centre of mass: their shear springs couple roll with
    // lateral motion, and the report says so.
    let low = write(
        dir.path(),
        "low.json",
        &scene(&Matrix3::from_diagonal(&moments), -0.175, 20_000.0),
    );
    let v = modes_json(&low, &["--f-max", "50"]);
    let low_roll = v["tra"]["roll_tra_share"].as_f64().expect("share");
    eprintln!("mounts below the centre of mass: TRA roll share {low_roll:.4}");
    assert!(low_roll < 0.95, "{low_roll}");
}

/// The standard periodic scene: the four mounts' surge modes (within 0.5 Hz at 132 Hz) are one
/// group; each mount holds a quarter of the group's energy (the mounts are alike), and the
/// four members' patterns are the four sign patterns of two mounts by two (orthogonal).
#[test]
fn surge_modes_of_the_standard_scene_are_one_group() {
    let v = modes_json(
        Path::new("scenes/standard-periodic-3000rpm.json"),
        &["--f-max", "200"],
    );
    let groups = v["groups"].as_array().expect("groups");
    let surge = groups
        .iter()
        .find(|g| g["from_hz"].as_f64().expect("f") > 100.0)
        .expect("a surge group");
    assert_eq!(surge["modes"].as_array().map(Vec::len), Some(4));
    for s in surge["energy"]["mounts"].as_array().expect("mounts") {
        let s = s.as_f64().expect("share");
        assert!((s - 0.25).abs() < 0.01, "{s}");
    }
    let patterns: Vec<Vec<f64>> = surge["patterns"]
        .as_array()
        .expect("patterns")
        .iter()
        .map(|p| {
            p.as_array()
                .expect("pattern")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect();
    for (i, a) in patterns.iter().enumerate() {
        for b in &patterns[i + 1..] {
            let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            assert!(dot.abs() < 0.1, "{a:?} . {b:?} = {dot}");
        }
    }
    assert!(patterns
        .iter()
        .any(|p| p.iter().all(|x| (x - 1.0).abs() < 0.05)));
}
