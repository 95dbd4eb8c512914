//! Disordered mounts (`mountsim::disorder`, `mountsim disorder`): the periodic limit, the
//! localisation of the pass bands, the weak-disorder formula, reproducibility and bad
//! arguments. On the shipped fig10-material mount, whose first stop band is 457.385 to
//! 1506.107 Hz.

use std::path::Path;

mod common;

use common::mountsim;

use mountsim::disorder::{
    ensemble, localisation_factor, weak_disorder_localisation, Disorder, Distribution, Ensemble,
    EnsembleParameters, FrequencyGrid, Realisation, RelativeDeviation,
};
use mountsim::prelude::*;
use mountsim::tmm::{omega_rad_s, propagation_constant, C64};

fn fig10() -> Mount {
    mountsim::scene::read_mount(Path::new("scenes/mounts/fig10-material.json")).expect("shipped")
}

fn fig10_viscoelastic() -> Mount {
    mountsim::scene::read_mount(Path::new("scenes/mounts/fig10-material-ve.json")).expect("shipped")
}

fn run_ensemble(
    mount: &Mount,
    disorder: &Disorder,
    grid: &FrequencyGrid,
    samples: usize,
    damping: Damping,
) -> Ensemble {
    let parameters = EnsembleParameters {
        samples,
        damping,
        ..EnsembleParameters::default()
    };
    ensemble(mount, disorder, grid, &parameters, None).expect("valid ensemble")
}

fn db(tr: C64) -> f64 {
    20.0 * tr.norm().log10()
}

/// `S = 1 + sum over cells k and segments j of |d ln|T22| / d ln L_kj|`: how much the
/// periodic mount's `T22` moves when one segment's phase `k L` moves, summed over every
/// segment of every cell. A relative rounding `delta` in each segment's `(sin kL, cos kL)`
/// changes `ln |TR|` by at most about `delta S`: large at the finite mount's resonances and
/// edge modes (unbounded without damping), in narrow pass bands and at band edges.
fn phase_sensitivity(mount: &Mount, omega: f64, damping: Damping) -> f64 {
    const STEP: f64 = 1e-6;
    let ln_t22 = |k: usize, j: usize, d: f64| {
        let mut t = TransferMatrix::identity();
        for cell in 0..mount.cells() {
            for (i, segment) in mount.cell().iter().enumerate() {
                let segment = if (cell, i) == (k, j) {
                    RelativeDeviation {
                        length: d,
                        ..RelativeDeviation::default()
                    }
                    .apply(segment)
                } else {
                    segment.clone()
                };
                t = segment.transfer_matrix(omega, damping) * t;
            }
        }
        t[(1, 1)].norm().ln()
    };
    let mut sensitivity = 1.0;
    for k in 0..mount.cells() {
        for j in 0..mount.cell().len() {
            sensitivity += ((ln_t22(k, j, STEP) - ln_t22(k, j, -STEP)) / (2.0 * STEP)).abs();
        }
    }
    sensitivity
}

/// `S_alpha = sum over the cell's segments j of |d alpha / d ln L_j|`, Np: how much the
/// periodic attenuation moves with one segment's phase (large near band edges, where the
/// eigenvalues of the cell are nearly degenerate).
fn alpha_sensitivity(mount: &Mount, omega: f64, damping: Damping) -> f64 {
    const STEP: f64 = 1e-6;
    let alpha = |j: usize, d: f64| {
        let t = mount
            .cell()
            .iter()
            .enumerate()
            .fold(TransferMatrix::identity(), |t, (i, s)| {
                let s = if i == j {
                    RelativeDeviation {
                        length: d,
                        ..RelativeDeviation::default()
                    }
                    .apply(s)
                } else {
                    s.clone()
                };
                s.transfer_matrix(omega, damping) * t
            });
        propagation_constant(&t).alpha_np
    };
    (0..mount.cell().len())
        .map(|j| ((alpha(j, STEP) - alpha(j, -STEP)) / (2.0 * STEP)).abs())
        .sum()
}

/// (a) Without disorder a sample is the periodic mount: its transfer matrix bit for bit
/// (same operations as `Mount::transfer_matrix`), and the ensemble's every statistic the
/// periodic transmissibility.
///
/// The ensemble evaluates `sin kL`, `cos kL` by a frequency recurrence (at most 10 rotations
/// from a directly evaluated seed, each a few roundings) and carries `T e2` instead of the
/// full product, so it cannot be bit for bit. Its rounding is a relative error of a few
/// tens of `eps` in each segment's `(sin kL, cos kL)` and impedance, which moves `ln |TR|`
/// by about that times the phase sensitivity `S` of [`phase_sensitivity`]: the tolerance on
/// `ln |TR|` is `64 eps S` (measured: at most `15 eps S`, damped or not; 3e-14 relative
/// with the default hysteretic damping, 4e-12 undamped at the edge of the narrow pass band
/// at 4518 Hz). The localisation factor starts at the first cell's dominant eigenvector, so
/// every cell multiplies it by `lambda` and `gamma = ln |lambda| = alpha` to rounding: the
/// tolerance is `1e-12 alpha` (the rounding of `ln |lambda|`) plus `64 eps (1 + S_alpha)`
/// Np, the same rounding of the segments' phases moving `alpha` by [`alpha_sensitivity`]
/// (which matters only at the band edges: 3e-12 relative at 4518 Hz undamped).
#[test]
fn without_disorder_every_sample_is_the_periodic_mount() {
    let mount = fig10().with_cells(10).expect("valid");
    for disorder in [
        Disorder::none(),
        Disorder::new(0.0, Distribution::Uniform, 99).expect("valid"),
    ] {
        for sample in [0, 1, 17] {
            let realisation = Realisation::draw(&mount, &disorder, sample);
            for f in [10.0, 300.0, 457.0, 1000.0, 1550.0, 4000.0] {
                let w = omega_rad_s(f);
                for damping in [Damping::None, Damping::Hysteretic] {
                    assert_eq!(
                        realisation.transfer_matrix(w, damping),
                        mount.transfer_matrix(w, damping),
                        "sample {sample} at {f} Hz"
                    );
                }
            }
        }
    }

    let grid = FrequencyGrid::linear(10.0, 5000.0, 2000).expect("valid");
    let db_per_neper = 20.0 * std::f64::consts::LOG10_E;
    for damping in [Damping::Hysteretic, Damping::None] {
        let e = run_ensemble(&mount, &Disorder::none(), &grid, 50, damping);
        assert_eq!(e.points.len(), 2000);
        let (mut worst_relative, mut worst_in_s) = (0.0f64, 0.0f64);
        let (mut worst_gamma, mut worst_gamma_relative) = (0.0f64, 0.0f64);
        for p in &e.points {
            let sensitivity = phase_sensitivity(&mount, omega_rad_s(p.frequency_hz), damping);
            let tolerance_db = db_per_neper * 64.0 * f64::EPSILON * sensitivity;
            for (name, value) in [
                ("min", p.min_db),
                ("max", p.max_db),
                ("p5", p.p5_db),
                ("median", p.median_db),
                ("p95", p.p95_db),
                ("mean", p.mean_db),
                ("mean |TR|", p.mean_magnitude_db),
            ] {
                let error = (value - p.periodic_db).abs();
                worst_relative = worst_relative.max(error / db_per_neper);
                worst_in_s = worst_in_s.max(error / db_per_neper / (f64::EPSILON * sensitivity));
                assert!(
                    error <= tolerance_db,
                    "{damping:?}, {} Hz: {name} {value} dB against {} dB (S = {sensitivity})",
                    p.frequency_hz,
                    p.periodic_db
                );
            }
            let error = (p.localisation_np - p.periodic_alpha_np).abs();
            let s_alpha = alpha_sensitivity(&mount, omega_rad_s(p.frequency_hz), damping);
            let allowed = 1e-12 * p.periodic_alpha_np + 64.0 * f64::EPSILON * (1.0 + s_alpha);
            worst_gamma = worst_gamma.max(error / allowed);
            if p.periodic_alpha_np > 1e-6 {
                worst_gamma_relative = worst_gamma_relative.max(error / p.periodic_alpha_np);
            }
            assert!(
                error <= allowed,
                "{damping:?}, {} Hz: gamma {} against alpha {}",
                p.frequency_hz,
                p.localisation_np,
                p.periodic_alpha_np
            );
            assert!(p.localisation_error_np <= allowed, "{p:?}");
        }
        eprintln!(
            "{damping:?}: worst |TR| error {worst_relative:e} relative ({worst_in_s:.1} eps S), \
             worst gamma error {worst_gamma:.3} of its tolerance, \
             {worst_gamma_relative:e} relative where alpha > 1e-6"
        );
    }
}

fn undamped(cell: &[Segment]) -> Vec<Segment> {
    cell.iter()
        .map(|s| Segment {
            material: s.material.undamped(),
            ..s.clone()
        })
        .collect()
}

/// (b) Disorder localises the pass bands: without damping the periodic alpha is 0 there, and
/// gamma (10^4 samples of 10 cells: a chain of M = 10^5 cells) is positive by more than 3
/// standard errors at every pass-band frequency where such a chain can resolve it, for
/// sigma = 0.02, 0.05 and 0.1; and it grows with sigma by more than 3 combined standard
/// errors at each of them.
///
/// Resolvable: the relative standard error of a chain's gamma is about
/// `sqrt(2 / (gamma M))` (the variance of `ln |v|` grows by `2 gamma` per cell in weak
/// disorder), so the test takes the pass-band frequencies where the weak-disorder estimate
/// gives `sqrt(gamma_f M / 2) >= 8`: a 5-standard-error margin on the 3 asserted. Long
/// waves scatter little (gamma falls as f^2), so at sigma = 0.02 that leaves out the
/// first pass band below 290 Hz, at sigma = 0.1 below 70 Hz.
#[test]
fn localisation_is_positive_in_pass_bands_and_grows_with_sigma() {
    let mount = fig10().with_cells(10).expect("valid");
    let cell = undamped(mount.cell());
    let grid = FrequencyGrid::linear(10.0, 1700.0, 170).expect("valid");
    let chain_cells = 10_000.0 * 10.0;
    let mut resolved_by_smaller_sigma: Option<Vec<usize>> = None;
    let mut previous: Option<(f64, Ensemble)> = None;
    for sigma in [0.02, 0.05, 0.1] {
        let disorder = Disorder::new(sigma, Distribution::Normal, 1).expect("valid");
        let e = run_ensemble(&mount, &disorder, &grid, 10_000, Damping::None);
        let resolved: Vec<usize> = (0..grid.points())
            .filter(|&i| {
                let w = omega_rad_s(grid.frequency_hz(i));
                weak_disorder_localisation(&cell, sigma, w)
                    .is_some_and(|g| (g * chain_cells / 2.0).sqrt() >= 8.0)
            })
            .collect();
        // Both pass bands below 1700 Hz (10-457 Hz, 1506-1643 Hz) are represented.
        assert!(
            resolved.len() >= 30,
            "sigma {sigma}: {} points",
            resolved.len()
        );
        assert!(resolved.iter().any(|&i| grid.frequency_hz(i) > 1506.0));
        let mut weakest = f64::INFINITY;
        for &i in &resolved {
            let p = &e.points[i];
            assert!(
                p.periodic_alpha_np < 1e-9,
                "{} Hz is in a pass band",
                p.frequency_hz
            );
            let ratio = p.localisation_np / p.localisation_error_np;
            weakest = weakest.min(ratio);
            assert!(
                ratio > 3.0,
                "sigma {sigma}, {} Hz: gamma {} +- {}",
                p.frequency_hz,
                p.localisation_np,
                p.localisation_error_np
            );
        }
        eprintln!(
            "sigma {sigma}: {} pass-band points from {} Hz, gamma / standard error >= {weakest:.1}",
            resolved.len(),
            grid.frequency_hz(resolved[0])
        );
        if let (Some((s1, e1)), Some(points)) = (&previous, &resolved_by_smaller_sigma) {
            for &i in points {
                let (p, q) = (&e1.points[i], &e.points[i]);
                let combined = p.localisation_error_np.hypot(q.localisation_error_np);
                assert!(
                    q.localisation_np - p.localisation_np > 3.0 * combined,
                    "{} Hz: gamma {} at sigma {s1}, {} at sigma {sigma}",
                    p.frequency_hz,
                    p.localisation_np,
                    q.localisation_np
                );
            }
        }
        resolved_by_smaller_sigma = Some(resolved);
        previous = Some((sigma, e));
    }
}

/// (c) Weak disorder: the localisation factor of a long undamped chain against the
/// second-order formula `gamma = (sigma^2 / 2) sum_j |(P_j)_12|^2`, `P_j = D^-1 Q^-1 dT_j Q`
/// (module `mountsim::disorder`; for the Anderson model it is Thouless's
/// `<eps^2> / (8 sin^2 beta)`, D. J. Thouless, J. Phys. C 5, 77 (1972); perturbation
/// results of this kind for mono-coupled nearly periodic structures: M. P. Castanier and
/// C. Pierre, J. Sound Vib. 183(3), 493-515 (1995)).
///
/// sigma = 0.03, a chain of 10^6 cells, at six first-pass-band frequencies whose phase
/// `beta` is away from the band edges (`0.3 < beta < pi - 0.3`) and from the band centre
/// (`|beta - pi/2| > 0.3`), where the formula fails. The tolerance is the sum of
/// - 3 standard errors (batch means of 20 batches of 5 10^4 cells; 0.7-5 % here);
/// - the next order of the expansion: odd moments of the symmetric deviations vanish, so the
///   correction is of relative order `eps^2`, `eps^2 = sigma^2 sum_j |(P_j)_12|^2 =
///   2 gamma` the per-cell scattering strength, over `|sin 2 beta|` from the non-uniform
///   phase distribution it comes from (that is what diverges at the band centre): allowed
///   `gamma_f * 2 gamma_f / |sin 2 beta|`, 0.1-3 % here.
///
/// The ends of the finite chain add nothing measurable: the chain measures its growth in
/// its first cell's eigenbasis, an O(sigma) perturbation of the periodic cell's in which
/// the formula is derived, so the two norms differ by O(sigma) in `ln` at the chain's end:
/// O(sigma) / M = 3e-8 Np per cell, below 0.01 % of gamma here. The test also passes at
/// sigma = 0.02 (measured: within 1.5 standard errors everywhere); at sigma = 0.05 the
/// next-order term shows (-7 % at 430 Hz, beta = 2.49, where gamma_f = 0.08).
#[test]
fn weak_disorder_localisation_agrees_with_the_second_order_formula() {
    use rayon::prelude::*;
    const CELLS: usize = 1_000_000;
    let sigma = 0.03;
    let disorder = Disorder::new(sigma, Distribution::Normal, 5).expect("valid");
    let cell = undamped(fig10().cell());
    let frequencies = [120.0, 160.0, 200.0, 240.0, 380.0, 410.0];
    let results: Vec<_> = frequencies
        .par_iter()
        .map(|&f| {
            let w = omega_rad_s(f);
            let chain = localisation_factor(&cell, &disorder, w, CELLS, Damping::None)
                .expect("valid chain");
            let formula = weak_disorder_localisation(&cell, sigma, w).expect("pass band");
            (f, w, chain, formula)
        })
        .collect();
    for (f, w, chain, formula) in results {
        let t = cell.iter().fold(TransferMatrix::identity(), |t, s| {
            s.transfer_matrix(w, Damping::None) * t
        });
        let beta = propagation_constant(&t).beta_rad;
        assert!(
            beta > 0.3 && beta < std::f64::consts::PI - 0.3,
            "{f} Hz: beta {beta}"
        );
        assert!(
            (beta - std::f64::consts::FRAC_PI_2).abs() > 0.3,
            "{f} Hz: beta {beta}"
        );
        let statistical = 3.0 * chain.standard_error_np;
        let next_order = formula * 2.0 * formula / (2.0 * beta).sin().abs();
        let tolerance = statistical + next_order;
        let error = chain.factor_np - formula;
        eprintln!(
            "{f} Hz, beta {beta:.3}: gamma {:.5e} +- {:.2e}, formula {formula:.5e}, error {:+.2} % \
             ({:+.2} standard errors), tolerance {:.2} % (3 se {:.2} %, next order {:.2} %)",
            chain.factor_np,
            chain.standard_error_np,
            100.0 * error / formula,
            error / chain.standard_error_np,
            100.0 * tolerance / formula,
            100.0 * statistical / formula,
            100.0 * next_order / formula
        );
        assert!(
            error.abs() <= tolerance,
            "{f} Hz: gamma {} against the formula's {formula} (tolerance {tolerance})",
            chain.factor_np
        );
    }
}

/// (d) Runs reproduce: the same seed gives the same ensemble, bit for bit, on one thread or
/// two; another seed gives another.
#[test]
fn the_same_seed_reproduces_the_ensemble_and_another_does_not() {
    let mount = fig10();
    let grid = FrequencyGrid::linear(10.0, 5000.0, 300).expect("valid");
    let disorder = Disorder::new(0.05, Distribution::Uniform, 42).expect("valid");
    let on_threads = |threads: usize, disorder: &Disorder| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
            .install(|| run_ensemble(&mount, disorder, &grid, 500, Damping::Hysteretic))
    };
    let first = on_threads(2, &disorder);
    assert_eq!(first, on_threads(2, &disorder));
    assert_eq!(first, on_threads(1, &disorder));
    let other = Disorder::new(0.05, Distribution::Uniform, 43).expect("valid");
    let second = on_threads(2, &other);
    let differing = first
        .points
        .iter()
        .zip(&second.points)
        .filter(|(a, b)| a.median_db != b.median_db && a.localisation_np != b.localisation_np)
        .count();
    assert!(differing > 290, "only {differing} of 300 points differ");
}

/// (d) Sample `i` is the same whatever the number of samples: the ensemble of 1 sample is
/// sample 0 evaluated directly, at every frequency (which also checks the frequency
/// recurrence against direct evaluation with disorder, to 1e-12 relative in `|TR|`); the
/// ensemble of 7 has the order statistics of samples 0-6 evaluated directly; and the
/// localisation chain of one sample is `localisation_factor`'s chain of its cells.
#[test]
fn sample_i_does_not_depend_on_the_number_of_samples() {
    let mount = fig10().with_cells(10).expect("valid");
    let grid = FrequencyGrid::linear(10.0, 5000.0, 2000).expect("valid");
    let disorder = Disorder::new(0.05, Distribution::Normal, 3).expect("valid");
    let tolerance_db = 20.0 * (1.0 + 1e-12f64).log10();

    let one = run_ensemble(&mount, &disorder, &grid, 1, Damping::Hysteretic);
    let sample0 = Realisation::draw(&mount, &disorder, 0);
    let mut worst = 0.0f64;
    for p in &one.points {
        let direct = db(sample0.transmissibility(omega_rad_s(p.frequency_hz), Damping::Hysteretic));
        assert_eq!(p.min_db, p.max_db);
        worst = worst.max((p.median_db - direct).abs());
        assert!(
            (p.median_db - direct).abs() <= tolerance_db,
            "{} Hz: {} against {direct}",
            p.frequency_hz,
            p.median_db
        );
    }
    eprintln!("one sample against direct evaluation: worst {worst:e} dB");

    let seven = run_ensemble(&mount, &disorder, &grid, 7, Damping::Hysteretic);
    let samples: Vec<Realisation> = (0..7)
        .map(|i| Realisation::draw(&mount, &disorder, i))
        .collect();
    for p in seven.points.iter().step_by(37) {
        let w = omega_rad_s(p.frequency_hz);
        let mut direct: Vec<f64> = samples
            .iter()
            .map(|s| db(s.transmissibility(w, Damping::Hysteretic)))
            .collect();
        direct.sort_by(f64::total_cmp);
        for (name, ensemble_db, direct_db) in [
            ("min", p.min_db, direct[0]),
            ("median", p.median_db, direct[3]),
            ("max", p.max_db, direct[6]),
        ] {
            assert!(
                (ensemble_db - direct_db).abs() <= tolerance_db,
                "{} Hz: {name} {ensemble_db} against {direct_db}",
                p.frequency_hz
            );
        }
    }

    for &i in &[40, 400, 1200] {
        let p = &one.points[i];
        let chain = localisation_factor(
            mount.cell(),
            &disorder,
            omega_rad_s(p.frequency_hz),
            10,
            Damping::Hysteretic,
        )
        .expect("valid chain");
        assert!(
            (chain.factor_np - p.localisation_np).abs() <= 1e-12 * chain.factor_np,
            "{} Hz: {} against {}",
            p.frequency_hz,
            chain.factor_np,
            p.localisation_np
        );
    }
}

/// (f) Viscoelastic rubber (a Prony series, `E*(omega)` of its law at each frequency):
/// without disorder every statistic of the ensemble is the periodic mount's transmissibility
/// as `frf` computes it (`Mount::transfer_matrix`, the law evaluated per segment and
/// frequency, then `tmm::transmissibility`), and the localisation factor is the attenuation
/// `bands` computes (`band_structure_into` on the continuum cell with the same law), with
/// the loss (hysteretic) and with its storage modulus alone (none), at 500 frequencies from
/// 10 Hz to 5 kHz on the 10-cell fig10 mount. Tolerances as in (a): `64 eps S` on
/// `ln |TR|`, `1e-12 alpha + 64 eps (1 + S_alpha)` on gamma.
#[test]
fn viscoelastic_ensemble_without_disorder_is_the_periodic_mount() {
    use mountsim::tmm::{
        band_structure_into, transmissibility, EndCondition, TransmissibilityKind,
    };
    let mount = fig10_viscoelastic().with_cells(10).expect("valid");
    assert!(mount.cell().iter().any(|s| s.material.is_viscoelastic()));
    let grid = FrequencyGrid::linear(10.0, 5000.0, 500).expect("valid");
    let db_per_neper = 20.0 * std::f64::consts::LOG10_E;
    for damping in [Damping::Hysteretic, Damping::None] {
        let e = run_ensemble(&mount, &Disorder::none(), &grid, 20, damping);
        let mut bands = Vec::new();
        band_structure_into(
            &mount.continuum_cell(damping),
            &grid.frequencies_hz(),
            &mut bands,
        );
        let (mut worst_in_s, mut worst_gamma) = (0.0f64, 0.0f64);
        for (p, mu) in e.points.iter().zip(&bands) {
            let w = omega_rad_s(p.frequency_hz);
            let frf = db(transmissibility(
                &mount.transfer_matrix(w, damping),
                TransmissibilityKind::Acceleration,
                EndCondition::Free,
                w,
            ));
            let sensitivity = phase_sensitivity(&mount, w, damping);
            let tolerance_db = db_per_neper * 64.0 * f64::EPSILON * sensitivity;
            for (name, value) in [
                ("min", p.min_db),
                ("max", p.max_db),
                ("median", p.median_db),
                ("mean", p.mean_db),
                ("mean |TR|", p.mean_magnitude_db),
            ] {
                let error = (value - frf).abs();
                worst_in_s = worst_in_s.max(error / db_per_neper / (f64::EPSILON * sensitivity));
                assert!(
                    error <= tolerance_db,
                    "{damping:?}, {} Hz: {name} {value} dB against frf {frf} dB (S = {sensitivity})",
                    p.frequency_hz
                );
            }
            let error = (p.localisation_np - mu.alpha_np).abs();
            let s_alpha = alpha_sensitivity(&mount, w, damping);
            let allowed = 1e-12 * mu.alpha_np + 64.0 * f64::EPSILON * (1.0 + s_alpha);
            worst_gamma = worst_gamma.max(error / allowed);
            assert!(
                error <= allowed,
                "{damping:?}, {} Hz: gamma {} against bands' alpha {}",
                p.frequency_hz,
                p.localisation_np,
                mu.alpha_np
            );
        }
        eprintln!(
            "viscoelastic, {damping:?}: worst |TR| error {worst_in_s:.1} eps S, worst gamma \
             error {worst_gamma:.3} of its tolerance"
        );
    }
    // The law matters here: the undamped first stop band opens at the viscoelastic cell's
    // edge (E'(omega) there), not at the relaxed or the hysteretic rubber's.
    let edge = stop_bands_of(&mount)[0];
    let e = run_ensemble(&mount, &Disorder::none(), &grid, 1, Damping::None);
    for p in &e.points {
        let inside = p.frequency_hz > edge.0 + 1.0 && p.frequency_hz < edge.1 - 1.0;
        if p.frequency_hz < edge.0 - 1.0 {
            assert!(p.localisation_np < 1e-9, "{p:?}");
        } else if inside {
            assert!(p.localisation_np > 1e-3, "{p:?}");
        }
    }
    let hysteretic_edge = stop_bands_of(&fig10())[0];
    eprintln!(
        "first stop band: viscoelastic {:.1}-{:.1} Hz, hysteretic {:.1}-{:.1} Hz",
        edge.0, edge.1, hysteretic_edge.0, hysteretic_edge.1
    );
    assert!(edge.0 > hysteretic_edge.0 + 10.0);
}

fn stop_bands_of(mount: &Mount) -> Vec<(f64, f64)> {
    mountsim::tmm::stop_bands(&mount.continuum_cell(Damping::None), 1.0, 5000.0)
        .iter()
        .map(|b| (b.lower_hz, b.upper_hz))
        .collect()
}

/// [`phase_sensitivity`] of one realisation's cells (the mount's ends are not perturbed).
fn realisation_phase_sensitivity(
    mount: &Mount,
    realisation: &Realisation,
    omega: f64,
    damping: Damping,
) -> f64 {
    const STEP: f64 = 1e-6;
    let cells = realisation.cells();
    let ln_t22 = |k: usize, j: usize, d: f64| {
        let mut t = TransferMatrix::identity();
        for s in mount.engine_end() {
            t = s.transfer_matrix(omega, damping) * t;
        }
        for (cell, segments) in cells.iter().enumerate() {
            for (i, segment) in segments.iter().enumerate() {
                let segment = if (cell, i) == (k, j) {
                    RelativeDeviation {
                        length: d,
                        ..RelativeDeviation::default()
                    }
                    .apply(segment)
                } else {
                    segment.clone()
                };
                t = segment.transfer_matrix(omega, damping) * t;
            }
        }
        for s in mount.receiver_end() {
            t = s.transfer_matrix(omega, damping) * t;
        }
        t[(1, 1)].norm().ln()
    };
    let mut sensitivity = 1.0;
    for (k, segments) in cells.iter().enumerate() {
        for j in 0..segments.len() {
            sensitivity += ((ln_t22(k, j, STEP) - ln_t22(k, j, -STEP)) / (2.0 * STEP)).abs();
        }
    }
    sensitivity
}

/// (f) With disorder, the viscoelastic ensemble's sample 0 is that sample evaluated
/// directly (`Realisation::transmissibility`: every perturbed segment's matrix from its own
/// scaled law) at 2000 frequencies, within `64 eps S` on `ln |TR|` as in (a), `S` the
/// realisation's own phase sensitivity (large at the undamped mount's resonances), and its
/// localisation chain is `localisation_factor`'s chain of the same cells.
#[test]
fn viscoelastic_sample_is_its_realisation_evaluated_directly() {
    let mount = fig10_viscoelastic().with_cells(10).expect("valid");
    let grid = FrequencyGrid::linear(10.0, 5000.0, 2000).expect("valid");
    let disorder = Disorder::new(0.05, Distribution::Normal, 3).expect("valid");
    let db_per_neper = 20.0 * std::f64::consts::LOG10_E;
    for damping in [Damping::Hysteretic, Damping::None] {
        let one = run_ensemble(&mount, &disorder, &grid, 1, damping);
        let sample0 = Realisation::draw(&mount, &disorder, 0);
        let (mut worst, mut worst_in_s) = (0.0f64, 0.0f64);
        for p in &one.points {
            let w = omega_rad_s(p.frequency_hz);
            let direct = db(sample0.transmissibility(w, damping));
            let sensitivity = realisation_phase_sensitivity(&mount, &sample0, w, damping);
            let error = (p.median_db - direct).abs();
            worst = worst.max(error);
            worst_in_s = worst_in_s.max(error / db_per_neper / (f64::EPSILON * sensitivity));
            assert!(
                error <= db_per_neper * 64.0 * f64::EPSILON * sensitivity,
                "{damping:?}, {} Hz: {} against {direct} (S = {sensitivity})",
                p.frequency_hz,
                p.median_db
            );
        }
        let mut worst_gamma = 0.0f64;
        for &i in &[40, 400, 1200, 1900] {
            let p = &one.points[i];
            let chain = localisation_factor(
                mount.cell(),
                &disorder,
                omega_rad_s(p.frequency_hz),
                10,
                damping,
            )
            .expect("valid chain");
            let error = (chain.factor_np - p.localisation_np).abs();
            worst_gamma = worst_gamma.max(error / chain.factor_np);
            assert!(
                error <= 1e-12 * chain.factor_np,
                "{damping:?}, {} Hz: {} against {}",
                p.frequency_hz,
                chain.factor_np,
                p.localisation_np
            );
        }
        eprintln!(
            "viscoelastic, {damping:?}: one sample against direct evaluation: worst {worst:e} dB \
             ({worst_in_s:.1} eps S), gamma {worst_gamma:e} relative"
        );
    }
}

/// (f) The ensemble of a mount without viscoelastic segments is computed as it was before
/// the viscoelastic path existed: the command's CSV output on the shipped fig10 mount is
/// byte for byte `tests/baselines/disorder-fig10-hysteretic.csv` (written by the build
/// before that path; see tests/baselines/README.md).
#[test]
fn hysteretic_ensemble_is_unchanged_byte_for_byte() {
    let out = mountsim(&[
        "disorder",
        "scenes/mounts/fig10-material.json",
        "--sigma",
        "0.05",
        "--samples",
        "100",
        "--cells",
        "5",
        "--points",
        "130",
        "--seed",
        "7",
        "--csv",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let golden = std::fs::read("tests/baselines/disorder-fig10-hysteretic.csv").expect("golden");
    assert!(out.stdout == golden, "the CSV differs from the golden");
}

/// (e) Bad parameters are refused by the library with the parameter and the reason.
#[test]
fn bad_parameters_are_refused_with_their_reason() {
    let refused =
        |r: Result<Disorder, mountsim::disorder::DisorderError>| r.expect_err("must be refused");
    let e = refused(Disorder::new(-0.1, Distribution::Normal, 1));
    assert_eq!(e.parameter, "sigma");
    assert!(e.reason.contains("not negative"), "{e}");
    assert_eq!(
        refused(Disorder::new(f64::NAN, Distribution::Normal, 1)).parameter,
        "sigma"
    );
    // Normal: the bound is 3 sigma; uniform: sqrt(3) sigma.
    let e = refused(Disorder::new(1.0 / 3.0, Distribution::Normal, 1));
    assert!(e.reason.contains("too large"), "{e}");
    assert!(Disorder::new(0.333, Distribution::Normal, 1).is_ok());
    assert!(Disorder::new(0.58, Distribution::Uniform, 1).is_err());
    assert!(Disorder::new(0.57, Distribution::Uniform, 1).is_ok());

    let e = FrequencyGrid::linear(500.0, 100.0, 10).expect_err("f_max below f_min");
    assert_eq!(e.parameter, "f_max_hz");
    assert_eq!(
        FrequencyGrid::linear(0.0, 100.0, 10)
            .expect_err("0 Hz")
            .parameter,
        "f_min_hz"
    );
    assert_eq!(
        FrequencyGrid::linear(10.0, 100.0, 1)
            .expect_err("one point")
            .parameter,
        "points"
    );

    let grid = FrequencyGrid::linear(10.0, 100.0, 10).expect("valid");
    let mount = fig10();
    for (parameters, parameter) in [
        (
            EnsembleParameters {
                samples: 0,
                ..EnsembleParameters::default()
            },
            "samples",
        ),
        (
            EnsembleParameters {
                damping: Damping::Viscous {
                    reference_omega_rad_s: 3000.0,
                },
                ..EnsembleParameters::default()
            },
            "damping",
        ),
        (
            EnsembleParameters {
                samples: 100_000_000,
                ..EnsembleParameters::default()
            },
            "samples",
        ),
    ] {
        let e = ensemble(&mount, &Disorder::none(), &grid, &parameters, None)
            .expect_err("must be refused");
        assert_eq!(e.parameter, parameter, "{e}");
    }
}

/// The command on the shipped mount: JSON with every frequency (sigma 0: the percentiles are
/// the periodic transmissibility), the same points as the library computes, CSV with every
/// row, a plot written whole and not replaced without --force.
#[test]
fn command_writes_json_csv_and_a_plot() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plot = dir.path().join("disorder.svg");
    let plot_arg = plot.to_str().expect("utf-8 path");
    let common = [
        "disorder",
        "scenes/mounts/fig10-material.json",
        "--sigma",
        "0.05",
        "--samples",
        "200",
        "--cells",
        "4",
        "--points",
        "101",
        "--f-max",
        "2000",
        "--seed",
        "9",
    ];
    let out = mountsim(&[&common[..], &["--json", "--plot", plot_arg]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(v["cells"], 4);
    assert_eq!(v["samples"], 200);
    assert_eq!(v["seed"], 9);
    assert_eq!(v["distribution"], "normal");
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 101);

    let mount = fig10().with_cells(4).expect("valid");
    let disorder = Disorder::new(0.05, Distribution::Normal, 9).expect("valid");
    let grid = FrequencyGrid::linear(10.0, 2000.0, 101).expect("valid");
    let lib = run_ensemble(&mount, &disorder, &grid, 200, Damping::Hysteretic);
    for (json, p) in points.iter().zip(&lib.points) {
        assert_eq!(json["frequency_hz"].as_f64(), Some(p.frequency_hz));
        assert_eq!(json["median_db"].as_f64(), Some(p.median_db));
        assert_eq!(json["localisation_np"].as_f64(), Some(p.localisation_np));
        assert_eq!(
            json["periodic_alpha_np"].as_f64(),
            Some(p.periodic_alpha_np)
        );
    }
    let svg = std::fs::read_to_string(&plot).expect("the plot");
    assert!(svg.starts_with("<svg") && svg.len() > 10_000);

    let again = mountsim(&[&common[..], &["--plot", plot_arg]].concat());
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));

    let csv = mountsim(&[&common[..], &["--csv", "--quiet"]].concat());
    assert!(csv.status.success());
    let text = String::from_utf8_lossy(&csv.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 102);
    assert!(lines[0].starts_with("frequency_hz,periodic_db,mean_db,"));

    let table = mountsim(&common);
    assert!(table.status.success());
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text
        .contains("sigma 0.05 (normal, truncated at +-3 sigma), seed 9, 200 samples of 4 cells"));
    assert!(text.contains("wall time"));
}

/// (e) Every bad argument of the command is refused, naming the argument and the reason.
#[test]
fn command_refuses_bad_arguments() {
    let base = ["disorder", "scenes/mounts/fig10-material.json"];
    for (args, expected) in [
        (
            vec!["--sigma", "-0.1", "--samples", "10"],
            "--sigma: must be finite and not negative (got -0.1)",
        ),
        (
            vec!["--sigma", "0.4", "--samples", "10"],
            "--sigma: 0.4 is too large for the normal distribution",
        ),
        (
            vec![
                "--sigma",
                "0.6",
                "--samples",
                "10",
                "--distribution",
                "uniform",
            ],
            "--sigma: 0.6 is too large for the uniform distribution",
        ),
        (
            vec!["--sigma", "0.05", "--samples", "0"],
            "--samples: needs at least 1 sample (got 0)",
        ),
        (
            vec![
                "--sigma",
                "0.05",
                "--samples",
                "10",
                "--f-min",
                "500",
                "--f-max",
                "100",
            ],
            "--f-max: must be finite and above the lowest frequency (got 100 Hz, lowest 500 Hz)",
        ),
        (
            vec!["--sigma", "0.05", "--samples", "10", "--f-min", "0"],
            "--f-min: must be positive and finite (got 0)",
        ),
        (
            vec!["--sigma", "0.05", "--samples", "10", "--points", "1"],
            "--points: needs at least 2 points (got 1)",
        ),
        (
            vec!["--sigma", "0.05", "--samples", "10", "--cells", "0"],
            "--cells: a mount needs at least one cell (got 0)",
        ),
        (
            vec![
                "--sigma",
                "0.05",
                "--samples",
                "10",
                "--damping",
                "viscous:500",
            ],
            "--damping: the viscous model's modulus depends on frequency",
        ),
    ] {
        let out = mountsim(&[&base[..], &args[..]].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}
