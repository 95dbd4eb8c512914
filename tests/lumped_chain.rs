//! Level 2 of the validation ladder: the lumped chain against the continuum, and the finite
//! mount's transmissibility against closed forms.

use std::path::Path;

use mountsim::prelude::*;
use mountsim::tmm::{omega_rad_s, C64};

fn shipped(name: &str) -> Mount {
    mountsim::scene::read_mount(Path::new(&format!("scenes/mounts/{name}.json")))
        .expect("shipped mount")
}

fn edges_below(bands: &[StopBand], f_max_hz: f64) -> Vec<f64> {
    bands
        .iter()
        .flat_map(|b| [b.lower_hz, b.upper_hz])
        .filter(|&f| f < f_max_hz)
        .collect()
}

/// The worst relative error of the lumped chain's band edges below f_max against the
/// continuum's, for the chain derived for f_max.
fn worst_edge_error(mount: &Mount, f_max_hz: f64) -> (f64, usize) {
    let continuum = stop_bands(&mount.continuum_cell(Damping::None), 1.0, f_max_hz);
    let lumping = MountLumping::automatic(mount, &LumpingRule::for_f_max(f_max_hz));
    let chain = LumpedChain::of_cell(mount, &lumping).expect("valid lumping");
    let lumped = stop_bands(&chain.as_cell(Damping::None), 1.0, 1.3 * f_max_hz);
    let exact = edges_below(&continuum, f_max_hz);
    let approx = edges_below(&lumped, 1.3 * f_max_hz);
    assert!(
        approx.len() >= exact.len(),
        "lumped edges {approx:?}, continuum {exact:?}"
    );
    let worst = exact
        .iter()
        .zip(&approx)
        .map(|(e, a)| ((a - e) / e).abs())
        .fold(0.0, f64::max);
    (worst, exact.len())
}

#[test]
fn fig10_lumped_edges_within_one_percent_below_2_khz_and_converge() {
    let mount = shipped("fig10-material");
    let (e2, n2) = worst_edge_error(&mount, 2_000.0);
    let (e4, n4) = worst_edge_error(&mount, 4_000.0);
    let (e8, _) = worst_edge_error(&mount, 8_000.0);
    eprintln!("worst band-edge error below f_max: 2 kHz {e2:.2e} ({n2} edges), 4 kHz {e4:.2e} ({n4} edges), 8 kHz {e8:.2e}");
    assert!(n2 >= 2, "the fig10 cell has a stop band below 2 kHz");
    assert!(e2 < 0.01, "lumped edges off by {e2}");
    // The same edges (those below 2 kHz) get closer as the chain is refined for higher f_max.
    let low_edges = |f_max: f64| {
        let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max));
        let chain = LumpedChain::of_cell(&mount, &lumping).expect("valid");
        edges_below(
            &stop_bands(&chain.as_cell(Damping::None), 1.0, 2_600.0),
            2_600.0,
        )
    };
    let exact = edges_below(
        &stop_bands(&mount.continuum_cell(Damping::None), 1.0, 2_000.0),
        2_000.0,
    );
    let err = |approx: Vec<f64>| {
        exact
            .iter()
            .zip(&approx)
            .map(|(e, a)| ((a - e) / e).abs())
            .fold(0.0, f64::max)
    };
    let (a, b, c) = (
        err(low_edges(2_000.0)),
        err(low_edges(4_000.0)),
        err(low_edges(8_000.0)),
    );
    eprintln!("error of the edges below 2 kHz: f_max 2 kHz {a:.2e}, 4 kHz {b:.2e}, 8 kHz {c:.2e}");
    assert!(b < a && c < b, "errors {a} {b} {c} do not shrink");
}

#[test]
fn chain_keeps_total_mass_and_static_stiffness_exactly() {
    for name in [
        "fig8-geometric",
        "fig9-geometric",
        "fig10-material",
        "plain-rubber",
        "plain-aluminium",
    ] {
        let mount = shipped(name);
        for f_max in [500.0, 2_000.0, 20_000.0] {
            let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max));
            let chain = LumpedChain::of_mount(&mount, &lumping).expect("valid");
            let dm = (chain.mass_kg() - mount.mass_kg()).abs() / mount.mass_kg();
            let dk = (chain.static_stiffness_n_m() - mount.static_stiffness_n_m()).abs()
                / mount.static_stiffness_n_m();
            assert!(
                dm < 1e-13 && dk < 1e-13,
                "{name} at {f_max} Hz: mass error {dm}, stiffness error {dk}"
            );
        }
    }
    // The aluminium of the material mount is a rigid mass at 2 kHz (its first internal
    // resonance is ~126 kHz), the rubber is cut into elements.
    let lumping =
        MountLumping::automatic(&shipped("fig10-material"), &LumpingRule::for_f_max(2_000.0));
    assert_eq!(lumping.cell[0], SegmentLumping::Rigid);
    assert!(matches!(lumping.cell[1], SegmentLumping::Elements(n) if n >= 8));
}

#[test]
fn n_cells_of_the_chain_are_the_cell_matrix_to_the_n() {
    let mount = shipped("fig10-material");
    let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(3_000.0));
    let cell = LumpedChain::of_cell(&mount, &lumping).expect("valid");
    let whole = LumpedChain::of_mount(&mount, &lumping).expect("valid");
    for f in [50.0, 700.0, 2_500.0] {
        let w = omega_rad_s(f);
        let tc = cell.transfer_matrix(w, Damping::Hysteretic);
        let t5 = tc * tc * tc * tc * tc;
        let tw = whole.transfer_matrix(w, Damping::Hysteretic);
        let scale = t5.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let diff = (t5 - tw).iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!(diff <= 1e-12 * scale, "at {f} Hz: {diff} of {scale}");
    }
}

/// A uniform rod on a base, carrying a tip mass M: its first resonance solves
/// beta tan beta = m_rod / M with beta = omega L / c (the classical closed form). The
/// acceleration transmissibility with `--end mass:M` must peak there, and so must the force
/// transmissibility of the same rod under a top mass M.
#[test]
fn tip_mass_resonance_matches_beta_tan_beta() {
    let rubber = Material::builtin("rubber").expect("built-in").undamped();
    let rod = Segment {
        material: rubber,
        diameter_m: 0.043,
        length_m: 0.075,
    };
    let mount = Mount::new("rod", vec![], vec![rod.clone()], 1, vec![]).expect("valid");
    let m_rod = rod.mass_kg();
    let tip = 2.0 * m_rod;
    // beta tan beta = m/M by bisection on (0, pi/2).
    let ratio = m_rod / tip;
    let (mut lo, mut hi) = (1e-9, std::f64::consts::FRAC_PI_2 - 1e-12);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid * mid.tan() < ratio {
            lo = mid
        } else {
            hi = mid
        }
    }
    let f_exact =
        0.5 * (lo + hi) * rod.material.wave_speed_m_s() / rod.length_m / std::f64::consts::TAU;
    for kind in [
        TransmissibilityKind::Acceleration,
        TransmissibilityKind::Force,
    ] {
        // The undamped transmissibility's denominator changes sign at the resonance.
        let denominator = |f: f64| {
            let w = omega_rad_s(f);
            1.0 / transmissibility(
                &mount.transfer_matrix(w, Damping::None),
                kind,
                EndCondition::Mass { mass_kg: tip },
                w,
            )
            .re
        };
        let (mut a, mut b) = (0.5 * f_exact, 1.5 * f_exact);
        assert!(denominator(a) * denominator(b) < 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if denominator(mid) * denominator(a) > 0.0 {
                a = mid
            } else {
                b = mid
            }
        }
        let f_found = 0.5 * (a + b);
        assert!(
            (f_found - f_exact).abs() < 1e-9 * f_exact,
            "{kind:?}: {f_found} Hz against {f_exact} Hz"
        );
    }
}

/// A single massless spring with a mass: the lumped element `S(k)` gives exactly
/// `k* / (k* - M omega^2)`, damped or not.
#[test]
fn spring_mass_transmissibility_closed_form() {
    let k = C64::new(4.0e4, 4.0e3);
    let t = mountsim::tmm::spring(k);
    for f in [1.0, 5.0, 10.0, 40.0] {
        let w = omega_rad_s(f);
        let m = 10.0;
        let expect = k / (k - m * w * w);
        for kind in [
            TransmissibilityKind::Acceleration,
            TransmissibilityKind::Force,
        ] {
            let tr = transmissibility(&t, kind, EndCondition::Mass { mass_kg: m }, w);
            assert!(
                (tr - expect).norm() < 1e-12 * expect.norm(),
                "{kind:?} at {f} Hz"
            );
        }
    }
}

/// In a stop band, each further cell divides the transmissibility by |lambda| = e^alpha:
/// ln TR(N) - ln TR(N+1) tends to alpha per cell (the subdominant wave dies as e^-2N alpha).
#[test]
fn transmissibility_falls_by_alpha_per_cell_in_a_stop_band() {
    let mount = shipped("fig10-material");
    let cell = mount.continuum_cell(Damping::Hysteretic);
    let band = stop_bands(&cell, 1.0, 5_000.0)[0];
    let f = 0.5 * (band.lower_hz + band.upper_hz);
    let w = omega_rad_s(f);
    let alpha = propagation_constant(&cell.transfer_matrix(w)).alpha_np;
    let ln_tr = |n: usize| {
        let m = mount.with_cells(n).expect("valid");
        transmissibility(
            &m.transfer_matrix(w, Damping::Hysteretic),
            TransmissibilityKind::Acceleration,
            EndCondition::Free,
            w,
        )
        .norm()
        .ln()
    };
    for n in 2..8 {
        let drop = ln_tr(n) - ln_tr(n + 1);
        assert!(
            (drop - alpha).abs() < 0.01 * alpha,
            "cells {n}->{}: drop {drop} Np against alpha {alpha} Np at {f:.1} Hz",
            n + 1
        );
    }
    // And over the whole mount of 5 cells, TR is within a constant of e^(-5 alpha).
    let total = ln_tr(1) - ln_tr(5);
    assert!(
        (total - 4.0 * alpha).abs() < 0.05 * 4.0 * alpha,
        "drop 1->5 cells {total} against {}",
        4.0 * alpha
    );
}
