//! The `Recorder` contract, one suite run over every recorder: MCAP, Rerun (`.rrd`), CSV,
//! Parquet, WAV and the metrics (whose series the UFF time histories are written from).
//!
//! What the driver loop relies on, checked for each with the same synthetic run (two mounts,
//! a receiver body, samples at 48 kHz so that the WAV needs no resampling) and read back
//! with an independent reader of each format (the `mcap`, `rerun`, `parquet` and `hound`
//! crates, a CSV split by hand, the metrics' own series):
//! - a completed run: every sample reaches the output, in order, with the values fed (to
//!   the format's resolution: exact for text and doubles, 1/32767 of the peak for 16-bit
//!   PCM; the `.rrd` by its row count), and the output is complete;
//! - a run that failed or was interrupted after some samples: `finish` succeeds, and the
//!   output either holds those samples and says how the run ended (MCAP, Parquet, `.rrd`)
//!   or reports itself incomplete so that the caller does not keep it (CSV, WAV);
//! - a run without samples: a valid, empty output;
//! - calls out of order (a sample before `start`, after `finish`, `finish` twice) never
//!   panic.
//!
//! The per-recorder suites (`tests/mcap_recorder.rs`, `tests/rerun_recorder.rs`,
//! `tests/columnar.rs`) check what only one format has: schemas, metadata, entities, the
//! columns through the binary.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

mod common;

use mountsim::metrics::MetricsRecorder;
use mountsim::record::columnar::CsvRecorder;
#[cfg(feature = "parquet")]
use mountsim::record::columnar::ParquetRecorder;
use mountsim::record::mcap::{McapOptions, McapRecorder};
#[cfg(feature = "rerun")]
use mountsim::record::rerun::{RerunOptions, RerunRecorder};
use mountsim::record::wav::WavRecorder;
use mountsim::record::{BodySample, MountSample, Recorder, RunInfo, RunOutcome, Sample};

const MOUNTS: [&str; 2] = ["front", "rear"];
const ROTORS: [&str; 1] = ["crank"];
/// A standard audio rate: the WAV holds the samples as fed.
const RATE_HZ: f64 = 48_000.0;
const SAMPLES: usize = 1_000;
const NODES_PER_MOUNT: usize = 5;

fn run_info() -> RunInfo {
    common::synthetic_run_info(&MOUNTS, &ROTORS, NODES_PER_MOUNT, RATE_HZ, SAMPLES, true)
}

fn time_s(i: usize) -> f64 {
    i as f64 / RATE_HZ
}

/// Mount `k`'s transmitted acceleration at `t`: a 440 Hz tone, m/s^2.
fn transmitted(k: usize, t: f64) -> f64 {
    (2.5 + k as f64) * (TAU * 440.0 * t + 0.3 * k as f64).sin()
}

fn body(t: f64, scale: f64) -> BodySample {
    let (s, c) = (TAU * 25.0 * t).sin_cos();
    BodySample {
        position_m: [scale * 1e-3 * s, 0.0, scale * 1e-3 * c],
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        linear_acceleration_m_s2: [scale * s, 0.0, scale * c],
        ..BodySample::default()
    }
}

/// Feeds samples `0..count` of the synthetic run.
fn feed(recorder: &mut dyn Recorder, count: usize) {
    for i in 0..count {
        let t = time_s(i);
        let mounts: Vec<MountSample> = (0..MOUNTS.len())
            .map(|k| MountSample {
                transmitted_acceleration_m_s2: transmitted(k, t),
                bottom_force_n: 1000.0 + 10.0 * transmitted(k, t),
                snubber_force_n: None,
            })
            .collect();
        let nodes: Vec<Vec<f64>> = (0..MOUNTS.len())
            .map(|_| vec![0.0; NODES_PER_MOUNT])
            .collect();
        let sample = Sample {
            time_s: t,
            crank_angle_rad: TAU * 50.0 * t,
            rpm: 3000.0,
            engine: body(t, 1.0),
            receiver: Some(body(t, 0.1)),
            mounts: &mounts,
            rotor_forces_n: &[[100.0, 0.0, 0.0]],
            node_displacements_m: &nodes,
        };
        recorder.record(&sample).expect("record");
    }
}

/// What a recorder's output holds, read back independently of the recorder.
#[derive(Debug, Default)]
struct Readback {
    /// The recorded instants (empty where the format does not hold them).
    times_s: Vec<f64>,
    /// Mount 0's transmitted acceleration per sample, m/s^2 (None: the format's reader
    /// here counts rows only).
    transmitted_m_s2: Option<Vec<f64>>,
    /// The number of samples.
    samples: usize,
    /// How the run ended, as the output says (None: the format cannot say).
    status: Option<String>,
    /// The resolution of the values, relative to their peak (0: exact).
    resolution: f64,
}

/// A recorder under the contract, with the reader of its output.
trait Subject {
    /// The recorder's name in messages.
    fn name(&self) -> &'static str;
    /// A fresh recorder writing to `path`.
    fn create(&self, path: &Path) -> Box<dyn Contracted>;
    /// Reads back what the recorder left at `path` (for the metrics, kept by the recorder).
    fn read(&self, path: &Path, recorder: &dyn Contracted) -> Readback;
    /// Whether the output of a run that did not complete is kept, saying how it ended.
    fn keeps_unfinished(&self) -> bool;
}

/// A recorder, and whether its output is complete (every recorder has the method; the
/// trait does not).
trait Contracted: Recorder {
    fn is_complete(&self) -> bool;
    fn as_metrics(&self) -> Option<&MetricsRecorder> {
        None
    }
}

impl Contracted for McapRecorder {
    fn is_complete(&self) -> bool {
        McapRecorder::is_complete(self)
    }
}
impl Contracted for CsvRecorder {
    fn is_complete(&self) -> bool {
        CsvRecorder::is_complete(self)
    }
}
#[cfg(feature = "parquet")]
impl Contracted for ParquetRecorder {
    fn is_complete(&self) -> bool {
        ParquetRecorder::is_complete(self)
    }
}
impl Contracted for WavRecorder {
    fn is_complete(&self) -> bool {
        WavRecorder::is_complete(self)
    }
}
#[cfg(feature = "rerun")]
impl Contracted for RerunRecorder {
    fn is_complete(&self) -> bool {
        RerunRecorder::is_complete(self)
    }
}
impl Contracted for MetricsRecorder {
    /// The metrics are held in memory and always whole.
    fn is_complete(&self) -> bool {
        true
    }
    fn as_metrics(&self) -> Option<&MetricsRecorder> {
        Some(self)
    }
}

struct Mcap;
impl Subject for Mcap {
    fn name(&self) -> &'static str {
        "mcap"
    }
    fn create(&self, path: &Path) -> Box<dyn Contracted> {
        Box::new(McapRecorder::create(path, McapOptions::default()).expect("create"))
    }
    fn read(&self, path: &Path, _: &dyn Contracted) -> Readback {
        let bytes = std::fs::read(path).expect("read");
        let messages = common::mcap_messages(&bytes, &format!("/mounts/{}/transmitted", MOUNTS[0]));
        let field = |m: &serde_json::Value, key: &str| m[key].as_f64().expect(key);
        Readback {
            samples: messages.len(),
            times_s: messages.iter().map(|m| field(m, "time_s")).collect(),
            transmitted_m_s2: Some(
                messages
                    .iter()
                    .map(|m| field(m, "transmitted_acceleration_m_s2"))
                    .collect(),
            ),
            status: common::mcap_metadata(&bytes, "run").map(|run| run["status"].clone()),
            resolution: 0.0,
        }
    }
    fn keeps_unfinished(&self) -> bool {
        true
    }
}

struct Csv;
impl Subject for Csv {
    fn name(&self) -> &'static str {
        "csv"
    }
    fn create(&self, path: &Path) -> Box<dyn Contracted> {
        Box::new(CsvRecorder::create_named(path, path).expect("create"))
    }
    fn read(&self, path: &Path, _: &dyn Contracted) -> Readback {
        let text = std::fs::read_to_string(path).expect("read");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
        let column = |name: &str| {
            header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
        };
        let (t, a) = (
            column("time_s"),
            column(&format!("{}.transmitted_m_s2", MOUNTS[0])),
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| {
                let row: Vec<f64> = l.split(',').map(|v| v.parse().expect("a number")).collect();
                assert_eq!(row.len(), header.len(), "a whole row: {l}");
                row
            })
            .collect();
        Readback {
            samples: rows.len(),
            times_s: rows.iter().map(|r| r[t]).collect(),
            transmitted_m_s2: Some(rows.iter().map(|r| r[a]).collect()),
            status: None,
            resolution: 0.0,
        }
    }
    fn keeps_unfinished(&self) -> bool {
        false
    }
}

#[cfg(feature = "parquet")]
struct Parquet;
#[cfg(feature = "parquet")]
impl Subject for Parquet {
    fn name(&self) -> &'static str {
        "parquet"
    }
    fn create(&self, path: &Path) -> Box<dyn Contracted> {
        Box::new(ParquetRecorder::create_named(path, path).expect("create"))
    }
    fn read(&self, path: &Path, _: &dyn Contracted) -> Readback {
        use arrow_array::{cast::AsArray, types::Float64Type};
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let file = std::fs::File::open(path).expect("open");
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("a Parquet file");
        let status = builder
            .metadata()
            .file_metadata()
            .key_value_metadata()
            .and_then(|kv| kv.iter().find(|k| k.key == "mountsim.status"))
            .and_then(|k| k.value.clone());
        let (mut times_s, mut values) = (Vec::new(), Vec::new());
        for batch in builder.build().expect("reader") {
            let batch = batch.expect("a batch");
            let column = |name: &str| -> Vec<f64> {
                batch
                    .column_by_name(name)
                    .unwrap_or_else(|| panic!("no column {name}"))
                    .as_primitive::<Float64Type>()
                    .values()
                    .to_vec()
            };
            times_s.extend(column("time_s"));
            values.extend(column(&format!("{}.transmitted_m_s2", MOUNTS[0])));
        }
        Readback {
            samples: values.len(),
            times_s,
            transmitted_m_s2: Some(values),
            status,
            resolution: 0.0,
        }
    }
    fn keeps_unfinished(&self) -> bool {
        true
    }
}

struct Wav;
impl Subject for Wav {
    fn name(&self) -> &'static str {
        "wav"
    }
    fn create(&self, path: &Path) -> Box<dyn Contracted> {
        Box::new(WavRecorder::create_named(path, path, 0, MOUNTS[0]))
    }
    fn read(&self, path: &Path, _: &dyn Contracted) -> Readback {
        let bytes = std::fs::read(path).expect("read");
        let mut reader = hound::WavReader::new(std::io::Cursor::new(&bytes)).expect("a WAV file");
        assert_eq!(reader.spec().sample_rate, RATE_HZ as u32);
        let pcm: Vec<i16> = reader
            .samples::<i16>()
            .map(|s| s.expect("a sample"))
            .collect();
        // The full scale from the INFO comment, `full_scale_m_s2=G; ...`.
        let text = String::from_utf8_lossy(&bytes);
        let g: f64 = text
            .split("full_scale_m_s2=")
            .nth(1)
            .and_then(|rest| rest.split(';').next())
            .expect("the full scale in the comment")
            .parse()
            .expect("a number");
        Readback {
            samples: pcm.len(),
            times_s: (0..pcm.len()).map(time_s).collect(),
            transmitted_m_s2: Some(
                pcm.iter()
                    .map(|&s| f64::from(s) / f64::from(i16::MAX) * g)
                    .collect(),
            ),
            status: None,
            // Rounded to the nearest of 32767 steps of the peak.
            resolution: 0.5 / f64::from(i16::MAX),
        }
    }
    fn keeps_unfinished(&self) -> bool {
        false
    }
}

#[cfg(feature = "rerun")]
struct Rrd;
#[cfg(feature = "rerun")]
impl Subject for Rrd {
    fn name(&self) -> &'static str {
        "rrd"
    }
    fn create(&self, path: &Path) -> Box<dyn Contracted> {
        Box::new(RerunRecorder::save(path, RerunOptions::default()).expect("save"))
    }
    fn read(&self, path: &Path, _: &dyn Contracted) -> Readback {
        use rerun::external::re_log_encoding::DecoderApp;
        use rerun::log::LogMsg;
        let file = std::fs::File::open(path).expect("open");
        let messages = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("decoder");
        let entity = format!("mounts/{}/transmitted", MOUNTS[0]);
        let (mut rows, mut run) = (0, false);
        for message in messages {
            let LogMsg::ArrowMsg(_, arrow) = message.expect("a message") else {
                continue;
            };
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("a chunk");
            let path = chunk.entity_path().to_string();
            let path = path.trim_start_matches('/');
            // The samples are the rows on the simulation's timeline (a static chunk styles
            // the series).
            if path == entity && chunk.timelines().keys().any(|t| t.as_str() == "sim_time") {
                rows += chunk.num_rows();
            }
            run |= path == "run";
        }
        Readback {
            samples: rows,
            // The run's ending is the `run` document (its text is checked by the Rerun
            // suite); here it is there or not.
            status: run.then(|| "written".to_string()),
            ..Readback::default()
        }
    }
    fn keeps_unfinished(&self) -> bool {
        true
    }
}

struct Metrics;
impl Subject for Metrics {
    fn name(&self) -> &'static str {
        "metrics"
    }
    fn create(&self, _: &Path) -> Box<dyn Contracted> {
        Box::new(MetricsRecorder::new(0.0, Vec::new()))
    }
    fn read(&self, _: &Path, recorder: &dyn Contracted) -> Readback {
        let m = recorder.as_metrics().expect("the metrics recorder");
        assert_eq!(m.summary().samples, m.times_s.len());
        Readback {
            samples: m.times_s.len(),
            times_s: m.times_s.clone(),
            transmitted_m_s2: Some(m.transmitted_m_s2[0].clone()),
            status: None,
            resolution: 0.0,
        }
    }
    fn keeps_unfinished(&self) -> bool {
        true
    }
}

fn subjects() -> Vec<Box<dyn Subject>> {
    vec![
        Box::new(Mcap),
        Box::new(Csv),
        #[cfg(feature = "parquet")]
        Box::new(Parquet),
        Box::new(Wav),
        #[cfg(feature = "rerun")]
        Box::new(Rrd),
        Box::new(Metrics),
    ]
}

/// Runs `count` samples through a fresh recorder of `subject` and finishes with `outcome`.
fn run(
    subject: &dyn Subject,
    dir: &Path,
    count: usize,
    outcome: &RunOutcome,
) -> (PathBuf, Box<dyn Contracted>) {
    let path = dir.join(format!("{}-{count}.{}", subject.name(), subject.name()));
    let mut recorder = subject.create(&path);
    recorder.start(&run_info()).expect("start");
    feed(recorder.as_mut(), count);
    recorder.finish(outcome).expect("finish");
    (path, recorder)
}

/// The samples read back are the first `count` fed, in order, to the format's resolution.
fn check_values(subject: &dyn Subject, back: &Readback, count: usize) {
    let name = subject.name();
    assert_eq!(back.samples, count, "{name}: samples");
    if !back.times_s.is_empty() {
        let expected: Vec<f64> = (0..count).map(time_s).collect();
        assert_eq!(back.times_s, expected, "{name}: times");
    }
    if let Some(values) = &back.transmitted_m_s2 {
        let expected: Vec<f64> = (0..count).map(|i| transmitted(0, time_s(i))).collect();
        let peak = expected.iter().fold(0.0f64, |p, a| p.max(a.abs()));
        for (i, (got, want)) in values.iter().zip(&expected).enumerate() {
            assert!(
                (got - want).abs() <= back.resolution * peak,
                "{name}: sample {i}: {got} against {want}"
            );
        }
    }
}

#[test]
fn a_completed_run_reaches_every_output_whole() {
    let dir = tempfile::tempdir().expect("temp dir");
    let outcome = RunOutcome::Completed {
        summary: serde_json::json!({ "transmitted_rms_m_s2": 1.0 }),
    };
    for subject in subjects() {
        let (path, recorder) = run(subject.as_ref(), dir.path(), SAMPLES, &outcome);
        assert!(recorder.is_complete(), "{}: complete", subject.name());
        let back = subject.read(&path, recorder.as_ref());
        check_values(subject.as_ref(), &back, SAMPLES);
        if let Some(status) = &back.status {
            assert!(
                status == "completed" || status == "written",
                "{}: {status}",
                subject.name()
            );
        }
    }
}

#[test]
fn a_run_that_stops_early_is_kept_as_such_or_not_at_all() {
    let dir = tempfile::tempdir().expect("temp dir");
    let stopped = 137;
    let outcomes = [
        (
            "failed",
            RunOutcome::Failed {
                time_s: time_s(stopped - 1),
                message: "unstable at t = 0.002833 s: engine: |x| = 3 m".into(),
            },
        ),
        (
            "interrupted",
            RunOutcome::Interrupted {
                time_s: time_s(stopped - 1),
            },
        ),
    ];
    for (word, outcome) in &outcomes {
        let dir = dir.path().join(word);
        std::fs::create_dir(&dir).expect("a folder");
        for subject in subjects() {
            let (path, recorder) = run(subject.as_ref(), &dir, stopped, outcome);
            let name = subject.name();
            if subject.keeps_unfinished() {
                let back = subject.read(&path, recorder.as_ref());
                check_values(subject.as_ref(), &back, stopped);
                if let Some(status) = &back.status {
                    assert!(status == word || status == "written", "{name}: {status}");
                }
            } else {
                assert!(
                    !recorder.is_complete(),
                    "{name}: {word} run kept as complete"
                );
            }
        }
    }
}

#[test]
fn a_run_without_samples_gives_a_valid_empty_output() {
    let dir = tempfile::tempdir().expect("temp dir");
    let outcome = RunOutcome::Completed {
        summary: serde_json::json!({}),
    };
    for subject in subjects() {
        let (path, recorder) = run(subject.as_ref(), dir.path(), 0, &outcome);
        assert!(recorder.is_complete(), "{}: complete", subject.name());
        let back = subject.read(&path, recorder.as_ref());
        check_values(subject.as_ref(), &back, 0);
    }
}

/// A sample of the run's shape, at `t`.
fn stray_sample(t: f64, mounts: &[MountSample]) -> Sample<'_> {
    Sample {
        time_s: t,
        crank_angle_rad: 0.0,
        rpm: 0.0,
        engine: BodySample::default(),
        receiver: Some(BodySample::default()),
        mounts,
        rotor_forces_n: &[[0.0; 3]],
        node_displacements_m: &[],
    }
}

#[test]
fn calls_out_of_order_never_panic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let outcome = RunOutcome::Interrupted { time_s: 0.0 };
    let mounts = [MountSample::default(); 2];
    for subject in subjects() {
        // Each may refuse the call (an error) or ignore it; a panic fails the test here.
        eprintln!("{}", subject.name());
        let mut before = subject.create(&dir.path().join(format!("before.{}", subject.name())));
        let _ = before.record(&stray_sample(0.0, &mounts));
        let _ = before.finish(&outcome);

        let mut recorder = subject.create(&dir.path().join(format!("after.{}", subject.name())));
        recorder.start(&run_info()).expect("start");
        feed(recorder.as_mut(), 3);
        recorder.finish(&outcome).expect("finish");
        let _ = recorder.finish(&outcome);
        let _ = recorder.record(&stray_sample(1.0, &mounts));
    }
}
