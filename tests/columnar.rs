//! `run --csv/--parquet/--wav` through the real binary: the CSV's rows are the MCAP's
//! samples of the same run (read with the mcap crate), the WAV has the run's span at a
//! standard rate, and bad arguments are refused before any work with nothing left behind.
//! (tests/run.sh reads the same outputs with pandas, pyarrow and Python's `wave`.)

mod common;

use common::{entries, mcap_messages as messages, mountsim, stderr};
use serde_json::Value;

/// Runs `scene` for `duration_s` seconds, quietly, with the output flags `outputs`.
fn run(scene: &str, duration_s: &str, outputs: &[impl AsRef<str>]) -> std::process::Output {
    let mut args = vec!["run", scene, "--duration", duration_s, "--quiet"];
    args.extend(outputs.iter().map(AsRef::as_ref));
    mountsim(&args)
}

/// The flags writing `r.csv`, `r.parquet` and `r.wav` into `dir`, then `more`.
fn columnar_outputs(dir: &std::path::Path, more: &[&str]) -> Vec<String> {
    ["csv", "parquet", "wav"]
        .iter()
        .flat_map(|ext| {
            let path = dir.join(format!("r.{ext}"));
            [format!("--{ext}"), path.to_string_lossy().into_owned()]
        })
        .chain(more.iter().map(|s| s.to_string()))
        .collect()
}

const SCENE: &str = "scenes/standard-periodic-3000rpm.json";

#[test]
fn the_csv_rows_are_the_mcap_samples() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let out = run(
        SCENE,
        "0.05",
        &columnar_outputs(
            dir.path(),
            &["--mcap", &p("r.mcap"), "--wav-mount", "rear_right"],
        ),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        entries(dir.path()),
        ["r.csv", "r.mcap", "r.parquet", "r.wav"],
        "no temporary file is left"
    );
    let mcap = std::fs::read(dir.path().join("r.mcap")).expect("mcap");
    let rotors = messages(&mcap, "/rotors");
    let rear_right = messages(&mcap, "/mounts/rear_right/transmitted");
    let engine = messages(&mcap, "/engine/state");
    let receiver = messages(&mcap, "/receiver/state");
    let csv = std::fs::read_to_string(dir.path().join("r.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let mut expected = vec!["time_s", "crank_angle_rad", "rpm"];
    let mounts = ["front_left", "front_right", "rear_left", "rear_right"];
    let names: Vec<String> = mounts
        .iter()
        .flat_map(|m| {
            [
                format!("{m}.transmitted_m_s2"),
                format!("{m}.bottom_force_n"),
            ]
        })
        .chain(
            ["engine", "receiver"]
                .iter()
                .flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}.acceleration_{a}_m_s2"))),
        )
        .collect();
    expected.extend(names.iter().map(|s| s.as_str()));
    assert_eq!(header, expected);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), rotors.len());
    assert_eq!(rows.len(), 500, "0.05 s at 10 kHz, from t = 0");
    let f = |v: &Value| v.as_f64().expect("a number");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], f(&rotors[k]["time_s"]));
        assert_eq!(row[1], f(&rotors[k]["crank_angle_rad"]));
        assert_eq!(row[2], f(&rotors[k]["rpm"]));
        assert_eq!(row[9], f(&rear_right[k]["transmitted_acceleration_m_s2"]));
        assert_eq!(row[10], f(&rear_right[k]["bottom_force_n"]));
        for a in 0..3 {
            assert_eq!(row[11 + a], f(&engine[k]["linear_acceleration_m_s2"][a]));
            assert_eq!(row[14 + a], f(&receiver[k]["linear_acceleration_m_s2"][a]));
        }
    }
    // 0.05 s at 48 kHz (10 kHz is not an audio rate), normalised to the peak.
    let mut wav = hound::WavReader::open(dir.path().join("r.wav")).expect("wav");
    let spec = wav.spec();
    assert_eq!(
        (spec.channels, spec.sample_rate, spec.bits_per_sample),
        (1, 48_000, 16)
    );
    let samples: Vec<i16> = wav.samples::<i16>().map(|s| s.expect("sample")).collect();
    // The span of the 500 samples, 0.0499 s, at 48 kHz.
    assert_eq!(samples.len(), 2396);
    let peak = samples
        .iter()
        .map(|s| s.unsigned_abs())
        .max()
        .expect("samples");
    assert_eq!(peak, 32767);
}

#[test]
fn bad_outputs_are_refused_before_the_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let out = run(
        SCENE,
        "0.05",
        &["--wav", &p("r.wav"), "--wav-mount", "middle"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        stderr(&out).trim_end(),
        "error: --wav-mount: scenes/standard-periodic-3000rpm.json: no mount named \"middle\" (the scene's mounts: front_left, front_right, rear_left, rear_right)"
    );
    let out = run(
        SCENE,
        "0.05",
        &["--csv", &p("same"), "--parquet", &p("same")],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("is also the file of --csv"),
        "{}",
        stderr(&out)
    );
    assert!(entries(dir.path()).is_empty(), "{:?}", entries(dir.path()));
}

/// The size estimates `run` refuses absurd outputs by (record::columnar, record::wav)
/// against the real files of short runs: the CSV within 25 % (it prints each double in its
/// shortest round-trip form, whose length varies), Parquet within 10 % and WAV within 1 %
/// (both fixed-width). And a run whose CSV alone would be beyond the limit is refused before
/// it starts, with the estimate.
#[test]
fn the_size_estimates_match_the_files_written() {
    use mountsim::record::{columnar, wav};
    let dir = tempfile::tempdir().expect("tempdir");
    let p = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    for scene in [SCENE, "scenes/standard-plain-runup.json"] {
        let duration_s = 0.5;
        let out = run(
            scene,
            &duration_s.to_string(),
            &columnar_outputs(dir.path(), &["--force"]),
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let checked = mountsim::load(std::path::Path::new(scene)).expect("scene");
        let model = &checked.model;
        let rate_hz = model.time.record_rate_hz;
        let rows = duration_s * rate_hz;
        let columns = columnar::column_count(
            model.mounts.len(),
            matches!(model.receiver, mountsim::model::Receiver::Body { .. }),
        );
        let size = |name: &str| {
            std::fs::metadata(dir.path().join(name))
                .expect("file")
                .len() as f64
        };
        let csv = size("r.csv") / columnar::estimated_csv_bytes(rows, columns);
        let parquet = size("r.parquet")
            / columnar::estimated_parquet_bytes(rows, columns, checked.text.len());
        let wav = size("r.wav") / wav::estimated_wav_bytes(duration_s, rate_hz);
        eprintln!(
            "{scene}: real / estimated size: CSV {csv:.3}, Parquet {parquet:.3}, WAV {wav:.4}"
        );
        assert!((0.75..=1.25).contains(&csv), "{scene}: CSV {csv}");
        assert!((0.9..=1.1).contains(&parquet), "{scene}: Parquet {parquet}");
        assert!((0.99..=1.01).contains(&wav), "{scene}: WAV {wav}");
    }
    let out = run(SCENE, "1e5", &["--csv", &p("huge.csv")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    // 1e9 rows of 17 columns at 20 bytes a value.
    assert!(
        err.contains("would write about 340.0 GB (CSV 340.0 GB;"),
        "{err}"
    );
    assert!(!dir.path().join("huge.csv").exists());
}
