//! The dynamic stiffness of a mount, receiver end blocked (docs/physics.md, section 2), against
//! the closed forms of a uniform rod and of a spring with a mass, and the static limit.

use std::path::Path;

use mountsim::prelude::*;
use mountsim::tmm::{dynamic_stiffness, loss_angle_deg, omega_rad_s, point_mass, spring, C64};

mod common;
use common::mountsim;

/// The plain rubber mount's rod: D 43 mm, L 75 mm, E 2.45 MPa, eta 0.1, rho 1200 kg/m^3.
const DIAMETER_M: f64 = 0.043;
const LENGTH_M: f64 = 0.075;
const E_PA: f64 = 2.45e6;
const ETA: f64 = 0.1;
const RHO: f64 = 1200.0;

/// The rod as `cells` equal cells of one segment each, so that the cell product is tested too.
fn rod(cells: usize, loss_factor: f64) -> Mount {
    let material = Material {
        loss_factor,
        ..Material::builtin("rubber").expect("built-in")
    };
    let segment = Segment {
        material,
        diameter_m: DIAMETER_M,
        length_m: LENGTH_M / cells as f64,
    };
    Mount::new("rod", vec![], vec![segment], cells, vec![]).expect("a valid mount")
}

/// The closed forms `k21 = E* A k / sin kL`, `k11 = E* A k cot kL`, with
/// `k = omega sqrt(rho / E*)`, written out here from the wave solution, not from the code's
/// transfer matrices.
fn rod_closed_form(frequency_hz: f64, loss_factor: f64) -> (C64, C64) {
    let e = C64::new(E_PA, E_PA * loss_factor);
    let area = std::f64::consts::PI * DIAMETER_M * DIAMETER_M / 4.0;
    let k = omega_rad_s(frequency_hz) * (C64::new(RHO, 0.0) / e).sqrt();
    let kl = k * LENGTH_M;
    let ea_k = e * area * k;
    (ea_k / kl.sin(), ea_k * kl.cos() / kl.sin())
}

fn relative_error(got: C64, want: C64) -> f64 {
    (got - want).norm() / want.norm()
}

#[test]
fn uniform_rod_matches_the_closed_form() {
    let mount = rod(5, ETA);
    let mut worst: f64 = 0.0;
    for i in 1..=2000 {
        let f = 2.5 * i as f64; // 2.5 Hz to 5 kHz: through the first 16 rod resonances
        let k = dynamic_stiffness(&mount.transfer_matrix(omega_rad_s(f), Damping::Hysteretic));
        let (k21, k11) = rod_closed_form(f, ETA);
        worst = worst
            .max(relative_error(k.transfer_n_m, k21))
            .max(relative_error(k.driving_point_n_m, k11));
    }
    assert!(worst < 1e-11, "worst relative error {worst:e}");
    eprintln!("uniform rod, hysteretic, 2.5 Hz to 5 kHz: worst relative error {worst:.2e}");
}

#[test]
fn undamped_rod_matches_the_closed_form_away_from_its_poles() {
    let mount = rod(3, 0.0);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for i in 1..=2000 {
        let f = 2.5 * i as f64;
        let (k21, k11) = rod_closed_form(f, 0.0);
        // At sin kL = 0 both are infinite and the relative error is the rounding of sin kL
        // over its size; 1e-3 keeps the comparison about the formula.
        let kl = omega_rad_s(f) * (RHO / E_PA).sqrt() * LENGTH_M;
        if kl.sin().abs() < 1e-3 {
            continue;
        }
        checked += 1;
        let k = dynamic_stiffness(&mount.transfer_matrix(omega_rad_s(f), Damping::None));
        worst = worst
            .max(relative_error(k.transfer_n_m, k21))
            .max(relative_error(k.driving_point_n_m, k11));
        // Without damping both are real: the loss angle is 0 or 180 degrees.
        for value in [k.transfer_n_m, k.driving_point_n_m] {
            let angle = loss_angle_deg(value).abs();
            assert!(
                angle < 1e-9 || (180.0 - angle) < 1e-9,
                "{f} Hz: {angle} deg"
            );
        }
    }
    assert!(checked > 1900);
    assert!(worst < 1e-10, "worst relative error {worst:e}");
    eprintln!("uniform rod, undamped, {checked} frequencies: worst relative error {worst:.2e}");
}

/// Low enough that the first dynamic term, `(kL)^2 / 6` of the static value (2e-23 for the
/// rubber rod), is far below rounding.
const STATIC_HZ: f64 = 1e-6;

#[test]
fn the_static_limit_is_ea_over_l() {
    let area = std::f64::consts::PI * DIAMETER_M * DIAMETER_M / 4.0;
    let static_n_m = E_PA * area / LENGTH_M;
    let k = dynamic_stiffness(
        &rod(1, ETA).transfer_matrix(omega_rad_s(STATIC_HZ), Damping::Hysteretic),
    );
    let want = C64::new(static_n_m, static_n_m * ETA);
    assert!(relative_error(k.transfer_n_m, want) < 1e-12);
    assert!(relative_error(k.driving_point_n_m, want) < 1e-12);
    // The loss angle of a hysteretic rod at rest is atan(eta).
    assert!((loss_angle_deg(k.transfer_n_m) - ETA.atan().to_degrees()).abs() < 1e-9);

    // A periodic mount and its lumped chain tend to the series stiffness 1 / sum(L / EA).
    let fig10 = mountsim::scene::read_mount(Path::new("scenes/mounts/fig10-material.json"))
        .expect("shipped mount");
    let want = fig10.static_stiffness_n_m();
    let k = dynamic_stiffness(&fig10.transfer_matrix(omega_rad_s(STATIC_HZ), Damping::None));
    assert!(
        (k.transfer_n_m.re - want).abs() < 1e-9 * want,
        "{k:?} against {want}"
    );
    assert!((k.driving_point_n_m.re - want).abs() < 1e-9 * want);
    let lumping = MountLumping::automatic(&fig10, &LumpingRule::for_f_max(2000.0));
    let chain = LumpedChain::of_mount(&fig10, &lumping).expect("a chain");
    let k = dynamic_stiffness(&chain.transfer_matrix(omega_rad_s(STATIC_HZ), Damping::None));
    assert!((k.transfer_n_m.re - want).abs() < 1e-9 * want);
}

/// A spring `k` with a mass `m` at the driven end: `k11 = k - omega^2 m`, `k21 = k`; with the
/// mass at the blocked end instead, the mass does not move and both are `k`. This fixes which
/// end is which.
#[test]
fn spring_and_mass_fix_the_ends() {
    let k_n_m = 3.0e5;
    let m_kg = 2.0;
    for f in [1.0, 30.0, 61.6, 200.0] {
        let w = omega_rad_s(f);
        let s = spring(C64::new(k_n_m, 0.0));
        let driven_mass = s * point_mass(m_kg, w);
        let k = dynamic_stiffness(&driven_mass);
        let want = k_n_m - w * w * m_kg;
        assert!((k.driving_point_n_m - C64::new(want, 0.0)).norm() < 1e-9 * k_n_m);
        assert!((k.transfer_n_m - C64::new(k_n_m, 0.0)).norm() < 1e-9 * k_n_m);
        let blocked_mass = point_mass(m_kg, w) * s;
        let k = dynamic_stiffness(&blocked_mass);
        assert!((k.driving_point_n_m - C64::new(k_n_m, 0.0)).norm() < 1e-9 * k_n_m);
        assert!((k.transfer_n_m - C64::new(k_n_m, 0.0)).norm() < 1e-9 * k_n_m);
    }
}

/// `frf --kind stiffness` through the binary: JSON and CSV give the closed form of the plain
/// rubber mount (a uniform rod).
#[test]
fn frf_kind_stiffness_prints_the_closed_form() {
    let args = [
        "frf",
        "scenes/mounts/plain-rubber.json",
        "--kind",
        "stiffness",
        "--f-max",
        "3000",
        "--points",
        "50",
    ];
    let out = mountsim(&[&args[..], &["--json"]].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["kind"], "stiffness");
    let points = v["curves"][0]["points"].as_array().expect("points");
    assert_eq!(points.len(), 50);
    let field = |p: &serde_json::Value, key: &str| p[key].as_f64().expect(key);
    for p in points {
        let f = field(p, "frequency_hz");
        let (k21, k11) = rod_closed_form(f, ETA);
        for (key, want) in [("transfer", k21), ("driving_point", k11)] {
            let magnitude = field(p, &format!("{key}_stiffness_n_m"));
            let angle = field(p, &format!("{key}_loss_angle_deg"));
            assert!(
                (magnitude - want.norm()).abs() < 1e-10 * want.norm(),
                "{f} Hz {key}"
            );
            assert!(
                (angle - want.arg().to_degrees()).abs() < 1e-8,
                "{f} Hz {key}"
            );
        }
    }

    let out = mountsim(&[&args[..], &["--csv"]].concat());
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "frequency_hz,plain-rubber_continuum_transfer_stiffness_n_m,\
             plain-rubber_continuum_transfer_loss_angle_deg,\
             plain-rubber_continuum_driving_point_stiffness_n_m,\
             plain-rubber_continuum_driving_point_loss_angle_deg"
        )
    );
    for (line, p) in lines.zip(points) {
        let row: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().expect("number"))
            .collect();
        assert_eq!(row[0], field(p, "frequency_hz"));
        assert_eq!(row[1], field(p, "transfer_stiffness_n_m"));
        assert_eq!(row[4], field(p, "driving_point_loss_angle_deg"));
    }

    let out = mountsim(&[&args[..], &["--end", "mass:2"]].concat());
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        "error: --end: the dynamic stiffness has the receiver end blocked and no end mass (leave --end free)"
    );
}
