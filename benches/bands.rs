//! Speed of the frequency-domain analysis: the band structure of a two-segment cell
//! (one 2x2 complex product and one complex acosh per point) and the band-edge search, for
//! the hysteretic rubber (prepared once) and the viscoelastic rubber (its five-branch
//! `E*(omega)`, a complex square root and the segment constants evaluated per frequency),
//! side by side.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mountsim::prelude::*;
use mountsim::tmm::{band_structure_into, PropagationConstant};

fn fig10_mount(viscoelastic: bool) -> Mount {
    let al = Material::builtin("aluminium").expect("built-in");
    let rubber = if viscoelastic {
        Material::rubber_viscoelastic().expect("fit").0
    } else {
        Material::builtin("rubber").expect("built-in")
    };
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
        5,
        vec![],
    )
    .expect("valid mount")
}

fn band_structure(c: &mut Criterion) {
    let n = 100_000;
    let freqs: Vec<f64> = (0..n)
        .map(|i| 1.0 + 20_000.0 * i as f64 / n as f64)
        .collect();
    let mut out: Vec<PropagationConstant> = Vec::with_capacity(n);
    let mut group = c.benchmark_group("band_structure");
    group.throughput(Throughput::Elements(n as u64));
    for (name, viscoelastic) in [("two_segment_cell", false), ("two_segment_cell_ve", true)] {
        let cell = fig10_mount(viscoelastic).continuum_cell(Damping::Hysteretic);
        group.bench_function(BenchmarkId::new(name, n), |b| {
            b.iter(|| {
                band_structure_into(&cell, std::hint::black_box(&freqs), &mut out);
                std::hint::black_box(&out);
            })
        });
    }
    group.finish();

    for (name, viscoelastic) in [
        ("stop_bands_fig10_to_20kHz", false),
        ("stop_bands_fig10_ve_to_20kHz", true),
    ] {
        let cell = fig10_mount(viscoelastic).continuum_cell(Damping::Hysteretic);
        c.bench_function(name, |b| {
            b.iter(|| std::hint::black_box(stop_bands(&cell, 1.0, 20_000.0)))
        });
    }
}

criterion_group!(benches, band_structure);
criterion_main!(benches);
