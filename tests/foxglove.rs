//! The MCAP recorder's Foxglove 3D channels (`/tf`, `/scene`): driven with synthetic samples
//! of known values against a hand-made geometry, the displayed poses, the mounts' end points
//! and the force arrows are checked against their definitions; a real run of the standard
//! scene through the library, with geometry, is kept at target/test-recordings/foxglove.mcap
//! (and with node displacements at foxglove-nodes.mcap) for tests/python/check_foxglove.py,
//! which validates them against the official `@foxglove/schemas` JSON Schemas.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

use mountsim::record::geometry::{BodyGeometry, MountGeometry, RotorGeometry, SceneGeometry};
use mountsim::record::mcap::{McapOptions, McapRecorder, SCENE_DECIMATION};
use mountsim::record::{BodySample, MountSample, Recorder, RunInfo, RunOutcome, Sample};
use mountsim::sim::{self, RunOptions};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;

mod common;

const MOUNTS: [&str; 2] = ["front", "rear"];
const ROTORS: [&str; 2] = ["crank", "piston"];
const RATE_HZ: f64 = 10_000.0;
const NODES_PER_MOUNT: usize = 4;
/// The run the recorder is told of: 0.1 s.
const SAMPLES: usize = 1000;
const GAIN: f64 = 500.0;
const FORCE_N_PER_M: f64 = 2000.0;
const ENGINE_ORIGIN_M: [f64; 3] = [0.0, 0.0, 0.4];
const RECEIVER_ORIGIN_M: [f64; 3] = [0.0, 0.0, 0.05];

/// The suites' synthetic run ([`common::synthetic_run_info`]), its receiver a body or fixed.
fn run_info(receiver_is_body: bool) -> RunInfo {
    common::synthetic_run_info(
        &MOUNTS,
        &ROTORS,
        NODES_PER_MOUNT,
        RATE_HZ,
        SAMPLES,
        receiver_is_body,
    )
}

fn engine_point(k: usize) -> [f64; 3] {
    [if k == 0 { 0.2 } else { -0.2 }, 0.15, -0.175]
}

fn receiver_point(k: usize) -> [f64; 3] {
    [if k == 0 { 0.2 } else { -0.2 }, 0.15, 0.1]
}

fn geometry(receiver_is_body: bool) -> SceneGeometry {
    let points = |f: fn(usize) -> [f64; 3]| -> Vec<(String, [f64; 3])> {
        MOUNTS
            .iter()
            .enumerate()
            .map(|(k, m)| (m.to_string(), f(k)))
            .collect()
    };
    SceneGeometry {
        engine: BodyGeometry {
            name: "engine".into(),
            half_sizes_m: [0.25, 0.2, 0.175],
            center_of_mass_m: [0.01, 0.0, 0.02],
            origin_m: ENGINE_ORIGIN_M,
            points_m: points(engine_point),
        },
        receiver: receiver_is_body.then(|| BodyGeometry {
            name: "receiver".into(),
            half_sizes_m: [0.4, 0.3, 0.05],
            center_of_mass_m: [0.0, 0.0, 0.0],
            origin_m: RECEIVER_ORIGIN_M,
            points_m: points(receiver_point),
        }),
        mounts: MOUNTS
            .iter()
            .map(|m| MountGeometry {
                name: m.to_string(),
                engine_point_m: [0.0; 3],
                receiver_point_m: [0.0; 3],
                direction: [0.0, 0.0, -1.0],
                node_fractions: vec![0.1, 0.4, 0.7, 1.0],
                node_materials: vec![
                    "aluminium".into(),
                    "rubber".into(),
                    "rubber".into(),
                    "rubber".into(),
                ],
                length_m: 0.125,
            })
            .enumerate()
            .map(|(k, mut m)| {
                m.engine_point_m = engine_point(k);
                m.receiver_point_m = receiver_point(k);
                m
            })
            .collect(),
        rotors: ROTORS
            .iter()
            .enumerate()
            .map(|(r, name)| RotorGeometry {
                name: name.to_string(),
                point_m: [0.05 * r as f64, 0.0, 0.1],
            })
            .collect(),
        display_gain: GAIN,
        force_n_per_m: FORCE_N_PER_M,
    }
}

fn time_s(i: usize) -> f64 {
    i as f64 / RATE_HZ
}

/// A body moving by millimetres about `offset_m`, rotating about y by up to `tilt_rad`.
fn body(t: f64, offset_m: [f64; 3], tilt_rad: f64) -> BodySample {
    let (s, c) = (TAU * 25.0 * t).sin_cos();
    let half = 0.5 * tilt_rad * s;
    BodySample {
        position_m: [offset_m[0] + 1e-3 * s, offset_m[1], offset_m[2] + 2e-3 * c],
        orientation_xyzw: [0.0, half.sin(), 0.0, half.cos()],
        ..BodySample::default()
    }
}

fn engine(t: f64) -> BodySample {
    body(t, ENGINE_ORIGIN_M, 0.3)
}

fn receiver(t: f64) -> BodySample {
    body(t, RECEIVER_ORIGIN_M, 0.1)
}

/// Rotor forces turning through every direction of the x-z plane.
fn rotor_force(r: usize, t: f64) -> [f64; 3] {
    let (s, c) = (TAU * 50.0 * t + r as f64).sin_cos();
    [1500.0 * c, 300.0 * s * c, 800.0 * s]
}

fn node_displacement(k: usize, n: usize, t: f64) -> f64 {
    -1e-4 * (n + 1) as f64 * (1.0 + 0.1 * (TAU * 200.0 * t + k as f64).sin())
}

/// Records `samples` synthetic samples with (or without) geometry and finishes.
fn record(
    path: &Path,
    geometry: Option<SceneGeometry>,
    receiver_is_body: bool,
    nodes: bool,
    samples: usize,
) {
    let mut recorder = McapRecorder::create(
        path,
        McapOptions {
            node_displacements: nodes,
        },
    )
    .expect("create");
    if let Some(g) = geometry {
        recorder = recorder.with_geometry(g);
    }
    recorder.start(&run_info(receiver_is_body)).expect("start");
    for i in 0..samples {
        let t = time_s(i);
        let mounts = [MountSample::default(); MOUNTS.len()];
        let forces: Vec<[f64; 3]> = (0..ROTORS.len()).map(|r| rotor_force(r, t)).collect();
        let displacements: Vec<Vec<f64>> = if nodes {
            (0..MOUNTS.len())
                .map(|k| {
                    (0..NODES_PER_MOUNT)
                        .map(|n| node_displacement(k, n, t))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        let sample = Sample {
            time_s: t,
            crank_angle_rad: 0.0,
            rpm: 3000.0,
            engine: engine(t),
            receiver: receiver_is_body.then(|| receiver(t)),
            mounts: &mounts,
            rotor_forces_n: &forces,
            node_displacements_m: &displacements,
        };
        recorder.record(&sample).expect("record");
    }
    recorder
        .finish(&RunOutcome::Completed {
            summary: Value::Null,
        })
        .expect("finish");
    assert!(recorder.is_complete());
}

/// Per topic: (log time, message) in file order; and the schema name of each topic.
struct Recording {
    messages: BTreeMap<String, Vec<(u64, Value)>>,
    schemas: BTreeMap<String, (String, Value)>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl Recording {
    fn read(path: &Path) -> Self {
        let buf = std::fs::read(path).expect("read");
        let summary = mcap::Summary::read(&buf)
            .expect("summary")
            .expect("a summary");
        let mut messages: BTreeMap<String, Vec<(u64, Value)>> = BTreeMap::new();
        let mut schemas = BTreeMap::new();
        for message in mcap::MessageStream::new(&buf).expect("stream") {
            let message = message.expect("message");
            let schema = message.channel.schema.as_ref().expect("a schema");
            schemas.insert(
                message.channel.topic.clone(),
                (
                    schema.name.clone(),
                    serde_json::from_slice(&schema.data).expect("JSON schema"),
                ),
            );
            messages
                .entry(message.channel.topic.clone())
                .or_default()
                .push((
                    message.log_time,
                    serde_json::from_slice(&message.data).expect("JSON message"),
                ));
        }
        let metadata = summary
            .metadata_indexes
            .iter()
            .map(|i| {
                let record = mcap::read::metadata(&buf, i).expect("metadata");
                (record.name, record.metadata)
            })
            .collect();
        Recording {
            messages,
            schemas,
            metadata,
        }
    }

    fn topics(&self) -> Vec<&str> {
        self.messages.keys().map(String::as_str).collect()
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn xyz(v: &Value) -> [f64; 3] {
    [f(&v["x"]), f(&v["y"]), f(&v["z"])]
}

fn rotation(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]))
}

/// The displayed pose's map of a body point to the world: `o + g (p - p0) + R x`.
fn moved(origin_m: [f64; 3], b: &BodySample, b0: &BodySample, local_m: [f64; 3]) -> [f64; 3] {
    let r = rotation(b.orientation_xyzw).transform_vector(&Vector3::from(local_m));
    std::array::from_fn(|i| origin_m[i] + GAIN * (b.position_m[i] - b0.position_m[i]) + r[i])
}

fn assert_close(got: [f64; 3], expected: [f64; 3], what: &str) {
    for i in 0..3 {
        assert!(
            (got[i] - expected[i]).abs() <= 1e-12,
            "{what}: {got:?}, expected {expected:?}"
        );
    }
}

fn entity<'a>(update: &'a Value, id: &str) -> &'a Value {
    update["entities"]
        .as_array()
        .expect("entities")
        .iter()
        .find(|e| e["id"] == id)
        .unwrap_or_else(|| panic!("no entity {id}"))
}

#[test]
fn without_geometry_nothing_is_added() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("plain.mcap");
    record(&path, None, true, false, 50);
    let recording = Recording::read(&path);
    assert!(!recording
        .topics()
        .iter()
        .any(|t| *t == "/tf" || *t == "/scene"));
    assert!(!recording.metadata.contains_key("geometry"));
}

#[test]
fn frame_transforms_are_the_displayed_poses_exactly() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("tf.mcap");
    let samples = 95;
    record(&path, Some(geometry(true)), true, false, samples);
    let recording = Recording::read(&path);
    let (name, schema) = &recording.schemas["/tf"];
    assert_eq!(name, "foxglove.FrameTransforms");
    assert_eq!(schema["required"], serde_json::json!(["transforms"]));
    assert_eq!(recording.schemas["/scene"].0, "foxglove.SceneUpdate");

    let tf = &recording.messages["/tf"];
    // Every SCENE_DECIMATION-th sample from the first: 0, 10, ..., 90.
    let decimation = SCENE_DECIMATION as usize;
    assert_eq!(tf.len(), samples.div_ceil(decimation));
    assert_eq!(recording.messages["/scene"].len(), tf.len());
    // The other channels keep every sample.
    assert_eq!(recording.messages["/engine/state"].len(), samples);

    let (e0, r0) = (engine(0.0), receiver(0.0));
    for (j, (log_time, message)) in tf.iter().enumerate() {
        let t = time_s(j * decimation);
        assert_eq!(*log_time, (t * 1e9).round() as u64);
        let transforms = message["transforms"].as_array().expect("transforms");
        assert_eq!(transforms.len(), 2);
        for (transform, child, origin, b, b0) in [
            (&transforms[0], "engine", ENGINE_ORIGIN_M, engine(t), e0),
            (
                &transforms[1],
                "receiver",
                RECEIVER_ORIGIN_M,
                receiver(t),
                r0,
            ),
        ] {
            assert_eq!(transform["parent_frame_id"], "world");
            assert_eq!(transform["child_frame_id"], child);
            let stamp = &transform["timestamp"];
            assert_eq!(
                stamp["sec"].as_u64().expect("sec") * 1_000_000_000
                    + stamp["nsec"].as_u64().expect("nsec"),
                *log_time,
                "the timestamp is the log time"
            );
            let expected: [f64; 3] =
                std::array::from_fn(|i| origin[i] + GAIN * (b.position_m[i] - b0.position_m[i]));
            assert_eq!(xyz(&transform["translation"]), expected, "{child} at {t} s");
            let q = &transform["rotation"];
            assert_eq!(
                [f(&q["x"]), f(&q["y"]), f(&q["z"]), f(&q["w"])],
                b.orientation_xyzw,
                "{child} rotation at {t} s"
            );
        }
    }
    let geometry: Value =
        serde_json::from_str(&recording.metadata["geometry"]["json"]).expect("geometry JSON");
    assert_eq!(f(&geometry["display_gain"]), GAIN);
    assert_eq!(f(&geometry["force_n_per_m"]), FORCE_N_PER_M);
}

#[test]
fn bodies_are_boxes_about_their_centre_of_mass_in_their_frames() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bodies.mcap");
    record(&path, Some(geometry(true)), true, false, 11);
    let recording = Recording::read(&path);
    let g = geometry(true);
    for (log_time, update) in &recording.messages["/scene"] {
        assert_eq!(update["deletions"], serde_json::json!([]));
        for body in [&g.engine, g.receiver.as_ref().expect("receiver")] {
            let e = entity(update, &body.name);
            assert_eq!(e["frame_id"], body.name.as_str());
            assert_eq!(e["frame_locked"], true);
            let stamp = &e["timestamp"];
            assert_eq!(
                stamp["sec"].as_u64().expect("sec") * 1_000_000_000
                    + stamp["nsec"].as_u64().expect("nsec"),
                *log_time
            );
            let cubes = e["cubes"].as_array().expect("cubes");
            assert_eq!(cubes.len(), 1);
            assert_eq!(xyz(&cubes[0]["pose"]["position"]), body.center_of_mass_m);
            assert_eq!(
                xyz(&cubes[0]["size"]),
                body.half_sizes_m.map(|h| 2.0 * h),
                "{}",
                body.name
            );
            // The centre of mass, then the attachment points.
            let spheres = e["spheres"].as_array().expect("spheres");
            assert_eq!(spheres.len(), 1 + MOUNTS.len());
            for (sphere, (_, point)) in spheres[1..].iter().zip(&body.points_m) {
                assert_eq!(xyz(&sphere["pose"]["position"]), *point);
            }
            let label = e["texts"][0]["text"].as_str().expect("label");
            assert!(label.contains("x500"), "{label}");
            assert!(label.contains("2000 N/m"), "{label}");
        }
    }
}

#[test]
fn mount_lines_join_the_moved_attachment_points() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("mounts.mcap");
    let samples = 41;
    record(&path, Some(geometry(true)), true, false, samples);
    let recording = Recording::read(&path);
    let (e0, r0) = (engine(0.0), receiver(0.0));
    for (j, (_, update)) in recording.messages["/scene"].iter().enumerate() {
        let t = time_s(j * SCENE_DECIMATION as usize);
        for (k, mount) in MOUNTS.iter().enumerate() {
            let e = entity(update, &format!("mount/{mount}"));
            assert_eq!(e["frame_id"], "world");
            let lines = e["lines"].as_array().expect("lines");
            assert_eq!(lines.len(), 1);
            assert_eq!(lines[0]["type"], 0, "a line strip");
            let points = lines[0]["points"].as_array().expect("points");
            assert_eq!(points.len(), 2, "no nodes: the two ends");
            let top = moved(ENGINE_ORIGIN_M, &engine(t), &e0, engine_point(k));
            let bottom = moved(RECEIVER_ORIGIN_M, &receiver(t), &r0, receiver_point(k));
            assert_close(xyz(&points[0]), top, &format!("{mount} top at {t} s"));
            assert_close(xyz(&points[1]), bottom, &format!("{mount} bottom at {t} s"));
        }
    }
}

#[test]
fn a_fixed_receiver_holds_the_bottom_ends_in_the_world() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("fixed.mcap");
    record(&path, Some(geometry(false)), false, false, 21);
    let recording = Recording::read(&path);
    let e0 = engine(0.0);
    for (j, (_, message)) in recording.messages["/tf"].iter().enumerate() {
        assert_eq!(
            message["transforms"].as_array().expect("transforms").len(),
            1
        );
        let update = &recording.messages["/scene"][j].1;
        let t = time_s(j * SCENE_DECIMATION as usize);
        let ground = entity(update, "ground");
        assert_eq!(ground["spheres"].as_array().expect("spheres").len(), 2);
        for (k, mount) in MOUNTS.iter().enumerate() {
            let points = &entity(update, &format!("mount/{mount}"))["lines"][0]["points"];
            let top = moved(ENGINE_ORIGIN_M, &engine(t), &e0, engine_point(k));
            assert_close(xyz(&points[0]), top, mount);
            assert_eq!(xyz(&points[1]), receiver_point(k), "{mount}");
        }
    }
}

#[test]
fn mount_lines_pass_through_the_chain_nodes_coloured_by_material() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("nodes.mcap");
    record(&path, Some(geometry(true)), true, true, 31);
    let recording = Recording::read(&path);
    let g = geometry(true);
    let (e0, r0) = (engine(0.0), receiver(0.0));
    for (j, (_, update)) in recording.messages["/scene"].iter().enumerate() {
        let t = time_s(j * SCENE_DECIMATION as usize);
        for (k, mount) in g.mounts.iter().enumerate() {
            let line = &entity(update, &format!("mount/{}", mount.name))["lines"][0];
            let points = line["points"].as_array().expect("points");
            let colors = line["colors"].as_array().expect("colors");
            assert_eq!(points.len(), NODES_PER_MOUNT + 2, "the ends and the nodes");
            assert_eq!(colors.len(), points.len(), "one colour per point");
            let top = moved(ENGINE_ORIGIN_M, &engine(t), &e0, engine_point(k));
            let bottom = moved(RECEIVER_ORIGIN_M, &receiver(t), &r0, receiver_point(k));
            assert_close(xyz(&points[0]), top, "top");
            assert_close(xyz(&points[NODES_PER_MOUNT + 1]), bottom, "bottom");
            // Each node on the line between the ends, plus g times its own deformation
            // (its displacement since the first sample less the ends' interpolated).
            let u = |n: usize, t: f64| node_displacement(k, n, t);
            let du = |n: usize| u(n, t) - u(n, 0.0);
            let last = NODES_PER_MOUNT - 1;
            for (n, &s) in mount.node_fractions.iter().enumerate() {
                let own = du(n) - ((1.0 - s) * du(0) + s * du(last));
                let expected: [f64; 3] = std::array::from_fn(|i| {
                    top[i] + s * (bottom[i] - top[i]) + GAIN * own * mount.direction[i]
                });
                assert_close(xyz(&points[n + 1]), expected, &format!("node {n}"));
            }
            // Aluminium and rubber differ; the rubber nodes share one colour.
            assert_ne!(colors[1], colors[2]);
            assert_eq!(colors[2], colors[3]);
            assert_eq!(colors[3], colors[4]);
        }
    }
}

#[test]
fn force_arrows_are_as_long_as_the_force_over_the_scale_and_along_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("arrows.mcap");
    record(&path, Some(geometry(true)), true, false, 201);
    let recording = Recording::read(&path);
    let g = geometry(true);
    for (j, (_, update)) in recording.messages["/scene"].iter().enumerate() {
        let t = time_s(j * SCENE_DECIMATION as usize);
        let e = entity(update, "rotor_forces");
        assert_eq!(e["frame_id"], "engine");
        let arrows = e["arrows"].as_array().expect("arrows");
        assert_eq!(arrows.len(), ROTORS.len());
        // The forces are in the world; the arrows in the engine frame.
        let engine_rotation = rotation(engine(t).orientation_xyzw);
        for ((arrow, rotor), r) in arrows.iter().zip(&g.rotors).zip(0..) {
            let force_n = Vector3::from(rotor_force(r, t));
            let length_m = f(&arrow["shaft_length"]) + f(&arrow["head_length"]);
            let expected_m = force_n.norm() / FORCE_N_PER_M;
            assert!(
                (length_m - expected_m).abs() <= 1e-14 * expected_m.max(1.0),
                "{}: {length_m} m, |F| / scale = {expected_m} m",
                rotor.name
            );
            assert!(f(&arrow["head_length"]) > 0.0 && f(&arrow["shaft_length"]) > 0.0);
            assert_eq!(xyz(&arrow["pose"]["position"]), rotor.point_m);
            let o = &arrow["pose"]["orientation"];
            let pointing = rotation([f(&o["x"]), f(&o["y"]), f(&o["z"]), f(&o["w"])])
                .transform_vector(&Vector3::x());
            let world = engine_rotation.transform_vector(&pointing);
            assert!(
                (world - force_n.normalize()).norm() < 1e-12,
                "{} at {t} s: arrow along {world:?}, force {force_n:?}",
                rotor.name
            );
        }
    }
}

#[test]
fn geometry_of_another_scene_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("mismatch.mcap");
    let mut g = geometry(true);
    g.mounts.pop();
    let mut recorder = McapRecorder::create(&path, McapOptions::default())
        .expect("create")
        .with_geometry(g);
    let error = recorder.start(&run_info(true)).expect_err("refused");
    assert!(error.to_string().contains("scene geometry"), "{error}");
    let mut recorder = McapRecorder::create(&path, McapOptions::default())
        .expect("create")
        .with_geometry(geometry(true));
    let error = recorder.start(&run_info(false)).expect_err("refused");
    assert!(error.to_string().contains("fixed receiver"), "{error}");
}

/// The standard scene run through the library with geometry, `duration_s` long, to `path`;
/// returns the file's size.
fn record_standard(path: &Path, duration_s: f64, with_geometry: bool, nodes: bool) -> u64 {
    let (model, text) =
        mountsim::load_scene(Path::new("scenes/standard-periodic-3000rpm.json")).expect("scene");
    let model = model.with_duration(duration_s, 0.5 * duration_s);
    let mut recorder = McapRecorder::create(
        path,
        McapOptions {
            node_displacements: nodes,
        },
    )
    .expect("create");
    if with_geometry {
        recorder = recorder.with_geometry(SceneGeometry::of(&model));
    }
    {
        let mut recorders: Vec<&mut dyn Recorder> = vec![&mut recorder];
        let options = RunOptions {
            node_displacements: nodes,
            scene_path: "scenes/standard-periodic-3000rpm.json".into(),
            scene_text: text,
            ..RunOptions::default()
        };
        sim::run(&model, &mut recorders, &options, &mut || Value::Null).expect("runs");
    }
    assert!(recorder.is_complete());
    std::fs::metadata(path).expect("written").len()
}

#[test]
fn standard_scene_with_geometry_is_kept_for_the_schema_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-recordings");
    std::fs::create_dir_all(&dir).expect("target dir");
    let g = SceneGeometry::of(
        &mountsim::load_scene(Path::new("scenes/standard-periodic-3000rpm.json"))
            .expect("scene")
            .0,
    );
    for (file, nodes) in [("foxglove.mcap", false), ("foxglove-nodes.mcap", true)] {
        let path = dir.join(file);
        record_standard(&path, 0.2, true, nodes);
        let recording = Recording::read(&path);
        // 0.2 s at 10 kHz: 2000 samples, 200 of them drawn.
        assert_eq!(recording.messages["/engine/state"].len(), 2000);
        assert_eq!(recording.messages["/tf"].len(), 200);
        assert_eq!(recording.messages["/scene"].len(), 200);
        let update = &recording.messages["/scene"].last().expect("updates").1;
        for mount in &g.mounts {
            let points = &entity(update, &format!("mount/{}", mount.name))["lines"][0]["points"];
            let drawn = if nodes { mount.node_fractions.len() } else { 0 };
            assert_eq!(
                points.as_array().expect("points").len(),
                drawn + 2,
                "{file}"
            );
        }
        // The drawn engine stays within a fraction of its size of its reference place.
        let size_m = g.engine_size_m();
        for (_, message) in &recording.messages["/tf"] {
            let p = xyz(&message["transforms"][0]["translation"]);
            let moved_m = (0..3)
                .map(|i| (p[i] - g.engine.origin_m[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(moved_m < 0.2 * size_m, "{file}: {moved_m} m");
        }
    }
}

/// The file-size cost of the 3D channels on a 1 s run of the standard scene, printed (run
/// with `cargo test --release --test foxglove -- --ignored --nocapture`).
#[test]
#[ignore = "a measurement: four 1 s runs of the standard scene"]
fn size_of_the_scene_channels_on_one_second() {
    let dir = tempfile::tempdir().expect("tempdir");
    for nodes in [false, true] {
        let plain = record_standard(&dir.path().join("plain.mcap"), 1.0, false, nodes);
        let scene = record_standard(&dir.path().join("scene.mcap"), 1.0, true, nodes);
        println!(
            "nodes {nodes}: without geometry {plain} B, with {scene} B: +{} B (+{:.1} %)",
            scene - plain,
            100.0 * (scene - plain) as f64 / plain as f64
        );
    }
}
