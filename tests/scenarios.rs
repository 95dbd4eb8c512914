//! The shipped scenarios through the real binary: every scene against its committed
//! baseline, the physics of the headline comparison per order and rpm band, `check` failing
//! on a regression, and the bad inputs of comparisons and baselines.

use std::path::Path;

mod common;

use common::mountsim;

use mountsim::linear::LinearModel;
use serde_json::Value;

fn scenes() -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"))
            .expect("scenes/")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| {
                n.ends_with(".json") && !n.starts_with("compare-") && !n.starts_with("design-")
            })
            .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_scene_matches_its_baseline() {
    let names = scenes();
    assert!(names.len() >= 17, "{names:?}");
    for name in &names {
        let out = mountsim(&[
            "check",
            &format!("scenes/{name}"),
            "--baseline",
            &format!("tests/baselines/{name}"),
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{name}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!stdout.contains("FAIL"));
    }
}

#[test]
fn check_fails_on_a_perturbed_baseline_and_names_the_metric() {
    let dir = tempfile::tempdir().expect("temp");
    let text =
        std::fs::read_to_string("tests/baselines/standard-plain-3000rpm.json").expect("baseline");
    let mut b: Value = serde_json::from_str(&text).expect("json");
    let v = b["metrics"]["orders.2.transmitted_rms_m_s2"]
        .as_f64()
        .expect("metric");
    b["metrics"]["orders.2.transmitted_rms_m_s2"] = Value::from(v * 1.01);
    let path = dir.path().join("standard-plain-3000rpm.json");
    std::fs::write(&path, serde_json::to_string_pretty(&b).expect("json")).expect("write");
    let out = mountsim(&[
        "check",
        "scenes/standard-plain-3000rpm.json",
        "--baseline",
        path.to_str().expect("utf-8"),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("orders.2.transmitted_rms_m_s2"))
        .expect("row");
    assert!(line.ends_with("FAIL"), "{line}");
    assert!(stdout.contains("12 of 13 metrics within rtol"), "{stdout}");
    // A looser tolerance lets the same run pass.
    let out = mountsim(&[
        "check",
        "scenes/standard-plain-3000rpm.json",
        "--baseline",
        path.to_str().expect("utf-8"),
        "--rtol",
        "0.02",
    ]);
    assert!(out.status.success());
}

#[test]
fn bad_inputs_of_studies_are_named() {
    let dir = tempfile::tempdir().expect("temp");
    let cmp = dir.path().join("cmp.json");
    std::fs::write(
        &cmp,
        r#"{"reference": "../no-such-scene.json", "scenes": ["../no-such-scene.json"]}"#,
    )
    .expect("write");
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["check".into(), "scenes/no-such.json".into(), "--baseline".into(), "tests/baselines/standard-plain-3000rpm.json".into()],
            "scenes/no-such.json: cannot read: No such file or directory (os error 2)".into(),
        ),
        (
            vec!["check".into(), "scenes/standard-periodic-3000rpm.json".into(), "--baseline".into(), "tests/baselines/standard-plain-3000rpm.json".into()],
            "tests/baselines/standard-plain-3000rpm.json: scene: this baseline is for the scene \"standard-plain-3000rpm.json\", not \"standard-periodic-3000rpm.json\"".into(),
        ),
        (
            vec!["compare".into(), cmp.display().to_string()],
            format!("{}: reference: no scene file at {}", cmp.display(), dir.path().join("../no-such-scene.json").display()),
        ),
        (
            // A fuzzing find: the point count overflowed the integer before the check.
            vec!["steady".into(), "scenes/standard-plain-3000rpm.json".into(), "--rpm-range".into(), "0:1e20:1".into()],
            "--rpm-range: 1.000e20 points is too many (at most 1e7)".into(),
        ),
        (
            vec!["run".into(), "scenes/missing.json".into()],
            "scenes/missing.json: cannot read: No such file or directory".into(),
        ),
    ];
    for (args, message) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = mountsim(&a);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(&message), "{args:?}: got {stderr}");
    }
}

#[test]
fn runs_through_the_binary_are_bit_identical() {
    let a = mountsim(&[
        "run",
        "scenes/standard-periodic-3000rpm.json",
        "--duration",
        "0.2",
        "--json",
    ]);
    let b = mountsim(&[
        "run",
        "scenes/standard-periodic-3000rpm.json",
        "--duration",
        "0.2",
        "--json",
    ]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
}

/// The headline comparison, full run-ups: where the material-periodic mounts win and lose,
/// per order and rpm band.
#[test]
fn headline_comparison_physics() {
    let out = mountsim(&["compare", "scenes/compare-plain-vs-periodic.json", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("json");
    let scenes = v["scenes"].as_array().expect("scenes");
    let find = |stem: &str| {
        scenes
            .iter()
            .find(|s| {
                s["scene"]
                    .as_str()
                    .is_some_and(|n| n.ends_with(&format!("{stem}.json")))
            })
            .expect(stem)
    };
    let orders: Vec<f64> = find("standard-plain-runup")["orders"]
        .as_array()
        .expect("orders")
        .iter()
        .map(|o| o["order"].as_f64().expect("order"))
        .collect();
    let order6 = orders.iter().position(|&o| o == 6.0).expect("order 6");
    let order2 = orders.iter().position(|&o| o == 2.0).expect("order 2");
    let band_il = |s: &Value, lower: f64, order: usize| -> f64 {
        let bands = s["rpm_bands"].as_array().expect("bands");
        let i = bands
            .iter()
            .position(|b| b["lower_rpm"].as_f64() == Some(lower))
            .expect("band");
        s["rpm_band_order_insertion_loss_db"][i][order]
            .as_f64()
            .expect("il")
    };
    // Inside the first stop band (order 6 above 457 Hz, i.e. above 4573 rpm) every
    // material-periodic mount transmits less than the plain one, and more cells win more.
    let family = [
        "standard-periodic-2cells-runup",
        "standard-periodic-3cells-runup",
        "standard-periodic-4cells-runup",
        "standard-periodic-runup",
    ];
    for lower in [5000.0, 5500.0] {
        let il: Vec<f64> = family
            .iter()
            .map(|s| band_il(find(s), lower, order6))
            .collect();
        eprintln!(
            "order 6 insertion loss in {lower}-{} rpm, 2 to 5 cells: {il:?} dB",
            lower + 500.0
        );
        assert!(il.iter().all(|&x| x > 0.0), "{il:?}");
        assert!(
            il.windows(2).all(|w| w[1] > w[0]),
            "insertion loss does not grow with cells: {il:?}"
        );
    }
    assert!(
        band_il(find("standard-periodic-runup"), 5500.0, order6) > 30.0,
        "tens of dB in the stop band"
    );
    // Below the band edge the time domain says what the steady solve predicts: the order-2
    // insertion loss of each material mount in each band, from the steady solve's
    // mean-square over the band's speeds, within 1.5 dB. Bands where order 2 comes within
    // 15 % of one of the mount's surge modes are left out: there the run-up (order 2 sweeps
    // at 33 Hz/s) crosses a lightly damped resonance (the 5-cell mount's first surge mode is
    // at 132.5 Hz, zeta 0.013) too fast for a quasi-steady response (measured: -22.1 dB in
    // the time domain against -24.7 dB steady in 4000-4500 rpm, -20.9 against -26.6 dB in
    // 3500-4000 rpm).
    let steady_il = |periodic: &str, lower: f64| -> f64 {
        let ms = |scene: &str| -> f64 {
            let (model, _) =
                mountsim::load_scene(Path::new(&format!("scenes/{scene}.json"))).expect("scene");
            let linear = LinearModel::assemble(&model);
            let n = 100;
            (0..n)
                .map(|j| {
                    let rpm = lower + 500.0 * (j as f64 + 0.5) / n as f64;
                    let p = linear.steady(&model, rpm);
                    let o = p.orders.iter().find(|o| o.order == 2.0).expect("order 2");
                    o.transmitted_m_s2
                        .iter()
                        .map(|a| 0.5 * a.norm_sqr())
                        .sum::<f64>()
                        / o.transmitted_m_s2.len() as f64
                })
                .sum::<f64>()
                / n as f64
        };
        10.0 * (ms("standard-plain-runup") / ms(periodic)).log10()
    };
    let mut compared = 0;
    for s in family {
        let (model, _) =
            mountsim::load_scene(Path::new(&format!("scenes/{s}.json"))).expect("scene");
        let surge: Vec<f64> = LinearModel::assemble(&model)
            .modes()
            .iter()
            .map(|m| m.0)
            .filter(|&f| f > 20.0)
            .collect();
        for lower in [
            2000.0, 2500.0, 3000.0, 3500.0, 4000.0, 4500.0, 5000.0, 5500.0,
        ] {
            let (f_lo, f_hi) = (2.0 * lower / 60.0, 2.0 * (lower + 500.0) / 60.0);
            if surge.iter().any(|&f| f > f_lo / 1.15 && f < f_hi * 1.15) {
                continue;
            }
            compared += 1;
            let predicted = steady_il(s, lower);
            let got = band_il(find(s), lower, order2);
            assert!(
                (got - predicted).abs() < 1.5,
                "{s} {lower} rpm order 2: time domain {got:.2} dB, steady {predicted:.2} dB"
            );
        }
    }
    assert!(compared >= 12, "only {compared} bands compared");
    // At 2000-2500 rpm (order 2 at 33-42 Hz, below every surge mode) the material mounts lose
    // on order 2, as the steady solve says.
    for s in family {
        assert!(band_il(find(s), 2000.0, order2) < 0.0, "{s}");
    }
    // The plain aluminium strut isolates worse than the rubber and material mounts overall.
    let strut = find("standard-aluminium-strut-runup")["insertion_loss_db"]
        .as_f64()
        .expect("il");
    for s in family.iter().chain(["standard-plain-runup"].iter()) {
        assert!(
            strut < find(s)["insertion_loss_db"].as_f64().expect("il") - 20.0,
            "{s}"
        );
    }
}
