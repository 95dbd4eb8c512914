//! The rotor forces against `F = -U d^2 e / dt^2` (the bearing reaction of the unbalance,
//! `e` its unit position vector), by finite differences of the unbalance's position along a
//! run-up, so the tangential term of the speed change is included.

use mountsim::model::{in_plane_pair, Rotor, RotorKind, SpeedProfile};
use nalgebra::{Unit, Vector3};

#[test]
fn rotor_force_is_minus_u_times_the_second_derivative_of_the_unbalance_position() {
    let speed = SpeedProfile::new(&[(0.1, 1000.0), (0.6, 6000.0)], 0.3);
    let axis = Unit::new_normalize(Vector3::new(1.0, 0.2, -0.1));
    let (e1, e2) = in_plane_pair(&axis);
    let rotating = Rotor {
        name: "r".into(),
        kind: RotorKind::Rotating { axis, e1, e2 },
        unbalance_kg_m: 2e-3,
        order: 1.5,
        phase_rad: 0.4,
        point_m: Vector3::zeros(),
    };
    let direction = Unit::new_normalize(Vector3::new(0.0, 0.3, 1.0));
    let reciprocating = Rotor {
        name: "p".into(),
        kind: RotorKind::Reciprocating { direction },
        unbalance_kg_m: 5.7e-3,
        order: 2.0,
        phase_rad: -0.2,
        point_m: Vector3::zeros(),
    };
    // The unbalance's unit position: e(psi) for the rotating one; for the counter-rotating
    // pair, the sum of the two halves' positions, cos(psi) along the direction.
    let position = |r: &Rotor, t: f64| -> Vector3<f64> {
        let (theta, _, _) = speed.state(t);
        let psi = r.order * theta + r.phase_rad;
        match &r.kind {
            RotorKind::Rotating { e1, e2, .. } => e1 * psi.cos() + e2 * psi.sin(),
            RotorKind::Reciprocating { direction } => direction.into_inner() * psi.cos(),
            RotorKind::Harmonic { .. } => Vector3::zeros(),
        }
    };
    let h = 1e-6;
    for r in [&rotating, &reciprocating] {
        for &t in &[0.05, 0.2, 0.35, 0.5, 0.8] {
            let second = (position(r, t + h) - position(r, t) * 2.0 + position(r, t - h)) / (h * h);
            let expected = -second * r.unbalance_kg_m;
            let (theta, omega, omega_dot) = speed.state(t);
            let got = r.force_n(theta, omega, omega_dot);
            assert!(
                (got - expected).norm() < 1e-5 * expected.norm(),
                "{} at {t} s: {got:?} against {expected:?}",
                r.name
            );
        }
    }
    // During the run-up the tangential term is really there: it is U n omega' in size.
    let (theta, omega, omega_dot) = speed.state(0.35);
    let full = rotating.force_n(theta, omega, omega_dot);
    let steady_part = rotating.force_n(theta, omega, 0.0);
    let tangential = (full - steady_part).norm();
    assert!((tangential - 2e-3 * 1.5 * omega_dot).abs() < 1e-12 * tangential.max(1.0));
    assert!(omega_dot > 0.0);
}

#[test]
fn crank_angle_is_the_exact_integral_of_the_speed() {
    let speed = SpeedProfile::new(&[(0.0, 1000.0), (5.0, 6000.0)], 0.0);
    let w0 = 1000.0 * std::f64::consts::TAU / 60.0;
    let w1 = 6000.0 * std::f64::consts::TAU / 60.0;
    let a = (w1 - w0) / 5.0;
    for t in [0.0, 1.0, 2.5, 5.0, 6.0] {
        let (theta, omega, _) = speed.state(t);
        let tt = t.min(5.0);
        let expected = w0 * tt + 0.5 * a * tt * tt + if t > 5.0 { w1 * (t - 5.0) } else { 0.0 };
        assert!(
            (theta - expected).abs() < 1e-9 * expected.max(1.0),
            "theta({t}) = {theta}, expected {expected}"
        );
        assert!((omega - (w0 + a * tt)).abs() < 1e-9 * omega);
    }
}
