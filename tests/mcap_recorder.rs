//! The MCAP recorder, driven with synthetic samples of known analytic values and read back
//! with the `mcap` crate's readers: channels, schemas, message counts, times, values and
//! metadata, for completed, interrupted and failed runs.
//!
//! Set `MOUNTSIM_KEEP_MCAP=/some/file.mcap` to keep the completed recording (for instance to
//! run `tests/python/check_mcap.py` on it).

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

use mountsim::record::mcap::{McapOptions, McapRecorder};
use mountsim::record::{BodySample, ChainInfo, MountSample, Recorder, RunInfo, RunOutcome, Sample};
use serde_json::{json, Value};

mod common;

const MOUNTS: [&str; 2] = ["front", "rear"];
const ROTORS: [&str; 3] = ["crank", "piston-1", "piston-2"];
const RATE_HZ: f64 = 10_000.0;
const NODES_PER_MOUNT: usize = 4;
/// The run the recorder is told of: 0.1 s.
const SAMPLES: usize = 1000;

/// The suites' synthetic run ([`common::synthetic_run_info`]), its receiver a body or fixed,
/// with chains of this suite's own ([`chain`]): the metadata check reads them back.
fn run_info(receiver_is_body: bool) -> RunInfo {
    RunInfo {
        chains: MOUNTS.iter().map(|m| chain(m)).collect(),
        ..common::synthetic_run_info(
            &MOUNTS,
            &ROTORS,
            NODES_PER_MOUNT,
            RATE_HZ,
            SAMPLES,
            receiver_is_body,
        )
    }
}

/// A chain whose values a short decimal form would not give back (`0.2 / 3`), a rigid
/// element and a zero dashpot: the metadata must carry each number exactly.
fn chain(mount: &str) -> ChainInfo {
    ChainInfo {
        mount: mount.into(),
        element_counts: vec!["rigid".into(), "11".into()],
        node_masses_kg: vec![0.1, 0.2 / 3.0, 0.05],
        stiffness_n_m: vec![4.7437e4, 1.0e6],
        dashpots_n_s_m: vec![0.0, 12.5],
    }
}

fn time_s(i: usize) -> f64 {
    i as f64 / RATE_HZ
}

/// The transmitted acceleration of mount `k` at `t`: a 123.4 Hz sine, m/s^2.
fn transmitted(k: usize, t: f64) -> f64 {
    3.7 * (TAU * 123.4 * t + k as f64).sin()
}

fn bottom_force(k: usize, t: f64) -> f64 {
    1000.0 + 50.0 * (TAU * 61.7 * t + k as f64).cos()
}

fn body(t: f64, scale: f64) -> BodySample {
    let w = TAU * 25.0;
    let (s, c) = (w * t).sin_cos();
    BodySample {
        position_m: [scale * 1e-3 * s, 0.0, scale * 2e-3 * c],
        orientation_xyzw: [0.0, 0.01 * s, 0.0, (1.0 - 1e-4 * s * s).sqrt()],
        linear_velocity_m_s: [scale * 1e-3 * w * c, 0.0, -scale * 2e-3 * w * s],
        angular_velocity_rad_s: [0.0, 0.02 * w * c, 0.0],
        linear_acceleration_m_s2: [-scale * 1e-3 * w * w * s, 0.0, -scale * 2e-3 * w * w * c],
        angular_acceleration_rad_s2: [0.0, -0.02 * w * w * s, 0.0],
    }
}

fn rotor_force(r: usize, t: f64) -> [f64; 3] {
    let (s, c) = (TAU * 50.0 * t + r as f64).sin_cos();
    [100.0 * c, 0.0, 100.0 * s]
}

fn node_displacement(k: usize, n: usize, t: f64) -> f64 {
    -1e-4 * (n + 1) as f64 * (1.0 + 0.1 * (TAU * 200.0 * t + k as f64).sin())
}

/// Records `samples` samples through a fresh recorder on `path` and finishes with `outcome`.
fn record(path: &Path, options: McapOptions, receiver: bool, samples: usize, outcome: RunOutcome) {
    let mut recorder = McapRecorder::create(path, options).expect("create");
    recorder.start(&run_info(receiver)).expect("start");
    for i in 0..samples {
        let t = time_s(i);
        let mounts: Vec<MountSample> = (0..MOUNTS.len())
            .map(|k| MountSample {
                transmitted_acceleration_m_s2: transmitted(k, t),
                bottom_force_n: bottom_force(k, t),
                snubber_force_n: None,
            })
            .collect();
        let rotor_forces: Vec<[f64; 3]> = (0..ROTORS.len()).map(|r| rotor_force(r, t)).collect();
        let nodes: Vec<Vec<f64>> = (0..MOUNTS.len())
            .map(|k| {
                (0..NODES_PER_MOUNT)
                    .map(|n| node_displacement(k, n, t))
                    .collect()
            })
            .collect();
        let sample = Sample {
            time_s: t,
            crank_angle_rad: (TAU * 50.0 * t) % TAU,
            rpm: 3000.0,
            engine: body(t, 1.0),
            receiver: receiver.then(|| body(t, 0.1)),
            mounts: &mounts,
            rotor_forces_n: &rotor_forces,
            node_displacements_m: &nodes,
        };
        recorder.record(&sample).expect("record");
    }
    recorder.finish(&outcome).expect("finish");
}

fn summary_json() -> Value {
    json!({ "engine": { "max_displacement_m": 2e-3 }, "mounts": [1.5, 2.0 / 3.0] })
}

/// A recording read back whole.
struct Recording {
    summary: mcap::Summary,
    /// Per topic: (sequence, log_time, publish_time, raw JSON text) in file order.
    messages: BTreeMap<String, Vec<(u32, u64, u64, String)>>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl Recording {
    fn read(path: &Path) -> Self {
        let buf = std::fs::read(path).expect("read the recording");
        let summary = mcap::Summary::read(&buf)
            .expect("parse the summary")
            .expect("the file has a summary section");
        let mut messages: BTreeMap<String, Vec<_>> = BTreeMap::new();
        for message in mcap::MessageStream::new(&buf).expect("message stream") {
            let message = message.expect("a valid message");
            let text = String::from_utf8(message.data.to_vec()).expect("UTF-8 JSON");
            messages
                .entry(message.channel.topic.clone())
                .or_default()
                .push((
                    message.sequence,
                    message.log_time,
                    message.publish_time,
                    text,
                ));
        }
        let mut metadata = BTreeMap::new();
        for index in &summary.metadata_indexes {
            let record = mcap::read::metadata(&buf, index).expect("a metadata record");
            assert_eq!(record.name, index.name);
            let previous = metadata.insert(record.name.clone(), record.metadata);
            assert!(
                previous.is_none(),
                "metadata {:?} written twice",
                record.name
            );
        }
        Recording {
            summary,
            messages,
            metadata,
        }
    }

    fn topics(&self) -> Vec<String> {
        let mut topics: Vec<String> = self
            .summary
            .channels
            .values()
            .map(|c| c.topic.clone())
            .collect();
        topics.sort();
        topics
    }

    fn meta(&self, name: &str) -> &BTreeMap<String, String> {
        self.metadata.get(name).unwrap_or_else(|| {
            panic!(
                "no metadata record {name:?}; have {:?}",
                self.metadata.keys()
            )
        })
    }

    /// Checks the channels and schemas, and that every channel has `samples` messages
    /// numbered from 0 at round(t * 1e9) ns with `time_s` = t.
    fn check_channels(&self, expected_topics: &[String], samples: usize) {
        let mut expected = expected_topics.to_vec();
        expected.sort();
        assert_eq!(self.topics(), expected);
        for channel in self.summary.channels.values() {
            assert_eq!(channel.message_encoding, "json", "{}", channel.topic);
            let schema = channel.schema.as_ref().expect("every channel has a schema");
            assert_eq!(schema.encoding, "jsonschema", "{}", channel.topic);
            let schema: Value = serde_json::from_slice(&schema.data).expect("schema is JSON");
            assert_eq!(schema["type"], "object", "{}", channel.topic);
            assert!(schema["$schema"].is_string(), "{}", channel.topic);
            for (name, property) in schema["properties"].as_object().expect("properties") {
                let description = property["description"].as_str().unwrap_or_default();
                assert!(
                    !description.is_empty(),
                    "{}: {name} has no description",
                    channel.topic
                );
            }
        }

        let stats = self.summary.stats.as_ref().expect("statistics");
        assert_eq!(stats.message_count, (samples * expected.len()) as u64);
        assert_eq!(stats.channel_count as usize, expected.len());
        assert!(stats.chunk_count >= 1);
        assert_eq!(stats.message_start_time, 0);
        assert_eq!(stats.message_end_time, ns(time_s(samples - 1)));
        for (id, count) in &stats.channel_message_counts {
            assert_eq!(
                *count, samples as u64,
                "{}",
                self.summary.channels[id].topic
            );
        }

        for topic in &expected {
            let messages = &self.messages[topic];
            assert_eq!(messages.len(), samples, "{topic}");
            for (i, (sequence, log_time, publish_time, text)) in messages.iter().enumerate() {
                assert_eq!(*sequence as usize, i, "{topic}");
                assert_eq!(*log_time, ns(time_s(i)), "{topic} message {i}");
                assert_eq!(publish_time, log_time, "{topic} message {i}");
                let value: Value = serde_json::from_str(text).expect("message is JSON");
                assert!(value.is_object(), "{topic}");
                assert_eq!(
                    exact_number(text, "time_s"),
                    time_s(i),
                    "{topic} message {i}"
                );
            }
        }
    }

    fn check_run_metadata(&self) {
        let scene = self.meta("scene");
        let info = run_info(true);
        assert_eq!(scene["path"], info.scene_path);
        assert_eq!(scene["text"], info.scene_text);
        assert_eq!(self.meta("mountsim")["version"], info.version);
        for mount in MOUNTS {
            let record = self.meta(&format!("chain/{mount}"));
            let expected = chain(mount);
            let parse = |key: &str| -> Value {
                serde_json::from_str(&record[key]).expect("chain metadata is JSON")
            };
            assert_eq!(parse("element_counts"), json!(expected.element_counts));
            for (key, values) in [
                ("node_masses_kg", &expected.node_masses_kg),
                ("stiffness_n_m", &expected.stiffness_n_m),
                ("dashpots_n_s_m", &expected.dashpots_n_s_m),
            ] {
                let parsed: Vec<f64> = parse(key)
                    .as_array()
                    .expect("an array")
                    .iter()
                    .map(|v| v.as_f64().expect("a number"))
                    .collect();
                assert_eq!(&parsed, values, "chain/{mount} {key}");
            }
        }
    }
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// The number after `"key":` in `text`, parsed with std's correctly rounded `f64::from_str`.
///
/// Why not `serde_json::from_str`: without serde_json's `float_roundtrip` feature (the
/// project does not enable it) its parser may land one ulp off on 17-digit numbers. The
/// writer's text is the shortest round-trip decimal, so a correct parser (std's, Python's,
/// JavaScript's) gives back exactly the f64 written, and that is what this checks.
fn exact_number(text: &str, key: &str) -> f64 {
    let pattern = format!("\"{key}\":");
    let start = text
        .find(&pattern)
        .unwrap_or_else(|| panic!("no {key} in {text}"))
        + pattern.len();
    let rest = &text[start..];
    let end = rest.find([',', '}', ']']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("{key}: {e} in {text}"))
}

/// The number array after `"key":` in `text`, parsed as [`exact_number`] does.
fn exact_array(text: &str, key: &str) -> Vec<f64> {
    exact_arrays(text, key).swap_remove(0)
}

/// Every number array after a `"key":` in `text`, in order, parsed as [`exact_number`] does.
fn exact_arrays(text: &str, key: &str) -> Vec<Vec<f64>> {
    let pattern = format!("\"{key}\":[");
    let arrays: Vec<Vec<f64>> = text
        .match_indices(&pattern)
        .map(|(start, _)| {
            let rest = &text[start + pattern.len()..];
            let end = rest
                .find(']')
                .unwrap_or_else(|| panic!("{key}: unterminated in {text}"));
            rest[..end]
                .split(',')
                .map(|n| n.parse().unwrap_or_else(|e| panic!("{key}: {e} in {text}")))
                .collect()
        })
        .collect();
    assert!(!arrays.is_empty(), "no {key} in {text}");
    arrays
}

fn all_topics(receiver: bool, nodes: bool) -> Vec<String> {
    let mut topics = vec!["/engine/state".to_string(), "/rotors".to_string()];
    if receiver {
        topics.push("/receiver/state".into());
    }
    for mount in MOUNTS {
        topics.push(format!("/mounts/{mount}/transmitted"));
        if nodes {
            topics.push(format!("/mounts/{mount}/nodes"));
        }
    }
    topics
}

#[test]
fn completed_run_reads_back_whole_and_exact() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("run.mcap");
    let samples = 1000;
    let outcome = RunOutcome::Completed {
        summary: summary_json(),
    };
    record(&path, McapOptions::default(), true, samples, outcome);
    if let Some(keep) = std::env::var_os("MOUNTSIM_KEEP_MCAP") {
        std::fs::copy(&path, &keep).expect("copy to MOUNTSIM_KEEP_MCAP");
    }

    let recording = Recording::read(&path);
    recording.check_channels(&all_topics(true, false), samples);
    recording.check_run_metadata();
    assert_eq!(recording.meta("run")["status"], "completed");
    let summary: Value = serde_json::from_str(&recording.meta("summary")["json"]).expect("JSON");
    assert_eq!(summary, summary_json());

    // The values read back are exactly the f64 values written.
    for (k, mount) in MOUNTS.iter().enumerate() {
        let messages = &recording.messages[&format!("/mounts/{mount}/transmitted")];
        for (i, (_, _, _, text)) in messages.iter().enumerate() {
            let t = time_s(i);
            let a = exact_number(text, "transmitted_acceleration_m_s2");
            assert_eq!(
                a.to_bits(),
                transmitted(k, t).to_bits(),
                "{mount} message {i}"
            );
            assert_eq!(exact_number(text, "bottom_force_n"), bottom_force(k, t));
            // serde_json's own (best-effort) parse is at most one ulp away.
            let value: Value = serde_json::from_str(text).expect("JSON");
            let parsed = value["transmitted_acceleration_m_s2"]
                .as_f64()
                .expect("number");
            assert!(
                parsed.to_bits().abs_diff(a.to_bits()) <= 1,
                "{parsed} vs {a}"
            );
        }
    }
    for (topic, scale) in [("/engine/state", 1.0), ("/receiver/state", 0.1)] {
        for (i, (_, _, _, text)) in recording.messages[topic].iter().enumerate() {
            let expected = body(time_s(i), scale);
            for (key, values) in [
                ("position_m", &expected.position_m[..]),
                ("orientation_xyzw", &expected.orientation_xyzw[..]),
                ("linear_velocity_m_s", &expected.linear_velocity_m_s[..]),
                (
                    "angular_velocity_rad_s",
                    &expected.angular_velocity_rad_s[..],
                ),
                (
                    "linear_acceleration_m_s2",
                    &expected.linear_acceleration_m_s2[..],
                ),
                (
                    "angular_acceleration_rad_s2",
                    &expected.angular_acceleration_rad_s2[..],
                ),
            ] {
                assert_eq!(exact_array(text, key), values, "{topic} message {i} {key}");
            }
        }
    }
    for (i, (_, _, _, text)) in recording.messages["/rotors"].iter().enumerate() {
        let t = time_s(i);
        assert_eq!(
            exact_number(text, "crank_angle_rad"),
            (TAU * 50.0 * t) % TAU
        );
        assert_eq!(exact_number(text, "rpm"), 3000.0);
        let value: Value = serde_json::from_str(text).expect("JSON");
        let names: Vec<&str> = value["forces"]
            .as_array()
            .expect("forces")
            .iter()
            .map(|f| f["name"].as_str().expect("name"))
            .collect();
        assert_eq!(names, ROTORS, "message {i}");
        let expected: Vec<Vec<f64>> = (0..ROTORS.len())
            .map(|r| rotor_force(r, t).to_vec())
            .collect();
        assert_eq!(exact_arrays(text, "force_n"), expected, "message {i}");
    }
}

#[test]
fn interrupted_run_is_still_a_valid_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("interrupted.mcap");
    let samples = 100;
    let stopped_at = time_s(samples - 1);
    let outcome = RunOutcome::Interrupted { time_s: stopped_at };
    record(&path, McapOptions::default(), true, samples, outcome);

    let recording = Recording::read(&path);
    recording.check_channels(&all_topics(true, false), samples);
    recording.check_run_metadata();
    let run = recording.meta("run");
    assert_eq!(run["status"], "interrupted");
    assert_eq!(run["time_s"].parse::<f64>().expect("a number"), stopped_at);
    assert!(!recording.metadata.contains_key("summary"));
}

#[test]
fn failed_run_records_its_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("failed.mcap");
    let outcome = RunOutcome::Failed {
        time_s: time_s(9),
        message: "unstable at t = 0.000900 s: engine: |x| = 3 m".into(),
    };
    // A fixed receiver: no /receiver/state.
    record(&path, McapOptions::default(), false, 10, outcome);

    let recording = Recording::read(&path);
    recording.check_channels(&all_topics(false, false), 10);
    let run = recording.meta("run");
    assert_eq!(run["status"], "failed");
    assert_eq!(
        run["message"],
        "unstable at t = 0.000900 s: engine: |x| = 3 m"
    );
    assert_eq!(run["time_s"].parse::<f64>().expect("a number"), time_s(9));
}

#[test]
fn node_channels_only_with_the_option() {
    let dir = tempfile::tempdir().expect("tempdir");
    let samples = 50;

    let without = dir.path().join("without.mcap");
    let done = || RunOutcome::Completed { summary: json!({}) };
    record(&without, McapOptions::default(), true, samples, done());
    let recording = Recording::read(&without);
    recording.check_channels(&all_topics(true, false), samples);
    assert!(!recording.topics().iter().any(|t| t.ends_with("/nodes")));

    let with = dir.path().join("with.mcap");
    let options = McapOptions {
        node_displacements: true,
    };
    record(&with, options, true, samples, done());
    let recording = Recording::read(&with);
    recording.check_channels(&all_topics(true, true), samples);
    for (k, mount) in MOUNTS.iter().enumerate() {
        let messages = &recording.messages[&format!("/mounts/{mount}/nodes")];
        for (i, (_, _, _, text)) in messages.iter().enumerate() {
            let expected: Vec<f64> = (0..NODES_PER_MOUNT)
                .map(|n| node_displacement(k, n, time_s(i)))
                .collect();
            assert_eq!(
                exact_array(text, "displacements_m"),
                expected,
                "{mount} message {i}"
            );
        }
    }
}

#[test]
fn misuse_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("misuse.mcap");
    let mut recorder = McapRecorder::create(&path, McapOptions::default()).expect("create");
    let mounts = [MountSample::default(); 2];
    let forces = [[0.0; 3]; 3];
    let sample = Sample {
        time_s: 0.0,
        crank_angle_rad: 0.0,
        rpm: 0.0,
        engine: BodySample::default(),
        receiver: None,
        mounts: &mounts,
        rotor_forces_n: &forces,
        node_displacements_m: &[],
    };
    assert!(recorder.record(&sample).is_err(), "record before start");
    recorder.start(&run_info(false)).expect("start");
    assert!(recorder.start(&run_info(false)).is_err(), "start twice");
    let short = Sample {
        mounts: &mounts[..1],
        ..sample
    };
    let error = recorder
        .record(&short)
        .expect_err("one mount instead of two");
    assert!(error.to_string().contains("misuse.mcap"), "{error}");
    recorder.record(&sample).expect("a good sample");
    recorder
        .finish(&RunOutcome::Interrupted { time_s: 0.0 })
        .expect("finish");
    assert!(recorder.record(&sample).is_err(), "record after finish");
    recorder
        .finish(&RunOutcome::Interrupted { time_s: 0.0 })
        .expect("finish twice is a no-op");
    drop(recorder);

    let recording = Recording::read(&path);
    recording.check_channels(&all_topics(false, false), 1);
    assert_eq!(recording.meta("run")["status"], "interrupted");
}

#[test]
fn create_names_the_file_it_cannot_write() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("no-such-dir").join("run.mcap");
    let error = McapRecorder::create(&path, McapOptions::default()).expect_err("no directory");
    assert!(matches!(error, mountsim::Error::Write { .. }), "{error:?}");
    assert!(error.to_string().contains("no-such-dir"), "{error}");
}
