//! Speed of the scene-level computations on the standard scene: the time-domain step loop
//! (rapier bodies and symplectic chains, with the metrics recorded) and the steady solve, each
//! for the viscous rubber and the viscoelastic one (five Maxwell branches per rubber
//! element), side by side; and a whole 2 s key-off on the standard periodic scene with
//! snubbers beside the same key-off without them; and the designed run-up scene lumped by
//! the lumping rule beside the counts of the former rule.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mountsim::linear::LinearModel;
use mountsim::metrics::MetricsRecorder;
use mountsim::record::Recorder;
use mountsim::sim::{self, RunOptions};

fn simulation(c: &mut Criterion) {
    // The shipped scenes as they are: the viscous ones step bodies and chains every 2e-5 s;
    // the viscoelastic ones step the bodies every 5e-5 s and each chain in 3 sub-steps of
    // 1.67e-5 s (multi-rate, docs/physics.md section 4; tests/multi_rate.rs).
    let scenes = [
        ("standard_periodic", "scenes/standard-periodic-3000rpm.json"),
        (
            "standard_periodic_ve",
            "scenes/standard-periodic-ve-3000rpm.json",
        ),
        ("standard_plain", "scenes/standard-plain-3000rpm.json"),
        ("standard_plain_ve", "scenes/standard-plain-ve-3000rpm.json"),
    ];
    let models: Vec<_> = scenes
        .iter()
        .map(|(name, path)| {
            let (model, _) = mountsim::load_scene(Path::new(path)).expect("shipped scene");
            (*name, model)
        })
        .collect();
    // For reference, the viscoelastic periodic scene stepped single-rate: bodies and chains
    // every 2e-5 s, as the viscous scene.
    let mut single_rate = models[1].1.clone();
    single_rate.time.dt_s = 2e-5;
    single_rate.time.chain_substeps = 1;
    single_rate.time.record_every = 5;
    let mut timed = models.clone();
    timed.push(("standard_periodic_ve_single_rate", single_rate));
    let mut group = c.benchmark_group("time_domain");
    group.sample_size(10);
    // Per element: 2e-5 simulated seconds, whatever the step (one simulated second is 50,000
    // elements in every case).
    group.throughput(Throughput::Elements(10_000));
    for (name, model) in &timed {
        // 0.2 simulated seconds per iteration, metrics from 0.1 s.
        let short = model.with_duration(0.2, 0.1);
        group.bench_function(format!("{name}_0.2s"), |b| {
            b.iter(|| {
                let mut metrics = MetricsRecorder::new(short.time.metrics_from_s, vec![]);
                let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
                sim::run(&short, &mut recorders, &RunOptions::default(), &mut || {
                    serde_json::Value::Null
                })
                .expect("runs");
                std::hint::black_box(metrics.summary())
            })
        });
    }
    group.finish();

    // The key-off, 2 simulated seconds per iteration, from the static balance as `run`
    // starts it: with the four snubbers (contact forces, events and the metrics' contact
    // counts) and without them.
    let keyoff = [
        (
            "keyoff_snubbers_2s",
            "scenes/snubbers/standard-periodic-keyoff-snubbers.json",
        ),
        (
            "keyoff_linear_2s",
            "scenes/snubbers/standard-periodic-keyoff-linear.json",
        ),
    ];
    let mut group = c.benchmark_group("keyoff");
    group.sample_size(10);
    group.throughput(Throughput::Elements(100_000));
    for (name, path) in keyoff {
        let checked = mountsim::load(Path::new(path)).expect("shipped scene");
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut metrics =
                    MetricsRecorder::summary_only(checked.model.time.metrics_from_s, vec![])
                        .with_snubbers(&checked.model);
                let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
                sim::run_from(
                    &checked.model,
                    &checked.equilibrium,
                    &mut recorders,
                    &RunOptions::default(),
                    &mut || serde_json::Value::Null,
                )
                .expect("runs");
                std::hint::black_box(metrics.summary())
            })
        });
    }
    group.finish();

    // The lumping rule's cost: the designed run-up scene as shipped, its mounts lumped by the
    // rule for 600 Hz (rubber in 49 elements, docs/physics.md section 3), beside the same
    // scene with the counts the former rule (16 elements per wavelength) gave for 2 kHz
    // (rubber in 45), 0.2 simulated seconds each from its start.
    let path = Path::new("scenes/standard-designed-runup.json");
    let text = std::fs::read_to_string(path).expect("shipped scene");
    let shipped: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut former = shipped.clone();
    for m in former["mounts"].as_array_mut().expect("mounts") {
        m["lumping"] = serde_json::json!({ "cell": ["rigid", 45] });
    }
    let mut group = c.benchmark_group("lumping");
    group.sample_size(10);
    group.throughput(Throughput::Elements(10_000));
    for (name, value) in [
        ("designed_runup_rule_600hz_0.2s", &shipped),
        ("designed_runup_former_rule_2khz_0.2s", &former),
    ] {
        let file: mountsim::scene::SceneFile =
            serde_json::from_value(value.clone()).expect("scene parses");
        let model = mountsim::model::Model::from_scene(&file, path)
            .expect("valid scene")
            .with_duration(0.2, 0.1);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut metrics = MetricsRecorder::new(model.time.metrics_from_s, vec![]);
                let mut recorders: Vec<&mut dyn Recorder> = vec![&mut metrics];
                sim::run(&model, &mut recorders, &RunOptions::default(), &mut || {
                    serde_json::Value::Null
                })
                .expect("runs");
                std::hint::black_box(metrics.summary())
            })
        });
    }
    group.finish();

    let rpms: Vec<f64> = (0..1000).map(|i| 1000.0 + 5.0 * i as f64).collect();
    let mut group = c.benchmark_group("steady");
    group.throughput(Throughput::Elements(rpms.len() as u64));
    for (name, model) in models
        .iter()
        .filter(|(n, _)| n.starts_with("standard_periodic"))
    {
        let linear = LinearModel::assemble(model);
        group.bench_function(format!("{name}_1000_rpm_points_3_orders"), |b| {
            b.iter(|| {
                for &rpm in &rpms {
                    std::hint::black_box(linear.steady(model, rpm));
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, simulation);
criterion_main!(benches);
