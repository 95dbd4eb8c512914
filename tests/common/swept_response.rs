//! The linear model's exact response to a swept excitation, by a direct frequency-domain
//! solve that assumes nothing about how fast the speed changes: the reference a run-up is
//! compared with where a sweep is not quasi-steady (a resonance crossing).
//!
//! The rotor forces are written here from the scene file itself (unbalance, order, axis or
//! direction, point), with the crank angle integrated from the scene's linear run-up, as
//! docs/physics.md section 4 states them; nothing of the simulator's forcing code is used.
//! The generalised force on the engine `[F; r x F]` is sampled from t = 0 (the run starts at
//! rest in its static balance, so the response to the forces alone is the run's), zero after
//! the run, and zero-padded; each component is transformed, multiplied by the linear model's
//! dynamic compliance at each frequency, `Z(omega) = K - omega^2 M + i omega C` with every
//! viscoelastic spring at its `k*(omega)`, and the transmitted accelerations
//! `-omega^2 u_N(omega)` transformed back. Zero padding makes the circular convolution the
//! causal one, as long as the response has died out before the record wraps round (the
//! padding is checked by halving it). The chains are eliminated at every frequency by an
//! exact Schur complement (each chain's block is tridiagonal), leaving a 12 x 12 solve.
#![allow(dead_code)]

use mountsim::linear::LinearModel;
use nalgebra::{DMatrix, Vector3};
use num_complex::Complex64;
use rustfft::FftPlanner;
use serde_json::Value;

/// One rotor as the scene states it.
#[derive(Debug, Clone)]
pub struct SceneRotor {
    /// Unbalance U, kg m.
    pub unbalance_kg_m: f64,
    /// Order n.
    pub order: f64,
    /// `Some((e1, e2))` for a rotating unbalance, None for a reciprocating pair.
    pub plane: Option<(Vector3<f64>, Vector3<f64>)>,
    /// The direction of a reciprocating pair.
    pub direction: Vector3<f64>,
    /// Its point, engine frame (the standard scenes' engine frame is the world's, centre of
    /// mass at the origin), m.
    pub point_m: Vector3<f64>,
}

/// The run-up as the scene states it: linear from `start_rpm` at `start_s` to `end_rpm` at
/// `end_s`, constant outside.
#[derive(Debug, Clone, Copy)]
pub struct SceneRunUp {
    pub start_rpm: f64,
    pub end_rpm: f64,
    pub start_s: f64,
    pub end_s: f64,
}

fn vec3(v: &Value) -> Vector3<f64> {
    let a = v.as_array().expect("a 3-vector");
    Vector3::new(
        a[0].as_f64().expect("number"),
        a[1].as_f64().expect("number"),
        a[2].as_f64().expect("number"),
    )
}

/// The rotors of a scene file. Only what the standard scenes use is read; anything else
/// (phases, torques, a starting crank angle, a tilted engine) is refused, so that the
/// reference never silently ignores a part of the forcing.
pub fn scene_rotors(scene: &Value) -> Vec<SceneRotor> {
    assert!(
        scene.get("torques").is_none(),
        "torques are not modelled here"
    );
    assert!(scene["speed"].get("theta0_deg").is_none());
    let com = vec3(&scene["engine"]["center_of_mass_m"]);
    assert_eq!(
        com,
        Vector3::zeros(),
        "the engine frame's origin is its centre of mass"
    );
    scene["rotors"]
        .as_array()
        .expect("rotors")
        .iter()
        .map(|r| {
            let keys: Vec<&str> = r
                .as_object()
                .expect("rotor")
                .keys()
                .map(|k| k.as_str())
                .collect();
            for k in &keys {
                assert!(
                    [
                        "name",
                        "type",
                        "unbalance_kg_m",
                        "order",
                        "axis",
                        "direction",
                        "point_m"
                    ]
                    .contains(k),
                    "rotor field {k} is not modelled here"
                );
            }
            let unbalance_kg_m = r["unbalance_kg_m"].as_f64().expect("unbalance");
            let order = r["order"].as_f64().expect("order");
            let point_m = vec3(&r["point_m"]);
            match r["type"].as_str().expect("type") {
                "rotating" => {
                    // docs/physics.md section 4: (e1, e2, axis) right-handed, for the axis x
                    // e1 = y and e2 = z; the standard scenes turn about x only.
                    let axis = vec3(&r["axis"]);
                    assert_eq!(axis, Vector3::x(), "only the axis x is modelled here");
                    SceneRotor {
                        unbalance_kg_m,
                        order,
                        plane: Some((Vector3::y(), Vector3::z())),
                        direction: Vector3::zeros(),
                        point_m,
                    }
                }
                "reciprocating" => SceneRotor {
                    unbalance_kg_m,
                    order,
                    plane: None,
                    direction: vec3(&r["direction"]).normalize(),
                    point_m,
                },
                other => panic!("rotor type {other} is not modelled here"),
            }
        })
        .collect()
}

/// The scene's run-up.
pub fn scene_run_up(scene: &Value) -> SceneRunUp {
    let r = &scene["speed"]["run_up"];
    SceneRunUp {
        start_rpm: r["start_rpm"].as_f64().expect("start_rpm"),
        end_rpm: r["end_rpm"].as_f64().expect("end_rpm"),
        start_s: r["start_s"].as_f64().expect("start_s"),
        end_s: r["end_s"].as_f64().expect("end_s"),
    }
}

impl SceneRunUp {
    /// The crank speed at `t_s`, rpm.
    pub fn rpm(&self, t_s: f64) -> f64 {
        let s = ((t_s - self.start_s) / (self.end_s - self.start_s)).clamp(0.0, 1.0);
        self.start_rpm + s * (self.end_rpm - self.start_rpm)
    }

    /// `(theta, omega, omega')` at `t_s` with `theta(0) = 0`: the closed-form integral of
    /// the piecewise-linear speed.
    pub fn crank(&self, t_s: f64) -> (f64, f64, f64) {
        let w = |rpm: f64| rpm * std::f64::consts::TAU / 60.0;
        let (w0, w1) = (w(self.start_rpm), w(self.end_rpm));
        let slope = (w1 - w0) / (self.end_s - self.start_s);
        let before = w0 * self.start_s.min(t_s);
        if t_s <= self.start_s {
            return (before, w0, 0.0);
        }
        let tau = t_s.min(self.end_s) - self.start_s;
        let during = w0 * tau + 0.5 * slope * tau * tau;
        if t_s <= self.end_s {
            return (before + during, w0 + slope * tau, slope);
        }
        (before + during + w1 * (t_s - self.end_s), w1, 0.0)
    }
}

/// The generalised force `[F; r x F]` on the engine at `t_s`: for a rotor at the angle
/// `psi = n theta`, the bearing reaction `-U d^2 e / dt^2` of its unbalance.
pub fn engine_force(rotors: &[SceneRotor], run_up: &SceneRunUp, t_s: f64) -> [f64; 6] {
    let (theta, omega, omega_dot) = run_up.crank(t_s);
    let mut out = [0.0; 6];
    for r in rotors {
        let psi = r.order * theta;
        let (psi_dot, psi_ddot) = (r.order * omega, r.order * omega_dot);
        let u = r.unbalance_kg_m;
        let force = match r.plane {
            Some((e1, e2)) => {
                // e = e1 cos psi + e2 sin psi; -U e'' = U (psi'^2 e - psi'' e').
                let e = e1 * psi.cos() + e2 * psi.sin();
                let e_turned = -e1 * psi.sin() + e2 * psi.cos();
                e * (u * psi_dot * psi_dot) - e_turned * (u * psi_ddot)
            }
            // Two unbalances turning either way: their sum along s, -U d^2 cos(psi) / dt^2.
            None => r.direction * (u * (psi_dot * psi_dot * psi.cos() + psi_ddot * psi.sin())),
        };
        let moment = r.point_m.cross(&force);
        for i in 0..3 {
            out[i] += force[i];
            out[3 + i] += moment[i];
        }
    }
    out
}

/// The frequency-domain solver of a linear model: the dynamic stiffness's pattern, each
/// chain's tridiagonal block, and the receiver maps.
pub struct SweptSolver<'a> {
    linear: &'a LinearModel,
    /// Nonzero entries of K, M or C: (i, j).
    pattern: Vec<(usize, usize)>,
    /// Each chain's DOF range.
    chains: Vec<std::ops::Range<usize>>,
    /// For each chain, the body DOFs coupled to each of its rows: (row in chain, body dof).
    couplings: Vec<Vec<(usize, usize)>>,
}

impl<'a> SweptSolver<'a> {
    pub fn new(linear: &'a LinearModel) -> Self {
        let n = linear.dofs.total;
        let nb = linear.dofs.bodies();
        assert_eq!(nb, 12, "a receiver body");
        let mut pattern = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if linear.stiffness[(i, j)] != 0.0
                    || linear.mass[(i, j)] != 0.0
                    || linear.damping[(i, j)] != 0.0
                {
                    pattern.push((i, j));
                }
            }
        }
        // The viscoelastic part lands on the entries of its springs' ends.
        let mut probe = DMatrix::<Complex64>::zeros(n, n);
        linear.add_viscoelastic_part(&mut probe, 1000.0);
        for i in 0..n {
            for j in 0..n {
                if probe[(i, j)] != Complex64::new(0.0, 0.0) && !pattern.contains(&(i, j)) {
                    pattern.push((i, j));
                }
            }
        }
        let chains: Vec<std::ops::Range<usize>> = linear
            .dofs
            .chain_start
            .iter()
            .zip(&linear.dofs.chain_len)
            .map(|(&s, &l)| s..s + l)
            .collect();
        let chain_of = |i: usize| chains.iter().position(|c| c.contains(&i));
        let mut couplings = vec![Vec::new(); chains.len()];
        for &(i, j) in &pattern {
            match (chain_of(i), chain_of(j)) {
                (Some(a), Some(b)) => {
                    // Within one chain, neighbours only: the Schur complement below relies on it.
                    assert!(
                        a == b && i.abs_diff(j) <= 1,
                        "chain block not tridiagonal at ({i}, {j})"
                    );
                }
                (Some(a), None) => {
                    assert!(j < nb);
                    couplings[a].push((i - chains[a].start, j));
                }
                _ => {}
            }
        }
        SweptSolver {
            linear,
            pattern,
            chains,
            couplings,
        }
    }

    /// The dynamic compliance from the engine's generalised force (6 DOFs) to the mounts'
    /// transmitted accelerations at `omega_rad_s`: one row per mount.
    pub fn transfer(&self, z: &mut DMatrix<Complex64>, omega_rad_s: f64) -> Vec<[Complex64; 6]> {
        let l = self.linear;
        let w = omega_rad_s;
        for &(i, j) in &self.pattern {
            z[(i, j)] = Complex64::new(
                l.stiffness[(i, j)] - w * w * l.mass[(i, j)],
                w * l.damping[(i, j)],
            );
        }
        l.add_viscoelastic_part(z, w);
        let nb = 12;
        let mut zbb = DMatrix::<Complex64>::from_fn(nb, nb, |i, j| z[(i, j)]);
        for (chain, coupling) in self.chains.iter().zip(&self.couplings) {
            let len = chain.len();
            if len == 0 {
                continue;
            }
            let s = chain.start;
            // Thomas elimination of Z_cc Y = Z_cb for the 12 body columns.
            let mut y = DMatrix::<Complex64>::zeros(len, nb);
            for &(row, b) in coupling {
                y[(row, b)] = z[(s + row, b)];
            }
            let mut diag: Vec<Complex64> = (0..len).map(|k| z[(s + k, s + k)]).collect();
            for k in 1..len {
                let factor = z[(s + k, s + k - 1)] / diag[k - 1];
                diag[k] -= factor * z[(s + k - 1, s + k)];
                for b in 0..nb {
                    let above = y[(k - 1, b)];
                    y[(k, b)] -= factor * above;
                }
            }
            for b in 0..nb {
                y[(len - 1, b)] /= diag[len - 1];
            }
            for k in (0..len - 1).rev() {
                for b in 0..nb {
                    let below = y[(k + 1, b)];
                    y[(k, b)] = (y[(k, b)] - z[(s + k, s + k + 1)] * below) / diag[k];
                }
            }
            // Z_bb -= Z_bc Y: Z_bc is the transpose pattern of the couplings.
            for &(row, a) in coupling {
                let zac = z[(a, s + row)];
                for b in 0..nb {
                    zbb[(a, b)] -= zac * y[(row, b)];
                }
            }
        }
        let lu = zbb.lu();
        let mut rhs = DMatrix::<Complex64>::zeros(nb, 6);
        for k in 0..6 {
            rhs[(k, k)] = Complex64::new(1.0, 0.0);
        }
        let x = lu.solve(&rhs).expect("a regular dynamic stiffness");
        l.mounts
            .iter()
            .map(|m| {
                let jr = m.receiver_axial.expect("a receiver body");
                let mut row = [Complex64::new(0.0, 0.0); 6];
                for (k, r) in row.iter_mut().enumerate() {
                    let u: Complex64 = (0..6).map(|i| x[(6 + i, k)] * jr[i]).sum();
                    *r = u * (-w * w);
                }
                row
            })
            .collect()
    }
}

/// The swept reference: each mount's transmitted acceleration at `t = k / sample_rate_hz`,
/// `k = 0 .. duration_s * sample_rate_hz`, m/s^2.
pub struct SweptResponse {
    pub sample_rate_hz: f64,
    pub transmitted_m_s2: Vec<Vec<f64>>,
}

/// The response of `linear` to `force(t)` (the engine's generalised force, zero from
/// `duration_s` on), sampled at `sample_rate_hz` over `duration_s` and zero-padded to
/// `padded_s`.
pub fn swept_response(
    linear: &LinearModel,
    force: impl Fn(f64) -> [f64; 6],
    duration_s: f64,
    sample_rate_hz: f64,
    padded_s: f64,
) -> SweptResponse {
    let n = (padded_s * sample_rate_hz).round() as usize;
    let samples = (duration_s * sample_rate_hz).round() as usize + 1;
    assert!(n > samples);
    let mut planner = FftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(n);
    let inverse = planner.plan_fft_inverse(n);
    let mut spectra: Vec<Vec<Complex64>> = vec![vec![Complex64::new(0.0, 0.0); n]; 6];
    for k in 0..samples {
        let f = force(k as f64 / sample_rate_hz);
        // The forces switch on at t = 0: the sample there takes the mean of the two sides,
        // as a Fourier series does at a jump, so that the sampled forcing carries the step's
        // impulse to second order in the sample interval (a full sample would add an impulse
        // of f(0) / (2 f_s) that rings the lightly damped rigid-body modes).
        let weight = if k == 0 { 0.5 } else { 1.0 };
        for (spectrum, f) in spectra.iter_mut().zip(f) {
            spectrum[k] = Complex64::new(weight * f, 0.0);
        }
    }
    for s in spectra.iter_mut() {
        forward.process(s);
    }
    let solver = SweptSolver::new(linear);
    let mounts = linear.mounts.len();
    let mut out: Vec<Vec<Complex64>> = vec![vec![Complex64::new(0.0, 0.0); n]; mounts];
    let mut z = DMatrix::<Complex64>::zeros(linear.dofs.total, linear.dofs.total);
    // Bins 1 .. n/2 and their mirrors (the signals are real); the DC bin has no
    // acceleration. At the Nyquist bin (n even) the real part alone is kept.
    for k in 1..=n / 2 {
        let omega = std::f64::consts::TAU * k as f64 * sample_rate_hz / n as f64;
        let h = solver.transfer(&mut z, omega);
        for (i, row) in h.iter().enumerate() {
            let y: Complex64 = (0..6).map(|c| row[c] * spectra[c][k]).sum();
            if 2 * k == n {
                out[i][k] = Complex64::new(y.re, 0.0);
            } else {
                out[i][k] = y;
                out[i][n - k] = y.conj();
            }
        }
    }
    let transmitted_m_s2 = out
        .into_iter()
        .map(|mut y| {
            inverse.process(&mut y);
            y[..samples].iter().map(|v| v.re / n as f64).collect()
        })
        .collect();
    SweptResponse {
        sample_rate_hz,
        transmitted_m_s2,
    }
}

/// One 500 rpm band of a run-up: the run, the swept reference and the steady solve.
#[derive(Debug, Clone, Copy)]
pub struct Band {
    /// Lower and upper edge, rpm.
    pub lo_rpm: f64,
    pub hi_rpm: f64,
    /// The run's transmitted RMS over the band (mean of the mounts' mean squares), m/s^2.
    pub run_rms_m_s2: f64,
    /// The swept reference's, at the same instants.
    pub reference_rms_m_s2: f64,
    /// The RMS of the sample-by-sample difference run - reference, m/s^2.
    pub difference_rms_m_s2: f64,
    /// The steady solve's, its mean square averaged uniformly over the band's speeds (a
    /// linear sweep spends equal times at equal speed steps).
    pub steady_rms_m_s2: f64,
}

impl Band {
    /// run / reference - 1.
    pub fn run_vs_reference(&self) -> f64 {
        self.run_rms_m_s2 / self.reference_rms_m_s2 - 1.0
    }
    /// The difference's RMS over the reference's.
    pub fn difference(&self) -> f64 {
        self.difference_rms_m_s2 / self.reference_rms_m_s2
    }
    /// run / steady - 1.
    pub fn run_vs_steady(&self) -> f64 {
        self.run_rms_m_s2 / self.steady_rms_m_s2 - 1.0
    }
    /// reference / steady - 1.
    pub fn reference_vs_steady(&self) -> f64 {
        self.reference_rms_m_s2 / self.steady_rms_m_s2 - 1.0
    }
    /// A line for the test log.
    pub fn report(&self, name: &str) -> String {
        format!(
            "{name} {:.0}-{:.0} rpm: run {:.5e}, swept {:.5e} ({:+.3} %, difference {:.3} %), steady {:.5e} m/s^2 (run {:+.3} %, swept {:+.3} %)",
            self.lo_rpm,
            self.hi_rpm,
            self.run_rms_m_s2,
            self.reference_rms_m_s2,
            100.0 * self.run_vs_reference(),
            100.0 * self.difference(),
            self.steady_rms_m_s2,
            100.0 * self.run_vs_steady(),
            100.0 * self.reference_vs_steady()
        )
    }
}

/// The bands `[lo, lo + width)` from `from_rpm` to `to_rpm` of a run's record (`times_s`,
/// each mount's transmitted acceleration) against `reference` at the same instants (every
/// recorded instant must lie on the reference's sample grid) and against the steady solve.
/// A sample belongs to the band of the run-up's speed at its time.
#[allow(clippy::too_many_arguments)]
pub fn bands(
    times_s: &[f64],
    transmitted_m_s2: &[Vec<f64>],
    reference: &SweptResponse,
    run_up: &SceneRunUp,
    linear: &LinearModel,
    model: &mountsim::model::Model,
    (from_rpm, to_rpm, width_rpm): (f64, f64, f64),
) -> Vec<Band> {
    let fs = reference.sample_rate_hz;
    let mounts = transmitted_m_s2.len();
    let pairs: Vec<(usize, usize)> = times_s
        .iter()
        .enumerate()
        .filter_map(|(k, &t)| {
            let x = t * fs;
            let j = x.round();
            ((x - j).abs() < 1e-6 && (j as usize) < reference.transmitted_m_s2[0].len())
                .then_some((k, j as usize))
        })
        .collect();
    assert!(
        !pairs.is_empty(),
        "no recorded instant on the reference's grid"
    );
    let count = ((to_rpm - from_rpm) / width_rpm).round() as usize;
    (0..count)
        .map(|b| {
            let lo = from_rpm + width_rpm * b as f64;
            let hi = lo + width_rpm;
            let (mut run, mut reference_ms, mut difference, mut n) = (0.0, 0.0, 0.0, 0usize);
            for &(k, j) in &pairs {
                let rpm = run_up.rpm(j as f64 / fs);
                if rpm < lo || rpm >= hi {
                    continue;
                }
                for (run_i, reference_i) in transmitted_m_s2.iter().zip(&reference.transmitted_m_s2)
                {
                    let (a, r) = (run_i[k], reference_i[j]);
                    run += a * a;
                    reference_ms += r * r;
                    difference += (a - r) * (a - r);
                }
                n += mounts;
            }
            assert!(n > 0, "no samples in {lo}-{hi} rpm");
            let points = 200;
            let steady_ms = (0..points)
                .map(|q| {
                    let rpm = lo + width_rpm * (q as f64 + 0.5) / points as f64;
                    linear
                        .steady(model, rpm)
                        .overall_transmitted_rms_m_s2(mounts)
                        .powi(2)
                })
                .sum::<f64>()
                / points as f64;
            Band {
                lo_rpm: lo,
                hi_rpm: hi,
                run_rms_m_s2: (run / n as f64).sqrt(),
                reference_rms_m_s2: (reference_ms / n as f64).sqrt(),
                difference_rms_m_s2: (difference / n as f64).sqrt(),
                steady_rms_m_s2: steady_ms.sqrt(),
            }
        })
        .collect()
}

/// A run-up's run (`times_s`, each mount's transmitted acceleration, recorded from t = 0)
/// against the swept reference of its scene `v` (sampled at 2.5 kHz, padded by 40 s), in
/// bands of [`mountsim::study::RPM_BAND_WIDTH`] from 1500 to 6000 rpm: in every band the
/// run's transmitted RMS within 1 % of the reference's, and the RMS of their sample-by-sample
/// difference (phases too, which the band RMS cannot see) within 1 % of the reference's.
/// The bands are returned for the caller's comparison with the steady solve.
pub fn run_up_against_swept_reference(
    name: &str,
    v: &Value,
    model: &mountsim::model::Model,
    times_s: &[f64],
    transmitted_m_s2: &[Vec<f64>],
) -> Vec<Band> {
    let linear = LinearModel::assemble(model);
    let run_up = scene_run_up(v);
    let rotors = scene_rotors(v);
    let reference = swept_response(
        &linear,
        |t| engine_force(&rotors, &run_up, t),
        model.time.duration_s,
        2_500.0,
        model.time.duration_s + 40.0,
    );
    let bands = bands(
        times_s,
        transmitted_m_s2,
        &reference,
        &run_up,
        &linear,
        model,
        (1500.0, 6000.0, mountsim::study::RPM_BAND_WIDTH),
    );
    for b in &bands {
        eprintln!("{}", b.report(name));
        assert!(
            b.run_vs_reference().abs() < 0.01,
            "{name} {}-{} rpm: run against the swept response {:+.4}",
            b.lo_rpm,
            b.hi_rpm,
            b.run_vs_reference()
        );
        assert!(
            b.difference() < 0.01,
            "{name} {}-{} rpm: run minus swept response {:.4} of its RMS",
            b.lo_rpm,
            b.hi_rpm,
            b.difference()
        );
    }
    bands
}
