//! Order cuts through the real binary: the order cut tracked on the crank angle of the
//! plain standard run-up agrees with the steady solve's at the same speeds (an independent
//! frequency-domain answer) within 0.5 dB and 3 degrees, away from the resonance crossings
//! (order frequencies within 15 % of a natural frequency of `mountsim modes`).

mod common;

use common::{mountsim, stderr};
use serde_json::Value;

fn json(args: &[&str]) -> Value {
    let out = mountsim(args);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("json")
}

#[test]
fn tracked_order_cuts_agree_with_the_steady_solve() {
    let scene = "scenes/standard-plain-runup.json";
    let modes: Vec<f64> = json(&["modes", scene, "--json"])["modes"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|m| m["frequency_hz"].as_f64().expect("frequency"))
        .collect();
    let cuts = json(&["orders", scene, "--json"]);
    let (mut compared, mut worst_db, mut worst_deg) = (0, 0.0f64, 0.0f64);
    let mut orders_seen = std::collections::BTreeSet::new();
    for cut in cuts["cuts"].as_array().expect("cuts") {
        let tracked = cut["tracked"].as_array().expect("tracked");
        let steady = cut["steady"].as_array().expect("steady");
        assert_eq!(tracked.len(), steady.len());
        for (t, s) in tracked.iter().zip(steady) {
            let f = t["frequency_hz"].as_f64().expect("f");
            if modes.iter().any(|m| (f - m).abs() < 0.15 * m) {
                continue;
            }
            let db = t["level_db"].as_f64().expect("dB") - s["level_db"].as_f64().expect("dB");
            let mut deg =
                t["phase_deg"].as_f64().expect("deg") - s["phase_deg"].as_f64().expect("deg");
            deg -= 360.0 * (deg / 360.0).round();
            assert!(
                db.abs() <= 0.5 && deg.abs() <= 3.0,
                "order {} at {} rpm, {}: {db:.3} dB, {deg:.3} deg",
                cut["order"],
                t["rpm"],
                cut["mount"]
            );
            worst_db = worst_db.max(db.abs());
            worst_deg = worst_deg.max(deg.abs());
            compared += 1;
            orders_seen.insert(cut["order"].to_string());
        }
    }
    // Orders 1, 2 and 6 at 4 mounts over 1100 to 5900 rpm in 100 rpm steps, less the
    // crossings.
    assert_eq!(orders_seen.len(), 3, "{orders_seen:?}");
    assert!(compared > 400, "{compared} points compared");
    eprintln!("{compared} points: worst {worst_db:.3} dB, {worst_deg:.3} deg");
}

/// The Campbell map's level along each order line (a short-time spectrum of the real run)
/// agrees with the steady solve's order level at the frame's speed within 1 dB on the plain
/// standard run-up, from 2000 rpm (below it, orders 1 and 2 lie within 2.3 resolution widths
/// of each other) and away from the resonance crossings.
#[test]
fn the_campbell_map_follows_the_order_levels() {
    let scene = "scenes/standard-plain-runup.json";
    let report = json(&["campbell", scene, "--json"]);
    let natural: Vec<f64> = report["natural_frequencies_hz"]
        .as_array()
        .expect("modes")
        .iter()
        .map(|f| f.as_f64().expect("f"))
        .collect();
    let (mut compared, mut worst) = (0, 0.0f64);
    for line in report["order_lines"].as_array().expect("lines") {
        for p in line["points"].as_array().expect("points") {
            let v: Vec<f64> = p
                .as_array()
                .expect("point")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect();
            let (rpm, hz, map_db, steady_db) = (v[0], v[1], v[2], v[3]);
            if rpm < 2000.0 || natural.iter().any(|f| (hz - f).abs() < 0.15 * f) {
                continue;
            }
            assert!(
                (map_db - steady_db).abs() <= 1.0,
                "order {} of {} at {rpm} rpm: map {map_db:.2} dB, steady {steady_db:.2} dB",
                line["order"],
                line["map"]
            );
            worst = worst.max((map_db - steady_db).abs());
            compared += 1;
        }
    }
    assert!(compared > 1000, "{compared} points compared");
    eprintln!("campbell: {compared} points, worst {worst:.3} dB");
}

/// Several scenes in one call: each scene's cuts are those it gets alone (the runs are
/// independent), named by its file, and the overlaid figure and the UFF file are written;
/// a plotted mount that a scene lacks is refused before any run, with nothing left behind.
#[test]
fn several_scenes_are_cut_as_each_alone_and_overlaid() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let plain = "scenes/standard-plain-runup.json";
    let periodic = "scenes/standard-periodic-runup.json";
    let both = json(&[
        "orders",
        plain,
        periodic,
        "--test-duration",
        "--json",
        "--plot",
        &p("cuts.png"),
        "--mount",
        "rear_left",
        "--uff",
        &p("cuts.uff"),
    ]);
    let alone = json(&["orders", periodic, "--test-duration", "--json"]);
    let cuts = both["cuts"].as_array().expect("cuts");
    let of = |scene: &str| -> Vec<Value> {
        cuts.iter()
            .filter(|c| c["scene"] == scene)
            .cloned()
            .collect()
    };
    assert_eq!(of(plain).len() + of(periodic).len(), cuts.len());
    assert!(!of(plain).is_empty());
    assert_eq!(&of(periodic), alone["cuts"].as_array().expect("cuts"));
    let png = std::fs::read(dir.path().join("cuts.png")).expect("the figure");
    assert!(png.starts_with(b"\x89PNG"));
    let uff = std::fs::read_to_string(dir.path().join("cuts.uff")).expect("the UFF file");
    // One dataset 58 per cut (tests/run.sh reads the values back with pyuff).
    assert_eq!(uff.matches("    -1\n    58\n").count(), cuts.len());

    let out = mountsim(&[
        "orders",
        plain,
        periodic,
        "--plot",
        &p("none.png"),
        "--mount",
        "middle",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        stderr(&out).trim_end(),
        "error: --mount: scenes/standard-plain-runup.json: no mount named \"middle\" (the scene's mounts: front_left, front_right, rear_left, rear_right)"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("dir").count(),
        2,
        "only the first call's files"
    );
}
