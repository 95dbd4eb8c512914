//! The Rerun recorder, driven with synthetic samples into an `.rrd` file and read back with
//! the `rerun` crate's own RRD decoder: the framing (magic at the start, stream footer at the
//! end), the entities, the number of time-series rows per entity, and the behaviour after
//! `finish`.
//!
//! Set `MOUNTSIM_KEEP_RRD=/some/file.rrd` to keep the completed recording (for instance to
//! run `tests/python/check_rrd.py` on it).

#![cfg(feature = "rerun")]

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::TAU;
use std::path::Path;
use std::time::{Duration, Instant};

mod common;

use mountsim::record::geometry::{BodyGeometry, MountGeometry, RotorGeometry, SceneGeometry};
use mountsim::record::rerun::{RerunOptions, RerunRecorder, FLUSH_ROWS, POSE_DECIMATION};
use mountsim::record::{BodySample, MountSample, Recorder, RunInfo, RunOutcome, Sample};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::LogMsg;
use serde_json::json;

const MOUNTS: [&str; 2] = ["front_left", "rear"];
const ROTORS: [&str; 3] = ["crank", "piston-1", "piston-2"];
const RATE_HZ: f64 = 10_000.0;
const NODES_PER_MOUNT: usize = 4;
/// Not a multiple of `FLUSH_ROWS`, so that `finish` has a partial buffer to send.
const SAMPLES: usize = 3_003;
// Several full chunks too.
const _: () = assert!(SAMPLES > 2 * FLUSH_ROWS);

/// The magic bytes at the start of an RRD stream (`re_log_encoding::RRD_FOURCC`, 0.36).
const RRD_FOURCC: &[u8; 4] = b"RRF2";
/// The end of an RRD stream with its footer: `RRF2`, `FOOT`, one footer entry (u32 LE).
const RRD_STREAM_FOOTER_TAIL: &[u8; 12] = b"RRF2FOOT\x01\x00\x00\x00";

fn run_info() -> RunInfo {
    common::synthetic_run_info(&MOUNTS, &ROTORS, NODES_PER_MOUNT, RATE_HZ, SAMPLES, true)
}

/// A drawing of the synthetic run: two mounts of `NODES_PER_MOUNT` nodes, three rotors.
fn geometry() -> SceneGeometry {
    let body = |name: &str, z: f64| BodyGeometry {
        name: name.into(),
        half_sizes_m: [0.25, 0.2, 0.175],
        center_of_mass_m: [0.0, 0.0, 0.0],
        origin_m: [0.0, 0.0, z],
        points_m: MOUNTS
            .iter()
            .enumerate()
            .map(|(i, m)| (m.to_string(), [0.2 * i as f64, 0.0, -0.175]))
            .collect(),
    };
    SceneGeometry {
        engine: body("engine", 0.5),
        receiver: Some(body("receiver", 0.0)),
        mounts: MOUNTS
            .iter()
            .enumerate()
            .map(|(i, m)| MountGeometry {
                name: m.to_string(),
                engine_point_m: [0.2 * i as f64, 0.0, -0.175],
                receiver_point_m: [0.2 * i as f64, 0.0, 0.05],
                direction: [0.0, 0.0, -1.0],
                node_fractions: (0..NODES_PER_MOUNT)
                    .map(|n| n as f64 / (NODES_PER_MOUNT - 1) as f64)
                    .collect(),
                node_materials: vec!["aluminium".into(); NODES_PER_MOUNT],
                length_m: 0.175,
            })
            .collect(),
        rotors: ROTORS
            .iter()
            .map(|r| RotorGeometry {
                name: r.to_string(),
                point_m: [0.0, 0.0, 0.0],
            })
            .collect(),
        display_gain: 1000.0,
        force_n_per_m: 2000.0,
    }
}

fn body(t: f64, scale: f64) -> BodySample {
    let w = TAU * 25.0;
    let (s, c) = (w * t).sin_cos();
    BodySample {
        position_m: [scale * 1e-6 * s, 0.0, 0.3 * scale + scale * 2e-6 * c],
        orientation_xyzw: [0.0, 1e-4 * s, 0.0, (1.0 - 1e-8 * s * s).sqrt()],
        linear_velocity_m_s: [scale * 1e-6 * w * c, 0.0, -scale * 2e-6 * w * s],
        angular_velocity_rad_s: [0.0, 1e-4 * w * c, 0.0],
        linear_acceleration_m_s2: [-scale * 1e-6 * w * w * s, 0.0, -scale * 2e-6 * w * w * c],
        angular_acceleration_rad_s2: [0.0, -1e-4 * w * w * s, 0.0],
    }
}

/// Feeds `samples` synthetic samples to `recorder` (started already).
fn feed(recorder: &mut RerunRecorder, samples: usize) {
    for i in 0..samples {
        let t = i as f64 / RATE_HZ;
        let mounts: Vec<MountSample> = (0..MOUNTS.len())
            .map(|k| MountSample {
                transmitted_acceleration_m_s2: 3.7 * (TAU * 123.4 * t + k as f64).sin(),
                bottom_force_n: 1000.0,
                snubber_force_n: None,
            })
            .collect();
        let rotor_forces: Vec<[f64; 3]> = (0..ROTORS.len())
            .map(|r| {
                let (s, c) = (TAU * 50.0 * t + r as f64).sin_cos();
                [100.0 * c, 0.0, 100.0 * s]
            })
            .collect();
        let nodes: Vec<Vec<f64>> = (0..MOUNTS.len())
            .map(|k| {
                (0..NODES_PER_MOUNT)
                    .map(|n| {
                        -1e-4 * (n + 1) as f64 * (1.0 + 0.1 * (TAU * 200.0 * t + k as f64).sin())
                    })
                    .collect()
            })
            .collect();
        let sample = Sample {
            time_s: t,
            crank_angle_rad: (TAU * 50.0 * t) % TAU,
            rpm: 3000.0,
            engine: body(t, 1.0),
            receiver: Some(body(t, 0.1)),
            mounts: &mounts,
            rotor_forces_n: &rotor_forces,
            node_displacements_m: &nodes,
        };
        recorder.record(&sample).expect("record");
    }
}

/// What a decoded recording holds: per entity path, the number of rows of its chunks on the
/// `sim_time` timeline, and the set of entities with static data.
#[derive(Debug, Default)]
struct Decoded {
    sim_time_rows: BTreeMap<String, usize>,
    static_entities: BTreeSet<String>,
    all_entities: BTreeSet<String>,
    timelines: BTreeSet<String>,
    /// `(entity, component)` of the static chunks.
    static_components: BTreeSet<(String, String)>,
    /// `(entity, component)` of the temporal chunks.
    temporal_components: BTreeSet<(String, String)>,
    /// The entities of the blueprint store (`viewport`, `view/<id>`, `container/<id>`).
    blueprint_entities: BTreeSet<String>,
}

fn decode(path: &Path) -> Decoded {
    let file = std::fs::File::open(path).expect("open rrd");
    let messages = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("decoder");
    let mut decoded = Decoded::default();
    for message in messages {
        let LogMsg::ArrowMsg(store, arrow) = message.expect("message") else {
            continue;
        };
        let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).expect("chunk");
        let entity = chunk.entity_path().to_string();
        let entity = entity.trim_start_matches('/').to_owned();
        if store.kind() == rerun::StoreKind::Blueprint {
            decoded.blueprint_entities.insert(entity);
            continue;
        }
        decoded.all_entities.insert(entity.clone());
        let components = if chunk.is_static() {
            decoded.static_entities.insert(entity.clone());
            &mut decoded.static_components
        } else {
            &mut decoded.temporal_components
        };
        for component in chunk.components_identifiers() {
            components.insert((entity.clone(), component.to_string()));
        }
        for timeline in chunk.timelines().keys() {
            decoded.timelines.insert(timeline.to_string());
        }
        if chunk.timelines().keys().any(|t| t.as_str() == "sim_time") {
            *decoded.sim_time_rows.entry(entity).or_default() += chunk.num_rows();
        }
    }
    decoded
}

#[test]
fn completed_run_writes_a_complete_rrd_with_every_entity() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("run.rrd");
    let options = RerunOptions {
        display_gain: 1000.0,
        geometry: Some(geometry()),
    };
    let mut recorder = RerunRecorder::save(&path, options.clone()).expect("save");
    recorder.start(&run_info()).expect("start");
    feed(&mut recorder, SAMPLES);
    recorder
        .log_band_diagram(&[10.0, 20.0, 30.0], &[0.0, 0.5, 1.5])
        .expect("band diagram");
    recorder
        .finish(&RunOutcome::Completed {
            summary: json!({ "max_transmitted_m_s2": 3.7 }),
        })
        .expect("finish");

    // Later calls: finish is a no-op, the others fail cleanly.
    recorder
        .finish(&RunOutcome::Interrupted { time_s: 0.0 })
        .expect("second finish");
    assert!(recorder.log_band_diagram(&[1.0], &[1.0]).is_err());
    let mut late = RerunRecorder::save(&dir.path().join("unused.rrd"), options).expect("save");
    late.finish(&RunOutcome::Interrupted { time_s: 0.0 })
        .expect("finish unstarted");
    feed_after_finish_fails(&mut recorder);

    let bytes = std::fs::read(&path).expect("read rrd");
    assert!(bytes.len() > 1024, "only {} bytes", bytes.len());
    assert_eq!(&bytes[..4], RRD_FOURCC, "no RRD magic at the start");
    assert_eq!(
        &bytes[bytes.len() - RRD_STREAM_FOOTER_TAIL.len()..],
        RRD_STREAM_FOOTER_TAIL,
        "no stream footer at the end: the file sink was not closed"
    );

    if let Ok(keep) = std::env::var("MOUNTSIM_KEEP_RRD") {
        std::fs::copy(&path, &keep).expect("copy to MOUNTSIM_KEEP_RRD");
    }

    let decoded = decode(&path);
    for entity in [
        "world",
        "world/engine",
        "world/engine/box",
        "world/engine/center_of_mass",
        "world/engine/label",
        "world/engine/attachments",
        "world/engine/rotors/crank",
        "world/engine/rotors/piston-2",
        "world/receiver",
        "world/receiver/box",
        "world/receiver/label",
        "world/receiver/attachments",
        "world/mounts/front_left",
        "world/mounts/rear/nodes",
        "scene",
        "mountsim",
        "run",
        "crank/rpm",
        "crank/angle_deg",
        "mounts/front_left/bottom_force",
        "receiver/acceleration/z",
        "bands/alpha",
        "bands/frequency_hz",
    ] {
        assert!(
            decoded.all_entities.contains(entity),
            "no entity {entity:?} in {:?}",
            decoded.all_entities
        );
    }
    // The layout: a viewport with its views.
    assert!(
        decoded.blueprint_entities.contains("viewport"),
        "{:?}",
        decoded.blueprint_entities
    );
    assert_eq!(
        decoded
            .blueprint_entities
            .iter()
            .filter(|e| e.starts_with("view/") && !e.ends_with("ViewContents"))
            .count(),
        6,
        "{:?}",
        decoded.blueprint_entities
    );
    for entity in ["world", "world/engine/box", "scene", "mountsim", "run"] {
        assert!(
            decoded.static_entities.contains(entity),
            "{entity} not static"
        );
    }
    // Static data hides the temporal data of the same component at every time.
    let shadowed: Vec<_> = decoded
        .static_components
        .intersection(&decoded.temporal_components)
        .collect();
    assert!(shadowed.is_empty(), "static shadows temporal: {shadowed:?}");
    assert!(decoded.temporal_components.contains(&(
        "world/engine/rotors/crank".into(),
        "Arrows3D:vectors".into()
    )));
    assert!(decoded.timelines.contains("frequency_index"));
    assert!(
        !decoded.timelines.contains("log_time"),
        "wall-clock time was logged: {:?}",
        decoded.timelines
    );
    // Every sample is in every time series, the buffered tail included.
    let series = MOUNTS
        .iter()
        .flat_map(|m| {
            [
                format!("mounts/{m}/transmitted"),
                format!("mounts/{m}/bottom_force"),
            ]
        })
        .chain(["x", "y", "z"].map(|a| format!("engine/acceleration/{a}")))
        .chain(["x", "y", "z"].map(|a| format!("receiver/acceleration/{a}")))
        .chain(["crank/rpm".to_owned(), "crank/angle_deg".to_owned()]);
    for entity in series {
        assert_eq!(
            decoded.sim_time_rows.get(&entity).copied(),
            Some(SAMPLES),
            "{entity}: rows on sim_time"
        );
    }
    // The 3D view at the decimated rate.
    let views = SAMPLES.div_ceil(POSE_DECIMATION as usize);
    for entity in [
        "world/engine",
        "world/receiver",
        "world/mounts/front_left",
        "world/mounts/rear/nodes",
        "world/engine/rotors/crank",
    ] {
        assert_eq!(
            decoded.sim_time_rows.get(entity).copied(),
            Some(views),
            "{entity}: rows on sim_time"
        );
    }
}

fn feed_after_finish_fails(recorder: &mut RerunRecorder) {
    let mounts = [MountSample::default(); 2];
    let forces = [[0.0; 3]; 3];
    let sample = Sample {
        time_s: 1.0,
        crank_angle_rad: 0.0,
        rpm: 0.0,
        engine: BodySample::default(),
        receiver: Some(BodySample::default()),
        mounts: &mounts,
        rotor_forces_n: &forces,
        node_displacements_m: &[],
    };
    assert!(recorder.record(&sample).is_err());
}

#[test]
fn mismatched_sample_is_an_error_and_the_file_still_finishes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.rrd");
    let mut recorder = RerunRecorder::save(&path, RerunOptions::default()).expect("save");
    let mounts = [MountSample::default(); 1];
    let forces = [[0.0; 3]; 3];
    let sample = Sample {
        time_s: 0.0,
        crank_angle_rad: 0.0,
        rpm: 0.0,
        engine: BodySample::default(),
        receiver: Some(BodySample::default()),
        mounts: &mounts,
        rotor_forces_n: &forces,
        node_displacements_m: &[],
    };
    assert!(recorder.record(&sample).is_err(), "record before start");
    recorder.start(&run_info()).expect("start");
    let error = recorder.record(&sample).expect_err("one mount of two");
    assert!(error.to_string().contains("mount samples"), "{error}");
    recorder
        .finish(&RunOutcome::Failed {
            time_s: 0.0,
            message: "synthetic".into(),
        })
        .expect("finish");
    let bytes = std::fs::read(&path).expect("read rrd");
    assert!(bytes.ends_with(RRD_STREAM_FOOTER_TAIL));
    assert!(decode(&path).all_entities.contains("run"));
}

/// Not a check: prints the time the recorder adds per 10,000 samples (run with
/// `--ignored --nocapture`).
#[test]
#[ignore]
fn cost_per_10000_samples() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("cost.rrd");
    let mut recorder = RerunRecorder::save(&path, RerunOptions::default()).expect("save");
    recorder.start(&run_info()).expect("start");
    let n = 100_000;
    let started = Instant::now();
    feed(&mut recorder, n);
    let fed = started.elapsed();
    recorder
        .finish(&RunOutcome::Interrupted { time_s: 10.0 })
        .expect("finish");
    let total = started.elapsed();
    println!(
        "rerun recorder: {:.2} ms per 10,000 samples while recording, {:.2} ms including finish \
         (synthetic-sample construction included); {} bytes",
        fed.as_secs_f64() * 1e3 * 1e4 / n as f64,
        total.as_secs_f64() * 1e3 * 1e4 / n as f64,
        std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0)
    );
}

#[test]
fn connect_to_an_unreachable_viewer_fails_at_once_without_hanging() {
    let error = RerunRecorder::connect(
        Some("rerun+http://127.0.0.1:1/not-proxy"),
        RerunOptions::default(),
    )
    .expect_err("not a /proxy url");
    assert!(error.to_string().contains("<rerun "), "{error}");

    // Nothing listens on port 1: Rerun's client would retry for ever and block the logging
    // once its queue is full, so the recorder asks first and refuses within its timeout.
    let started = Instant::now();
    let error = RerunRecorder::connect(Some("127.0.0.1:1"), RerunOptions::default())
        .expect_err("nothing listens");
    assert!(
        error
            .to_string()
            .contains("no viewer is listening at 127.0.0.1:1"),
        "{error}"
    );
    let waited = started.elapsed();
    assert!(
        waited < mountsim::record::rerun::VIEWER_CONNECT_TIMEOUT + Duration::from_secs(1),
        "{waited:?}"
    );
}
