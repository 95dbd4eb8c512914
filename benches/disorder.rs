//! Speed of the disorder ensemble (`mountsim::disorder::ensemble`): the transmissibility of
//! every sample and the localisation chain through all of them, per frequency. The large case
//! is the capability's target, 10,000 samples of a 10-cell fig10 mount over 2,000
//! frequencies (4e8 segment matrices); the small one is a quick check of the same path.
//! Seeded: every run evaluates the same mounts.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mountsim::disorder::{
    ensemble, localisation_factor, Disorder, Distribution, EnsembleParameters, FrequencyGrid,
};
use mountsim::prelude::*;
use mountsim::tmm::omega_rad_s;

fn fig10_mount(cells: usize) -> Mount {
    let al = Material::builtin("aluminium").expect("built-in");
    let rubber = Material::builtin("rubber").expect("built-in");
    Mount::new(
        "fig10-material",
        vec![],
        vec![
            Segment {
                material: al,
                diameter_m: 0.050,
                length_m: 0.020,
            },
            Segment {
                material: rubber,
                diameter_m: 0.043,
                length_m: 0.015,
            },
        ],
        cells,
        vec![],
    )
    .expect("valid mount")
}

fn ensembles(c: &mut Criterion) {
    let disorder = Disorder::new(0.05, Distribution::Normal, 1).expect("valid disorder");
    let mut group = c.benchmark_group("disorder_ensemble");
    group.sample_size(10);
    for (samples, cells, points) in [(1_000, 5, 500), (10_000, 10, 2_000)] {
        let mount = fig10_mount(cells);
        let grid = FrequencyGrid::linear(10.0, 5000.0, points).expect("valid grid");
        let parameters = EnsembleParameters {
            samples,
            ..EnsembleParameters::default()
        };
        // One element per segment matrix evaluated.
        group.throughput(Throughput::Elements((samples * cells * 2 * points) as u64));
        group.bench_function(
            BenchmarkId::new(
                "fig10",
                format!("{samples}_samples_{cells}_cells_{points}_frequencies"),
            ),
            |b| {
                b.iter(|| {
                    std::hint::black_box(
                        ensemble(&mount, &disorder, &grid, &parameters, None)
                            .expect("valid ensemble"),
                    )
                })
            },
        );
    }
    group.finish();

    let cell = fig10_mount(1).cell().to_vec();
    c.bench_function(
        "localisation_factor_fig10_100000_cells_one_frequency",
        |b| {
            b.iter(|| {
                std::hint::black_box(
                    localisation_factor(
                        &cell,
                        &disorder,
                        omega_rad_s(300.0),
                        100_000,
                        Damping::None,
                    )
                    .expect("valid chain"),
                )
            })
        },
    );
}

criterion_group!(benches, ensembles);
criterion_main!(benches);
