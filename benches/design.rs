//! Speed of a design study's parts on the shipped spec: one candidate evaluated (its model,
//! static equilibrium, rest state, modes, adaptive rpm grid and steady solve), the rest state
//! alone (the full model's static balance and the linear model about it), and the
//! confirmation of a design on the 0.5 rpm grid.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use mountsim::design::candidate::{linear_about_rest, model_with_mount};
use mountsim::design::search::evaluate_point;
use mountsim::design::{read_design_spec, uniform_rpm_grid, RpmCurve};
use mountsim::linear::LinearModel;
use mountsim::scene::{read_json, MountFile};

fn design(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let problem = read_design_spec(&root.join("scenes/design-standard.json")).expect("the spec");
    let mut group = c.benchmark_group("design");
    group.sample_size(20);
    // A 2-cell candidate in unit coordinates: cells, then the metal's material, diameter and
    // length, then the rubber's material and diameter (its length is solved).
    let x = vec![0.25, 0.2, 0.3, 0.1, 0.0, 0.3];
    assert_eq!(x.len(), mountsim::design::candidate::dimensions(&problem));
    group.bench_function("evaluate one candidate", |b| {
        b.iter(|| evaluate_point(&problem, String::new(), x.clone(), true))
    });
    // The same candidate with its chains lumped by the rule for 2 kHz instead of the spec's
    // 600 Hz (docs/physics.md section 3: about 3.3 times the elements).
    let mut at_2_khz = problem.clone();
    at_2_khz.lumping_f_max_hz = 2000.0;
    group.bench_function("evaluate one candidate, lumped for 2 kHz", |b| {
        b.iter(|| evaluate_point(&at_2_khz, String::new(), x.clone(), true))
    });
    let mount: MountFile =
        read_json(&root.join("scenes/mounts/designed-standard.json")).expect("the design");
    let (_, model) = model_with_mount(&problem, &mount).expect("a model");
    let reference = LinearModel::assemble(&model);
    group.bench_function("rest state of one design", |b| {
        b.iter(|| linear_about_rest(&model, &reference).expect("a rest state"))
    });
    let linear = linear_about_rest(&model, &reference).expect("a rest state");
    let orders = model.orders();
    group.bench_function("confirm on the 0.5 rpm grid (10,001 speeds)", |b| {
        b.iter(|| {
            RpmCurve::new(
                &linear,
                &model,
                uniform_rpm_grid(1000.0, 6000.0, 0.5),
                &orders,
            )
            .overall_rms_m_s2()
        })
    });
    group.finish();
}

criterion_group!(benches, design);
criterion_main!(benches);
