//! Placement studies (docs/physics.md, section 9, "Placing the mounts") against closed
//! forms: the focalization angle that decouples roll from lateral, the rate scale that puts
//! the bounce mode at a target; the written scene reloaded by `modes` and `run`, reporting
//! what the study claimed; and a sharded study merged into the unsharded one.

use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;

use common::{mountsim, root};

fn spec(name: &str) -> PathBuf {
    root().join("tests/design").join(name)
}

fn design_json(spec: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["design", spec.to_str().expect("utf-8"), "--json", "--quiet"];
    args.extend_from_slice(extra);
    let out = mountsim(&args);
    assert!(out.status.success(), "{}", common::stderr(&out));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn modes_json(scene: &Path) -> Value {
    let out = mountsim(&[
        "modes",
        scene.to_str().expect("utf-8"),
        "--json",
        "--f-max",
        "60",
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The test scene's rates and geometry: `(k_p, k_q, b, h, m)`, from its checked model.
fn scene_constants() -> (f64, f64, f64, f64, f64) {
    let mountsim::CheckedScene { model, .. } =
        mountsim::load(&spec("placement-scene.json")).expect("the test scene loads");
    let m = &model.mounts[0];
    let kp = m.mount.static_stiffness_n_m();
    let kq = m.lateral_stiffness_n_m;
    let lever = m.engine_point_m - model.engine.center_of_mass_m;
    (kp, kq, lever.y.abs(), -lever.z, model.engine.mass_kg)
}

/// The shallower root of `h k_p t^2 - b (k_p - k_q) t + h k_q = 0`, `t = tan theta`: the
/// tilt at which the lateral elastic centre reaches the centre of mass.
fn focal_tilt_deg(kp: f64, kq: f64, b: f64, h: f64) -> f64 {
    let p = b * (kp - kq);
    let disc = p * p - 4.0 * h * h * kp * kq;
    assert!(disc > 0.0, "the test scene has a focal tilt");
    ((p - disc.sqrt()) / (2.0 * h * kp)).atan().to_degrees()
}

/// Tilting the four mounts into a V, the study finds the closed-form focal angle within
/// 0.5 %, and the written scene's roll mode, as `modes` reports it, holds more than 99 % of
/// its kinetic energy in the roll coordinate, exactly what the study claimed.
#[test]
fn the_focalization_angle_matches_the_closed_form() {
    let (kp, kq, b, h, _) = scene_constants();
    let expected = focal_tilt_deg(kp, kq, b, h);
    let dir = tempfile::tempdir().expect("a temporary folder");
    let scene = dir.path().join("placed.json");
    let study = design_json(
        &spec("placement-focal.json"),
        &["--scene-out", scene.to_str().expect("utf-8")],
    );
    let best = &study["best"];
    let tilt = f(&best["placement"][0]["lateral_tilt_deg"]);
    for m in best["placement"].as_array().expect("a list") {
        assert_eq!(f(&m["lateral_tilt_deg"]), tilt, "the group tilts alike");
    }
    let relative = (tilt / expected - 1.0).abs();
    eprintln!(
        "focal tilt: design {tilt:.6} deg, closed form {expected:.6} deg ({:.2e} relative)",
        relative
    );
    assert!(relative < 5e-3, "{tilt} against {expected}");
    let claimed = &best["properties"]["roll"];
    let before = f(&study["before"]["properties"]["roll"]["roll_energy_share"]);
    assert!(before < 0.99, "the vertical layout is coupled: {before}");

    let report = modes_json(&scene);
    let roll = report["tra"]["roll_mode"].as_u64().expect("a roll mode") as usize;
    let mode = &report["modes"][roll];
    let share = f(&mode["energy"]["engine"][3]);
    eprintln!("roll energy share {share:.6} (vertical layout {before:.6})");
    assert!(share > 0.99, "{share}");
    assert!((share - f(&claimed["roll_energy_share"])).abs() < 1e-9);
    assert!((f(&mode["tra_roll_share"]) - f(&claimed["tra_roll_share"])).abs() < 1e-9);
    assert!(
        (f(&mode["frequency_hz"]) / f(&claimed["frequency_hz"]) - 1.0).abs() < 1e-9,
        "{mode} against {claimed}"
    );
    // Every named mode at the frequency `modes` finds.
    let reported: Vec<f64> = report["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|m| f(&m["frequency_hz"]))
        .collect();
    for named in best["properties"]["modes"].as_array().expect("six modes") {
        let fz = f(&named["frequency_hz"]);
        assert!(
            reported.iter().any(|r| (r / fz - 1.0).abs() < 1e-9),
            "{named} not among {reported:?}"
        );
    }

    // `run` loads and runs the written scene.
    let out = mountsim(&["run", "--quiet", scene.to_str().expect("utf-8")]);
    assert!(out.status.success(), "{}", common::stderr(&out));
}

/// Scaling the rates of four vertical mounts, the study puts the bounce mode at 10 Hz with
/// the closed-form scale `m (2 pi f)^2 / (4 k_p)`.
#[test]
fn the_bounce_rate_scale_matches_the_closed_form() {
    let (kp, _, _, _, m) = scene_constants();
    let target_hz = 10.0;
    let expected = m * (std::f64::consts::TAU * target_hz).powi(2) / (4.0 * kp);
    let study = design_json(&spec("placement-bounce.json"), &[]);
    let scale = f(&study["best"]["placement"][0]["rate_scale"]);
    let z = &study["best"]["properties"]["modes"][2];
    assert_eq!(z["name"], "z");
    let relative = (scale / expected - 1.0).abs();
    eprintln!(
        "rate scale: design {scale:.8}, closed form {expected:.8} ({relative:.2e}); bounce {} Hz",
        z["frequency_hz"]
    );
    assert!(relative < 1e-4, "{scale} against {expected}");
    assert!((f(&z["frequency_hz"]) / target_hz - 1.0).abs() < 1e-4);
}

/// Two shards merged give the unsharded study's starts and verdict.
#[test]
fn a_sharded_placement_study_merges_into_the_unsharded_one() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let s = spec("placement-bounce.json");
    let mut parts = Vec::new();
    for i in 1..=2 {
        let part = dir.path().join(format!("part{i}.json"));
        let out = mountsim(&[
            "design",
            s.to_str().expect("utf-8"),
            "--quiet",
            "--shard",
            &format!("{i}/2"),
            "--candidates-out",
            part.to_str().expect("utf-8"),
        ]);
        assert!(out.status.success(), "{}", common::stderr(&out));
        parts.push(part);
    }
    let merged = dir.path().join("merged.json");
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| p.to_str().expect("utf-8")));
    args.extend(["--out", merged.to_str().expect("utf-8")]);
    let out = mountsim(&args);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let whole = dir.path().join("whole.json");
    let unsharded = design_json(&s, &["--candidates-out", whole.to_str().expect("utf-8")]);
    let read = |p: &Path| -> Value {
        serde_json::from_str(&std::fs::read_to_string(p).expect("written")).expect("JSON")
    };
    let (merged_value, whole_value) = (read(&merged), read(&whole));
    for field in ["spec", "samples", "starts"] {
        assert_eq!(merged_value[field], whole_value[field], "{field}");
    }
    assert_eq!(merged_value["shard_count"], 2);
    let from_merged = design_json(&s, &["--candidates", merged.to_str().expect("utf-8")]);
    assert_eq!(from_merged["best"], unsharded["best"]);
}

/// The shipped placement spec reads, with its four variables, and its idle firing
/// frequency is order 2 at 800 rpm.
#[test]
fn the_shipped_placement_spec_reads() {
    let problem = mountsim::design::placement::read_placement_spec(
        &root().join("scenes/design-standard-placement.json"),
    )
    .expect("the shipped spec");
    assert_eq!(problem.dimensions(), 4);
    let (f_hz, margin, _) = &problem.targets.away_from[0];
    assert!((f_hz - 2.0 * 800.0 / 60.0).abs() < 1e-12 && *margin == 0.25);
}
