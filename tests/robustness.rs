//! Robustness: legal but suspicious scenes warn, legal scenes that blow up stop with a clear
//! error and a valid recording, and property tests over generated scenes (variations of the
//! standard scene): the file round-trips through serde, the conversion never panics on
//! mutated numbers, the static equilibrium balances gravity, and rotors without unbalance
//! transmit exactly nothing.
//!
//! The property tests run 64 cases each; `ROBUSTNESS_CASES=20000` runs more (about four
//! minutes on two cores), as was done when they were written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mountsim::linear::LinearModel;
use mountsim::model::Model;
use mountsim::scene::{
    parse_json, read_json, BodySpec, GroundSpec, InertiaSpec, LumpEntry, LumpingSpec, MountFile,
    MountPlacementSpec, ReceiverSpec, RotorSpec, SceneFile, SegmentSpec, SpeedSpec, TimeSpec,
};
use proptest::prelude::*;
use serde_json::Value;

mod common;

use common::{bin, root};

/// The standard periodic scene with its mount files made absolute, so that a copy can live
/// in any folder.
fn standard_scene() -> Value {
    let text = std::fs::read_to_string(root().join("scenes/standard-periodic-3000rpm.json"))
        .expect("the standard scene");
    let mut scene: Value = serde_json::from_str(&text).expect("JSON");
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        let file = m["mount_file"].as_str().expect("a mount file").to_string();
        m["mount_file"] = Value::String(root().join("scenes").join(file).display().to_string());
    }
    scene
}

fn write_scene(dir: &Path, name: &str, scene: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(scene).expect("JSON")).expect("write");
    path
}

fn metadata(bytes: &[u8], name: &str) -> Option<BTreeMap<String, String>> {
    let summary = mcap::Summary::read(bytes)
        .expect("readable")
        .expect("a summary");
    summary
        .metadata_indexes
        .iter()
        .find(|i| i.name == name)
        .map(|i| mcap::read::metadata(bytes, i).expect("metadata").metadata)
}

/// Every number in `v` is finite, and there is no `null` (serde_json writes a non-finite
/// `f64` as `null`).
fn all_finite(v: &Value) -> bool {
    match v {
        Value::Null => false,
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Array(a) => a.iter().all(all_finite),
        Value::Object(o) => o.values().all(all_finite),
        Value::Bool(_) | Value::String(_) => true,
    }
}

#[test]
fn an_empty_rotor_list_with_speed_warns_once_and_in_the_summary() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut scene = standard_scene();
    scene["rotors"] = Value::Array(Vec::new());
    let path = write_scene(dir.path(), "no-rotors.json", &scene);
    let warning = "rotors: the list is empty, so the speed profile drives nothing";

    let out = bin()
        .args(["run", "--quiet", "--duration", "0.05"])
        .arg(&path)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("warning:"))
        .collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(warnings[0].contains(warning), "{stderr}");
    assert!(warnings[0].contains("no-rotors.json"), "names the file");

    let out = bin()
        .args(["run", "--json", "--duration", "0.05"])
        .arg(&path)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_eq!(stderr.matches(warning).count(), 1, "{stderr}");
    let summary: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let listed = summary["warnings"].as_array().expect("warnings");
    assert_eq!(listed.len(), 1, "{summary}");
    assert!(listed[0].as_str().expect("a string").contains(warning));
    // Nothing drives the engine: what reaches the receiver is the equilibrium's round-off.
    assert!(summary["transmitted_rms_m_s2"].as_f64().expect("rms") < 1e-9);
}

/// The checked step limit is sharp with heavy dashpots, where the undamped `omega h < 2`
/// would pass steps that diverge. With `damping_reference_hz` 50 the chains' fastest modes
/// are overdamped, and the explicit limit is `omega h <= 2 (sqrt(1 + zeta^2) - zeta)`
/// (Belytschko, Liu and Moran, *Nonlinear Finite Elements*, the central-difference bound
/// with viscous damping). The independent answer is the integration itself: at 0.9 of the
/// limit 20,000 steps stay bounded, at 1.1 of it the run stops as unstable.
#[test]
fn the_stable_step_with_heavy_dashpots_is_sharp() {
    let mut scene = standard_scene();
    for m in scene["mounts"].as_array_mut().expect("mounts") {
        m["damping_reference_hz"] = Value::from(50.0);
    }
    let file: SceneFile = serde_json::from_value(scene).expect("a scene");
    let base = Model::from_scene(&file, Path::new("heavy-damping.json")).expect("a model");
    let linear = LinearModel::assemble(&base);
    let (body_dt, chain_dt) = linear.stable_steps().expect("step limits");
    assert!(chain_dt < body_dt, "{chain_dt} {body_dt}");
    // The undamped bound alone would allow a step several times longer.
    let undamped = {
        let mut m = base.clone();
        for mount in &mut m.mounts {
            mount.dashpots_n_s_m.iter_mut().for_each(|c| *c = 0.0);
        }
        LinearModel::assemble(&m).stable_steps().expect("limits").1
    };
    assert!(undamped > 3.0 * chain_dt, "{undamped} {chain_dt}");
    let run = |factor: f64| {
        let mut model = base.clone();
        model.time.dt_s = factor * chain_dt;
        model.time.chain_substeps = 1;
        let mut sim = mountsim::sim::Simulation::new(&model).expect("held");
        for _ in 0..20_000 {
            sim.step()?;
        }
        Ok::<_, mountsim::Error>(sim.state_vector(&linear))
    };
    let q = run(0.9).expect("stable below the limit");
    assert!(q.iter().all(|x| x.is_finite() && x.abs() < 1.0), "{q}");
    let error = run(1.1).expect_err("unstable above the limit").to_string();
    assert!(error.contains("unstable at t = "), "{error}");
}

/// A legal scene that cannot be held: a shaker of 10 MN on the engine throws it through its
/// mounts within milliseconds. The run stops with an error naming the time, the chain node
/// and the quantity; the recording stays valid, says the run failed, and holds only finite
/// numbers.
#[test]
fn a_scene_that_blows_up_stops_with_the_time_the_node_and_the_quantity() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut scene = standard_scene();
    scene["rotors"] = serde_json::json!([{
        "name": "shaker",
        "type": "harmonic",
        "amplitude_n": 1.0e7,
        "order": 1,
        "direction": [0, 0, 1]
    }]);
    let path = write_scene(dir.path(), "thrown.json", &scene);
    let mcap_path = dir.path().join("thrown.mcap");
    let out = bin()
        .args(["run", "--quiet", "--mcap"])
        .arg(&mcap_path)
        .arg(&path)
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.stdout.is_empty(), "no summary of a failed run");
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line: {stderr}"));
    assert!(error.contains("unstable at t = "), "{error}");
    // The time is a number of seconds, early in the run.
    let t: f64 = error
        .split("unstable at t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no time in {error}"));
    assert!(t > 0.0 && t < 0.1, "{error}");
    // The body or node, and the quantity with its value.
    assert!(
        error.contains("mount front_left chain node") || error.contains(": engine: "),
        "{error}"
    );
    assert!(error.contains("displacement"), "{error}");

    let bytes = std::fs::read(&mcap_path).expect("the recording is kept");
    let run = metadata(&bytes, "run").expect("a run record");
    assert_eq!(run.get("status").map(String::as_str), Some("failed"));
    let message = run.get("message").expect("the failure's message");
    assert!(message.contains("unstable at t = "), "{message}");
    assert!(metadata(&bytes, "summary").is_none(), "no summary metrics");
    let mut messages = 0;
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("a readable message");
        let v: Value = serde_json::from_slice(&m.data).expect("a JSON message");
        assert!(all_finite(&v), "{}: {v}", m.channel.topic);
        if let Some(time) = v["time_s"].as_f64() {
            assert!(time < t, "a sample at {time} s, at or after the failure");
        }
        messages += 1;
    }
    assert!(messages > 0, "the samples before the failure are kept");
}

// ---------------------------------------------------------------------------------------
// Generated scenes.

/// One segment: material (0 aluminium, 1 steel, 2 rubber), diameter, length, m.
fn arb_segment() -> impl Strategy<Value = SegmentSpec> {
    (0usize..3, 0.02f64..0.06, 0.005f64..0.04).prop_map(|(m, d, l)| SegmentSpec {
        material: ["aluminium", "steel", "rubber"][m].to_string(),
        diameter_m: d,
        length_m: l,
    })
}

/// A lumping entry: 0 is `"rigid"`, otherwise that many elements.
fn lump(n: usize) -> LumpEntry {
    if n == 0 {
        LumpEntry::Word("rigid".to_string())
    } else {
        LumpEntry::Count(n)
    }
}

/// A mount and its lumping: an inline mount of 1 to 3 segments per cell, 1 to 4 cells and an
/// optional receiver-end segment, each lumped rigid or in 1 to 4 elements (at least one
/// spring); or one of the shipped mount files with explicit counts; or an automatic lumping.
fn arb_mount() -> impl Strategy<Value = (Option<String>, Option<MountFile>, LumpingSpec)> {
    let inline = (
        prop::collection::vec((arb_segment(), 0usize..5), 1..4),
        1usize..5,
        prop::option::of((arb_segment(), 1usize..5)),
        prop::option::of(200.0f64..800.0),
    )
        .prop_map(|(cell, cells, end, f_max)| {
            let mut counts: Vec<usize> = cell.iter().map(|c| c.1).collect();
            if counts.iter().all(|&n| n == 0) {
                counts[0] = 1;
            }
            let mount = MountFile {
                description: String::new(),
                materials: BTreeMap::new(),
                engine_end: Vec::new(),
                cell: cell.iter().map(|c| c.0.clone()).collect(),
                cells,
                receiver_end: end.iter().map(|e| e.0.clone()).collect(),
            };
            let lumping = match f_max {
                Some(f) => LumpingSpec {
                    f_max_hz: Some(f),
                    cell: None,
                    engine_end: Vec::new(),
                    receiver_end: Vec::new(),
                },
                None => LumpingSpec {
                    f_max_hz: None,
                    cell: Some(counts.into_iter().map(lump).collect()),
                    engine_end: Vec::new(),
                    receiver_end: end.iter().map(|e| lump(e.1)).collect(),
                },
            };
            (None, Some(mount), lumping)
        });
    let file = (0usize..2, 0usize..5, 1usize..5).prop_map(|(which, first, second)| {
        let (file, cell) = match which {
            0 => (
                "mounts/fig10-material.json",
                vec![lump(first), lump(second)],
            ),
            _ => ("mounts/plain-rubber.json", vec![lump(second)]),
        };
        let lumping = LumpingSpec {
            f_max_hz: None,
            cell: Some(cell),
            engine_end: Vec::new(),
            receiver_end: Vec::new(),
        };
        (Some(file.to_string()), None, lumping)
    });
    prop_oneof![3 => inline, 1 => file]
}

/// A rotor: rotating, reciprocating or harmonic, with its unbalance (or amplitude), order,
/// phase, axis or direction and point.
fn arb_rotor() -> impl Strategy<Value = RotorSpec> {
    (
        0usize..3,
        0.0f64..1e-2,
        prop::sample::select(vec![0.5, 1.0, 2.0, 3.0, 6.0]),
        -180.0f64..180.0,
        (-1.0f64..1.0, -1.0f64..1.0, 0.2f64..1.0),
        (-0.2f64..0.2, -0.2f64..0.2, -0.1f64..0.1),
    )
        .prop_map(|(kind, u, order, phase, (ax, ay, az), (px, py, pz))| {
            let v = Some([ax, ay, az]);
            let (kind, axis, direction, unbalance, amplitude) = match kind {
                0 => ("rotating", v, None, Some(u), None),
                1 => ("reciprocating", None, v, Some(u), None),
                _ => ("harmonic", None, v, None, Some(u * 1e4)),
            };
            RotorSpec {
                name: String::new(),
                kind: kind.to_string(),
                unbalance_kg_m: unbalance,
                amplitude_n: amplitude,
                order,
                phase_deg: phase,
                axis,
                direction,
                point_m: [px, py, pz],
            }
        })
}

fn arb_speed() -> impl Strategy<Value = SpeedSpec> {
    prop_oneof![
        (600.0f64..6000.0).prop_map(SpeedSpec::ConstantRpm),
        (600.0f64..6000.0, 600.0f64..6000.0, 0.0f64..1.0, 0.1f64..2.0).prop_map(
            |(a, b, t0, span)| SpeedSpec::RunUp {
                start_rpm: a,
                end_rpm: b,
                start_s: t0,
                end_s: t0 + span,
            }
        ),
        prop::collection::vec((0.01f64..1.0, 600.0f64..6000.0), 1..5).prop_map(|steps| {
            let mut t = 0.0;
            SpeedSpec::Table(
                steps
                    .into_iter()
                    .map(|(dt, rpm)| {
                        let row = [t, rpm];
                        t += dt;
                        row
                    })
                    .collect(),
            )
        }),
    ]
}

/// The numbers of a generated scene that are not part of a mount or a rotor.
#[derive(Debug, Clone)]
struct Layout {
    engine_mass_kg: f64,
    engine_box_m: [f64; 3],
    engine_com_m: [f64; 3],
    engine_height_m: f64,
    half_spacing_m: [f64; 2],
    /// Per mount: the axis' x and y over its z (the axis points up).
    tilts: [[f64; 2]; 4],
    lateral_stiffness_n_m: f64,
    damping_reference_hz: f64,
    receiver: Option<ReceiverLayout>,
    theta0_deg: f64,
    record_every: usize,
}

#[derive(Debug, Clone)]
struct ReceiverLayout {
    mass_kg: f64,
    box_m: [f64; 3],
    ground_stiffness_n_m: [f64; 3],
    ground_damping_n_s_m: f64,
}

fn arb_layout() -> impl Strategy<Value = Layout> {
    let receiver = prop::option::weighted(
        0.75,
        (
            50.0f64..500.0,
            (0.6f64..1.2, 0.5f64..1.0, 0.05f64..0.2),
            (1e4f64..1e5, 1e4f64..1e5, 1e4f64..1e5),
            0.0f64..2e3,
        )
            .prop_map(|(m, (a, b, c), (kx, ky, kz), d)| ReceiverLayout {
                mass_kg: m,
                box_m: [a, b, c],
                ground_stiffness_n_m: [kx, ky, kz],
                ground_damping_n_s_m: d,
            }),
    );
    (
        (20.0f64..300.0, (0.3f64..0.7, 0.3f64..0.6, 0.2f64..0.5)),
        (-0.05f64..0.05, -0.05f64..0.05, -0.05f64..0.05),
        0.3f64..0.6,
        (0.1f64..0.3, 0.08f64..0.25),
        prop::array::uniform4((-0.3f64..0.3, -0.3f64..0.3)),
        (1e3f64..1e5, 100.0f64..1000.0),
        receiver,
        -180.0f64..180.0,
        1usize..20,
    )
        .prop_map(
            |(
                (mass, (a, b, c)),
                (cx, cy, cz),
                height,
                (sx, sy),
                tilts,
                (lateral, f_ref),
                receiver,
                theta0,
                every,
            )| Layout {
                engine_mass_kg: mass,
                engine_box_m: [a, b, c],
                engine_com_m: [cx, cy, cz],
                engine_height_m: height,
                half_spacing_m: [sx, sy],
                tilts: tilts.map(|(x, y)| [x, y]),
                lateral_stiffness_n_m: lateral,
                damping_reference_hz: f_ref,
                receiver,
                theta0_deg: theta0,
                record_every: every,
            },
        )
}

type MountChoice = (Option<String>, Option<MountFile>, LumpingSpec);

/// Where the generated scenes pretend to live (so `mount_file` resolves to scenes/mounts).
fn generated_path() -> PathBuf {
    root().join("scenes/generated.json")
}

fn mount_length_m(choice: &MountChoice) -> f64 {
    let file = match (&choice.0, &choice.1) {
        (Some(name), _) => {
            read_json::<MountFile>(&root().join("scenes").join(name)).expect("a shipped mount file")
        }
        (None, Some(inline)) => inline.clone(),
        (None, None) => unreachable!("a generated mount is a file or inline"),
    };
    let sum = |s: &[SegmentSpec]| s.iter().map(|x| x.length_m).sum::<f64>();
    sum(&file.engine_end) + file.cells as f64 * sum(&file.cell) + sum(&file.receiver_end)
}

/// The scene of `layout`, with its four mounts and rotors: the receiver points sit one mount
/// length below the engine points along each mount's axis, so the geometry is consistent.
fn build_scene(
    layout: &Layout,
    mounts: &[MountChoice; 4],
    rotors: Vec<RotorSpec>,
    speed: SpeedSpec,
) -> SceneFile {
    let names = ["front_left", "front_right", "rear_left", "rear_right"];
    let [sx, sy] = layout.half_spacing_m;
    let signs = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)];
    let engine_position = [0.0, 0.0, layout.engine_height_m];
    let mut engine_points = BTreeMap::new();
    let mut receiver_points = BTreeMap::new();
    let mut placements = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let point = [
            signs[k].0 * sx,
            signs[k].1 * sy,
            -0.5 * layout.engine_box_m[2],
        ];
        engine_points.insert(name.to_string(), point);
        let [tx, ty] = layout.tilts[k];
        let norm = (tx * tx + ty * ty + 1.0).sqrt();
        let axis = [tx / norm, ty / norm, 1.0 / norm];
        let length = mount_length_m(&mounts[k]);
        let bottom: Vec<f64> = (0..3)
            .map(|i| engine_position[i] + point[i] - length * axis[i])
            .collect();
        receiver_points.insert(name.to_string(), [bottom[0], bottom[1], bottom[2]]);
        placements.push(MountPlacementSpec {
            name: name.to_string(),
            engine_point: name.to_string(),
            receiver_point: name.to_string(),
            axis,
            mount_file: mounts[k].0.clone(),
            mount: mounts[k].1.clone(),
            lumping: mounts[k].2.clone(),
            lateral_stiffness_n_m: layout.lateral_stiffness_n_m,
            damping_reference_hz: layout.damping_reference_hz,
            snubber: None,
        });
    }
    let receiver = match &layout.receiver {
        None => ReceiverSpec::Fixed {
            points_m: receiver_points,
        },
        Some(r) => {
            let ground = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                .iter()
                .map(|(x, y)| GroundSpec {
                    point_m: [
                        x * 0.45 * r.box_m[0],
                        y * 0.45 * r.box_m[1],
                        -0.5 * r.box_m[2],
                    ],
                    stiffness_n_m: r.ground_stiffness_n_m,
                    damping_n_s_m: [0.0, 0.0, r.ground_damping_n_s_m],
                })
                .collect();
            ReceiverSpec::Body(BodySpec {
                mass_kg: r.mass_kg,
                inertia: InertiaSpec::UniformBox { size_m: r.box_m },
                center_of_mass_m: [0.0; 3],
                position_m: [0.0; 3],
                points_m: receiver_points,
                ground,
            })
        }
    };
    SceneFile {
        description: "generated by tests/robustness.rs".to_string(),
        engine: BodySpec {
            mass_kg: layout.engine_mass_kg,
            inertia: InertiaSpec::UniformBox {
                size_m: layout.engine_box_m,
            },
            center_of_mass_m: layout.engine_com_m,
            position_m: engine_position,
            points_m: engine_points,
            ground: Vec::new(),
        },
        rotors,
        torques: Vec::new(),
        speed,
        initial_crank_angle_deg: layout.theta0_deg,
        mounts: placements,
        receiver,
        gravity_m_s2: [0.0, 0.0, -9.81],
        time: TimeSpec {
            duration_s: 2.0,
            dt_s: 2e-5,
            chain_substep_max_s: 2e-6,
            record_rate_hz: 50_000.0 / layout.record_every as f64,
            metrics_from_s: 1.0,
            event_window_s: None,
            test_duration_s: None,
            test_metrics_from_s: None,
        },
    }
}

fn arb_scene() -> impl Strategy<Value = SceneFile> {
    (
        arb_layout(),
        prop::array::uniform4(arb_mount()),
        prop::collection::vec(arb_rotor(), 0..4),
        arb_speed(),
    )
        .prop_map(|(layout, mounts, rotors, speed)| build_scene(&layout, &mounts, rotors, speed))
}

/// Replacement values for the mutation test: signs, zeros, the ends of the f64 and integer
/// ranges, and plain fractions (no NaN: JSON has none).
fn arb_extreme() -> impl Strategy<Value = Value> {
    prop_oneof![
        prop::sample::select(vec![
            0.0,
            -0.0,
            -1.0,
            0.5,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            1e18,
        ])
        .prop_map(|x| serde_json::json!(x)),
        prop::sample::select(vec![0u64, 1, 2, 1_000_000, u64::MAX])
            .prop_map(|x| serde_json::json!(x)),
        Just(serde_json::json!(i64::MIN)),
        (-1e6f64..1e6).prop_map(|x| serde_json::json!(x)),
    ]
}

/// Every path to a number in `v`, as JSON pointers.
fn number_pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Number(_) => out.push(at),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                number_pointers(x, format!("{at}/{i}"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                number_pointers(
                    x,
                    format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")),
                    out,
                );
            }
        }
        _ => {}
    }
}

/// 64, or `ROBUSTNESS_CASES`.
fn cases() -> u32 {
    std::env::var("ROBUSTNESS_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// (a) A parsed scene written back by serde and parsed again is the same scene, and
    /// converts into the same model.
    #[test]
    fn a_scene_round_trips_through_serde(scene in arb_scene()) {
        let path = generated_path();
        let text = serde_json::to_string_pretty(&scene).expect("serialises");
        let parsed: SceneFile = parse_json(&path, &text).expect("parses back");
        prop_assert_eq!(&parsed, &scene);
        let again: SceneFile =
            parse_json(&path, &serde_json::to_string(&parsed).expect("serialises"))
                .expect("parses back");
        prop_assert_eq!(&again, &parsed);
        let a = Model::from_scene(&scene, &path).expect("a generated scene is valid");
        let b = Model::from_scene(&again, &path).expect("and so is its copy");
        prop_assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }

    /// (b) Numbers replaced anywhere in a valid scene by extremes: the conversion (and the
    /// linear model built from what it accepts) returns, never panics.
    #[test]
    fn the_conversion_never_panics_on_mutated_numbers(
        scene in arb_scene(),
        mutations in prop::collection::vec((any::<prop::sample::Index>(), arb_extreme()), 1..5),
    ) {
        let path = generated_path();
        let mut value = serde_json::to_value(&scene).expect("to a value");
        let mut pointers = Vec::new();
        number_pointers(&value, String::new(), &mut pointers);
        for (index, replacement) in &mutations {
            let pointer = &pointers[index.index(pointers.len())];
            if let Some(slot) = value.pointer_mut(pointer) {
                *slot = replacement.clone();
            }
        }
        let text = serde_json::to_string(&value).expect("JSON");
        // A number the format cannot hold (a count of -1) is a parse error, with a message.
        match parse_json::<SceneFile>(&path, &text) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(mutated) => match Model::from_scene(&mutated, &path) {
                Err(e) => prop_assert!(e.to_string().contains("generated.json")),
                Ok(model) => {
                    let linear = LinearModel::assemble(&model);
                    let _ = linear.static_equilibrium();
                    let _ = linear.stable_steps().map_err(|e| e.to_string());
                }
            },
        }
    }

    /// (c) The static equilibrium balances gravity: `K q = f_g` to 1e-9 relative, or to
    /// the round-off of evaluating `K q` itself where that is larger. The second happens
    /// with stiff elements (a 5 mm steel segment in 4 elements is 4e11 N/m): `q` holds
    /// absolute displacements, millimetres of sag, so a spring's force `k (u_i - u_j)` is
    /// only known to `k eps |u|`: measured up to 1e-8 of the weight with 4e11 N/m springs,
    /// and 1.6e-9 with the fig10 aluminium in elements (7e9 N/m) under 0.1 m of sag. One
    /// step of iterative refinement does not lower it (measured); only coordinates relative
    /// to the sag would.
    #[test]
    fn the_static_equilibrium_balances_gravity(scene in arb_scene()) {
        let model = Model::from_scene(&scene, &generated_path()).expect("valid");
        let linear = LinearModel::assemble(&model);
        let q = linear.static_equilibrium().expect("a generated scene is held");
        prop_assert!(q.iter().all(|x| x.is_finite()));
        let residual = (&linear.stiffness * &q - &linear.gravity_load).norm();
        let scale = linear.gravity_load.norm();
        prop_assert!(scale > 0.0);
        let round_off = 16.0 * f64::EPSILON * (linear.stiffness.abs() * q.abs()).norm();
        prop_assert!(
            residual <= 1e-9 * scale + round_off,
            "residual {residual:e} N against the load {scale:e} N (round-off of K q {round_off:e} N)"
        );
    }

    /// (c) on the standard scene's mount as the standard scene lumps it (fig10, each
    /// aluminium a rigid mass, each rubber in 1 to 4 elements): the springs are soft, the
    /// round-off far below the bound, and the balance holds to 1e-9 of the weight plainly,
    /// however far the bodies sag.
    #[test]
    fn the_standard_mount_equilibrium_balances_gravity_to_1e_9(
        layout in arb_layout(),
        counts in prop::array::uniform4(1usize..5),
    ) {
        let mounts = counts.map(|rubber| {
            let lumping = LumpingSpec {
                f_max_hz: None,
                cell: Some(vec![lump(0), lump(rubber)]),
                engine_end: Vec::new(),
                receiver_end: Vec::new(),
            };
            (Some("mounts/fig10-material.json".to_string()), None, lumping)
        });
        let scene = build_scene(&layout, &mounts, Vec::new(), SpeedSpec::ConstantRpm(3000.0));
        let model = Model::from_scene(&scene, &generated_path()).expect("valid");
        let linear = LinearModel::assemble(&model);
        let q = linear.static_equilibrium().expect("held");
        let residual = (&linear.stiffness * &q - &linear.gravity_load).norm();
        let scale = linear.gravity_load.norm();
        prop_assert!(
            residual <= 1e-9 * scale,
            "residual {residual:e} N against the load {scale:e} N"
        );
    }

    /// (d) Rotors without unbalance (and shakers without amplitude) transmit exactly zero
    /// acceleration and force, at every order and speed.
    #[test]
    fn rotors_without_unbalance_transmit_exactly_nothing(
        scene in arb_scene(),
        rotors in prop::collection::vec(arb_rotor(), 1..4),
        rpm in 600.0f64..6000.0,
    ) {
        let mut scene = scene;
        scene.rotors = rotors
            .into_iter()
            .map(|mut r| {
                r.unbalance_kg_m = r.unbalance_kg_m.map(|_| 0.0);
                r.amplitude_n = r.amplitude_n.map(|_| 0.0);
                r
            })
            .collect();
        let model = Model::from_scene(&scene, &generated_path()).expect("valid");
        let linear = LinearModel::assemble(&model);
        let point = linear.steady(&model, rpm);
        prop_assert!(!point.orders.is_empty());
        for order in &point.orders {
            for a in order.transmitted_m_s2.iter().chain(&order.bottom_force_n) {
                prop_assert!(a.re == 0.0 && a.im == 0.0, "order {}: {a}", order.order);
            }
            for a in order.engine_acceleration_m_s2.iter() {
                prop_assert!(a.re == 0.0 && a.im == 0.0, "order {}: {a}", order.order);
            }
        }
    }
}
