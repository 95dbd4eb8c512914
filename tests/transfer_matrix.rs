//! Level 1 of the validation ladder (docs/physics.md, section 7): the continuum transfer matrix
//! against invariants and closed forms.

use mountsim::prelude::*;
use mountsim::tmm::{omega_rad_s, C64};
use proptest::prelude::*;

fn material(choice: usize, loss_factor: f64) -> Material {
    let name = ["aluminium", "steel", "rubber"][choice % 3];
    Material {
        loss_factor,
        ..Material::builtin(name).expect("built-in")
    }
}

fn segment(choice: usize, diameter_mm: f64, length_mm: f64, loss_factor: f64) -> Segment {
    Segment {
        material: material(choice, loss_factor),
        diameter_m: diameter_mm * 1e-3,
        length_m: length_mm * 1e-3,
    }
}

fn cell_matrix(segments: &[Segment], omega: f64, damping: Damping) -> TransferMatrix {
    segments.iter().fold(TransferMatrix::identity(), |t, s| {
        s.transfer_matrix(omega, damping) * t
    })
}

fn arb_segment() -> impl Strategy<Value = Segment> {
    (0usize..3, 2.0f64..100.0, 1.0f64..200.0).prop_map(|(m, d, l)| segment(m, d, l, 0.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Reciprocity: det T = 1 for any undamped cell. The tolerance is 1e-12 of the size of
    /// the two products whose difference is the determinant: floating point cannot do
    /// better than that, and where the cell's entries are of order one (most of the range)
    /// it is an absolute 1e-12.
    #[test]
    fn determinant_is_one(segments in prop::collection::vec(arb_segment(), 1..6), f_hz in 1.0f64..50_000.0) {
        let t = cell_matrix(&segments, omega_rad_s(f_hz), Damping::None);
        let det = t[(0, 0)] * t[(1, 1)] - t[(0, 1)] * t[(1, 0)];
        let scale = (t[(0, 0)] * t[(1, 1)]).norm() + (t[(0, 1)] * t[(1, 0)]).norm();
        prop_assert!((det - C64::new(1.0, 0.0)).norm() <= 1e-12 * scale.max(1.0),
            "det = {det}, scale {scale}");
    }

    /// The same with damping: reciprocity does not need a real modulus.
    #[test]
    fn determinant_is_one_damped(segments in prop::collection::vec(arb_segment(), 1..5), f_hz in 1.0f64..20_000.0, eta in 0.0f64..0.3) {
        let damped: Vec<Segment> = segments.into_iter().map(|s| Segment { material: Material { loss_factor: eta, ..s.material }, ..s }).collect();
        let t = cell_matrix(&damped, omega_rad_s(f_hz), Damping::Hysteretic);
        let det = t[(0, 0)] * t[(1, 1)] - t[(0, 1)] * t[(1, 0)];
        let scale = (t[(0, 0)] * t[(1, 1)]).norm() + (t[(0, 1)] * t[(1, 0)]).norm();
        prop_assert!((det - C64::new(1.0, 0.0)).norm() <= 1e-12 * scale.max(1.0));
    }

    /// For two segments, tr T / 2 = cos(ka La) cos(kb Lb) - (Za/Zb + Zb/Za)/2 sin sin
    /// (docs/physics.md, section 1), evaluated here from its own formula with num-complex.
    #[test]
    fn two_segment_trace_closed_form(a in arb_segment(), b in arb_segment(), f_hz in 1.0f64..50_000.0, eta in 0.0f64..0.2) {
        let a = Segment { material: Material { loss_factor: eta, ..a.material }, ..a };
        let omega = omega_rad_s(f_hz);
        let t = cell_matrix(&[a.clone(), b.clone()], omega, Damping::Hysteretic);
        let half_trace = (t[(0, 0)] + t[(1, 1)]) * 0.5;
        let wave = |s: &Segment| {
            let e = C64::new(s.material.youngs_modulus_pa, s.material.youngs_modulus_pa * s.material.loss_factor);
            let k = omega * (C64::new(s.material.density_kg_m3, 0.0) / e).sqrt();
            (k * s.length_m, e * s.area_m2() * k)
        };
        let (kla, za) = wave(&a);
        let (klb, zb) = wave(&b);
        let first = kla.cos() * klb.cos();
        let second = (za / zb + zb / za) * 0.5 * kla.sin() * klb.sin();
        let closed = first - second;
        // Both sides round the phases kL at about 1 ulp (different operation orders), and
        // each side amplifies an absolute phase error by its own size: the bound is 1e-12 of
        // that size per radian of phase (and absolute 1e-12 where everything is of order 1).
        let scale = first.norm() + second.norm();
        let phase = kla.norm() + klb.norm();
        prop_assert!((half_trace - closed).norm() <= 1e-12 * scale.max(1.0) * phase.max(1.0),
            "tr/2 = {half_trace}, closed form {closed}");
    }
}

/// A uniform rod, as one segment or cut into two equal ones, has no stop band and no
/// attenuation anywhere (undamped).
#[test]
fn uniform_rod_has_no_stop_band() {
    for (choice, name) in ["aluminium", "steel", "rubber"].iter().enumerate() {
        let rod = segment(choice, 50.0, 100.0, 0.0);
        let half = Segment {
            length_m: 0.05,
            ..rod.clone()
        };
        for cell in [vec![rod.clone()], vec![half.clone(), half.clone()]] {
            let mount = Mount::new("rod", vec![], cell, 3, vec![]).expect("valid");
            let c = mount.continuum_cell(Damping::None);
            let bands = stop_bands(&c, 1.0, 100_000.0);
            assert!(bands.is_empty(), "{name}: spurious stop bands {bands:?}");
            for i in 0..2000 {
                let f = 1.0 + 50.0 * i as f64;
                let mu = propagation_constant(&c.transfer_matrix(omega_rad_s(f)));
                assert!(
                    mu.alpha_np < 1e-6,
                    "{name}: alpha {} at {f} Hz",
                    mu.alpha_np
                );
            }
        }
    }
}

/// The band edges of a two-segment cell, found by the library, against the roots of the
/// closed form |tr T/2| - 1 found here by an independent bisection on real arithmetic.
fn closed_form_edges(a: &Segment, b: &Segment, f_max_hz: f64) -> Vec<f64> {
    let g = |f: f64| {
        let w = omega_rad_s(f);
        let c = |s: &Segment| s.material.wave_speed_m_s();
        let z = |s: &Segment| {
            (s.material.density_kg_m3 * s.material.youngs_modulus_pa).sqrt() * s.area_m2()
        };
        let (pa, pb) = (w * a.length_m / c(a), w * b.length_m / c(b));
        let ratio = 0.5 * (z(a) / z(b) + z(b) / z(a));
        (pa.cos() * pb.cos() - ratio * pa.sin() * pb.sin()).abs() - 1.0
    };
    let mut edges = Vec::new();
    let n = 400_000;
    let mut prev = g(1.0);
    for i in 1..=n {
        let f1 = 1.0 + (f_max_hz - 1.0) * i as f64 / n as f64;
        let f0 = 1.0 + (f_max_hz - 1.0) * (i - 1) as f64 / n as f64;
        let cur = g(f1);
        if (prev > 0.0) != (cur > 0.0) {
            let (mut lo, mut hi) = (f0, f1);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (g(mid) > 0.0) == (g(lo) > 0.0) {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            edges.push(0.5 * (lo + hi));
        }
        prev = cur;
    }
    edges
}

#[test]
fn fig8_stop_band_starts_above_12_khz() {
    let mount =
        mountsim::scene::read_mount(std::path::Path::new("scenes/mounts/fig8-geometric.json"))
            .expect("shipped");
    let cell = mount.continuum_cell(Damping::Hysteretic);
    let bands = stop_bands(&cell, 1.0, 40_000.0);
    let first = bands.first().expect("fig8 has a stop band below 40 kHz");
    // Computed: the first stop band of fig8-geometric runs from 12,219.48 Hz to 35,143.58 Hz
    // (max alpha 1.81 Np per cell, printed below);
    // the paper reports attenuation starting above 12,000 Hz.
    eprintln!(
        "fig8-geometric first stop band: {:.3} - {:.3} Hz, max alpha {:.4} Np",
        first.lower_hz, first.upper_hz, first.max_alpha_np
    );
    assert!(
        first.lower_hz > 12_000.0,
        "first edge {} Hz",
        first.lower_hz
    );

    let edges = closed_form_edges(&mount.cell()[0], &mount.cell()[1], 40_000.0);
    assert_edges_match(&bands, &edges);
}

/// Every band edge found (not the search limits of a band still open there) against the
/// closed-form roots.
fn assert_edges_match(bands: &[StopBand], closed_form: &[f64]) {
    let ours: Vec<f64> = bands
        .iter()
        .flat_map(|b| {
            [
                (!b.lower_open).then_some(b.lower_hz),
                (!b.upper_open).then_some(b.upper_hz),
            ]
        })
        .flatten()
        .collect();
    assert_eq!(
        ours.len(),
        closed_form.len(),
        "ours {ours:?}, closed form {closed_form:?}"
    );
    for (x, y) in ours.iter().zip(closed_form) {
        assert!(
            (x - y).abs() <= 1e-7 * y,
            "edge {x} Hz against closed form {y} Hz"
        );
    }
}

#[test]
fn fig10_edges_match_closed_form_to_1e_7() {
    let mount =
        mountsim::scene::read_mount(std::path::Path::new("scenes/mounts/fig10-material.json"))
            .expect("shipped");
    let bands = stop_bands(&mount.continuum_cell(Damping::Hysteretic), 1.0, 10_000.0);
    let edges = closed_form_edges(&mount.cell()[0], &mount.cell()[1], 10_000.0);
    assert_edges_match(&bands, &edges);
    // The damped attenuation is positive inside each band.
    assert!(bands.iter().all(|b| b.max_alpha_np > 0.1));
}
