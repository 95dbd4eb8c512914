//! Recordings of real runs through the real binary: the MCAP file read back with the mcap
//! crate against the run's own summary, and a run interrupted by SIGINT that still leaves a
//! valid file. The completed recording is kept at target/test-recordings/standard.mcap for
//! the Python reader check that tests/run.sh runs after the Rust tests.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde_json::Value;

mod common;

use common::{bin, mcap_messages as messages, mcap_metadata as metadata};

fn keep_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-recordings");
    std::fs::create_dir_all(&d).expect("target dir");
    d
}

#[test]
fn mcap_of_a_real_run_holds_what_the_metrics_used() {
    let path = keep_dir().join("standard.mcap");
    let out = bin()
        .args([
            "run",
            "scenes/standard-periodic-3000rpm.json",
            "--duration",
            "0.3",
            "--json",
            "--force",
            "--mcap",
        ])
        .arg(&path)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value = serde_json::from_slice(&out.stdout).expect("summary JSON");
    let bytes = std::fs::read(&path).expect("recording written");
    let stats = mcap::Summary::read(&bytes)
        .expect("readable")
        .expect("summary")
        .stats
        .expect("statistics");
    // 0.3 s at 10 kHz: 3000 samples on every channel.
    for topic in [
        "/engine/state",
        "/receiver/state",
        "/rotors",
        "/mounts/front_left/transmitted",
        "/mounts/rear_right/transmitted",
    ] {
        assert_eq!(messages(&bytes, topic).len(), 3000, "{topic}");
    }
    // Plus the Foxglove 3D channels (/tf, /scene) at every SCENE_DECIMATION-th sample.
    assert_eq!(
        stats.message_count,
        3000 * (3 + 4) + 2 * 3000 / mountsim::record::mcap::SCENE_DECIMATION
    );
    // The RMS recomputed from the file equals the summary's, for every mount.
    let from = summary["window_s"][0].as_f64().expect("window");
    for m in summary["mounts"].as_array().expect("mounts") {
        let name = m["name"].as_str().expect("name");
        let values: Vec<f64> = messages(&bytes, &format!("/mounts/{name}/transmitted"))
            .iter()
            .filter(|v| v["time_s"].as_f64().expect("t") + 1e-12 >= from)
            .map(|v| v["transmitted_acceleration_m_s2"].as_f64().expect("a"))
            .collect();
        let rms = (values.iter().map(|x| x * x).sum::<f64>() / values.len() as f64).sqrt();
        assert_eq!(
            rms,
            m["transmitted_rms_m_s2"].as_f64().expect("rms"),
            "{name}"
        );
    }
    let run = metadata(&bytes, "run").expect("run record");
    assert_eq!(run.get("status").map(String::as_str), Some("completed"));
    assert!(metadata(&bytes, "summary").is_some());
    let scene = metadata(&bytes, "scene").expect("scene record");
    assert!(scene.values().any(|v| v.contains("standard scene")));
}

#[cfg(unix)]
#[test]
fn sigint_leaves_a_valid_recording_marked_interrupted() {
    let path = keep_dir().join("interrupted.mcap");
    let mut child = bin()
        .args([
            "run",
            "scenes/standard-periodic-3000rpm.json",
            "--duration",
            "60",
            "--quiet",
            "--force",
            "--mcap",
        ])
        .arg(&path)
        .spawn()
        .expect("starts");
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let exit = child.wait().expect("exits");
    assert!(!exit.success(), "an interrupted run exits non-zero");
    let bytes = std::fs::read(&path).expect("the recording is there");
    let run = metadata(&bytes, "run").expect("run record");
    assert_eq!(run.get("status").map(String::as_str), Some("interrupted"));
    let n = messages(&bytes, "/mounts/front_left/transmitted").len();
    assert!(n > 100 && n < 600_000, "{n} samples before the interrupt");
}

#[cfg(feature = "rerun")]
#[test]
fn rerun_save_of_a_real_run() {
    let path = keep_dir().join("standard.rrd");
    let out = bin()
        .args([
            "run",
            "scenes/standard-periodic-3000rpm.json",
            "--duration",
            "0.2",
            "--quiet",
            "--force",
        ])
        .arg(format!("--rerun=save={}", path.display()))
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).expect("rrd written");
    assert!(bytes.starts_with(b"RRF2"), "an rrd file");
    assert!(bytes.len() > 10_000);
}

#[test]
fn bad_rerun_argument_is_named() {
    let out = bin()
        .args([
            "run",
            "scenes/standard-periodic-3000rpm.json",
            "--rerun",
            "sav=x.rrd",
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("--rerun: expected spawn, connect[=ADDR] or save=FILE.rrd (got \"sav=x.rrd\")"));
}
