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
            // Exact up to the rounding of a sum of n terms, at most (n - 1) u relative.
            let rounding = chain.node_masses_kg().len() as f64 * f64::EPSILON;
            assert!(
                dm <= rounding && dk <= rounding,
                "{name} at {f_max} Hz: mass error {dm}, stiffness error {dk}"
            );
        }
    }
    // The rule's rigid criterion against its closed form: the aluminium of the material
    // mount (kappa L = 2 pi f L / c) is a rigid mass when (kappa L)^2 / 6 is within the
    // budget (eps / 2) eta / N = 1e-4 (eta 0.1, 5 cells): at 600 Hz (3.7e-5), not at 2 kHz
    // (4.1e-4), where it is cut into the fewest elements with (kappa h)^2 / 24 within it.
    let mount = shipped("fig10-material");
    let aluminium = &mount.cell()[0];
    let rubber = &mount.cell()[1];
    let kappa_l =
        |s: &Segment, f: f64| std::f64::consts::TAU * f * s.length_m / s.material.wave_speed_m_s();
    let budget = 0.5 * 0.01 * 0.1 / 5.0;
    assert!((LumpingRule::for_f_max(600.0).dispersion_budget(&mount) / budget - 1.0).abs() < 1e-3);
    for f_max in [600.0, 2_000.0] {
        let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max));
        let expect = |s: &Segment| {
            let kl = kappa_l(s, f_max);
            if kl * kl / 6.0 <= budget {
                SegmentLumping::Rigid
            } else {
                SegmentLumping::Elements((kl / (24.0 * budget).sqrt()).ceil() as usize)
            }
        };
        assert_eq!(
            lumping.cell,
            vec![expect(aluminium), expect(rubber)],
            "{f_max} Hz"
        );
    }
    assert_eq!(
        MountLumping::automatic(&mount, &LumpingRule::for_f_max(600.0)).cell[0],
        SegmentLumping::Rigid
    );
    assert!(matches!(
        MountLumping::automatic(&mount, &LumpingRule::for_f_max(2_000.0)).cell[0],
        SegmentLumping::Elements(_)
    ));
}

/// Every mount file in scenes/mounts/.
fn every_shipped_mount() -> Vec<(String, Mount)> {
    let mut names: Vec<String> = std::fs::read_dir("scenes/mounts")
        .expect("scenes/mounts")
        .filter_map(|e| {
            let p = e.expect("entry").path();
            (p.extension()? == "json").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|n| (n.clone(), shipped(&n)))
        .collect()
}

/// The free-end acceleration transmissibility magnitude `|T| = |1 / T22|` of a transfer
/// matrix.
fn free_end_tr(t: &mountsim::tmm::TransferMatrix, w: f64) -> f64 {
    transmissibility(t, TransmissibilityKind::Acceleration, EndCondition::Free, w).norm()
}

/// The lumping rule's promise (docs/physics.md section 3), for every shipped mount
/// (hysteretic and viscoelastic rubber, each with its own `E*(omega)`, periodic with 2 to 5
/// cells, plain, geometric, aluminium, the designed one), for f_max = 600 Hz (the highest
/// order frequency of the standard scenes) and 2 kHz, against the continuum transfer matrix:
/// - the band edges of the undamped cell below f_max within 1 %;
/// - the free-end acceleration transmissibility of the whole mount, as the relative error
///   of its magnitude `| |T_chain| - |T| | / |T|`, within 1 % at 1000 frequencies in every
///   band between the edges (and at the edges) from 1 Hz to f_max. There is no floor deep
///   in a stop band: -60 dB must be met to 1 % of itself, as 0 dB.
#[test]
fn every_shipped_mount_lumped_by_the_rule_meets_one_percent_below_f_max() {
    let mut report = Vec::new();
    for (name, mount) in every_shipped_mount() {
        for f_max in [600.0, 2_000.0] {
            let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max));
            let cell = LumpedChain::of_cell(&mount, &lumping).expect("valid lumping");
            let chain = LumpedChain::of_mount(&mount, &lumping).expect("valid lumping");
            let exact = edges_below(
                &stop_bands(&mount.continuum_cell(Damping::None), 1.0, f_max),
                f_max,
            );
            let approx = edges_below(
                &stop_bands(&cell.as_cell(Damping::None), 1.0, 1.3 * f_max),
                1.3 * f_max,
            );
            assert!(
                approx.len() >= exact.len(),
                "{name} at {f_max} Hz: lumped edges {approx:?}, continuum {exact:?}"
            );
            let edge_error = exact
                .iter()
                .zip(&approx)
                .map(|(e, a)| ((a - e) / e).abs())
                .fold(0.0, f64::max);
            let mut bounds = vec![1.0];
            bounds.extend(&exact);
            bounds.push(f_max);
            let mut per_band = Vec::new();
            for b in bounds.windows(2) {
                let mut worst = (0.0f64, 0.0, 0.0);
                for i in 0..=1000 {
                    let f = b[0] + (b[1] - b[0]) * i as f64 / 1000.0;
                    let w = omega_rad_s(f);
                    let c = free_end_tr(&mount.transfer_matrix(w, Damping::Hysteretic), w);
                    let l = free_end_tr(&chain.transfer_matrix(w, Damping::Hysteretic), w);
                    let e = (l - c).abs() / c;
                    if e > worst.0 {
                        worst = (e, f, 20.0 * c.log10());
                    }
                }
                assert!(
                    worst.0 < 0.01,
                    "{name} at f_max {f_max} Hz: |T| off by {:.3e} at {:.1} Hz ({:.1} dB), band {:.0}-{:.0} Hz",
                    worst.0,
                    worst.1,
                    worst.2,
                    b[0],
                    b[1]
                );
                per_band.push(format!(
                    "{:.0}-{:.0} Hz {:.2e} (at {:.0} Hz, {:.0} dB)",
                    b[0], b[1], worst.0, worst.1, worst.2
                ));
            }
            assert!(
                edge_error < 0.01,
                "{name} at {f_max} Hz: edges off by {edge_error}"
            );
            let counts: Vec<String> = lumping.cell.iter().map(|l| l.to_string()).collect();
            report.push(format!(
                "{name}, f_max {f_max} Hz: cell [{}], {} nodes, edges {edge_error:.2e}; |T| per band: {}",
                counts.join(", "),
                chain.node_masses_kg().len(),
                per_band.join("; ")
            ));
        }
    }
    eprintln!("{}", report.join("\n"));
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
