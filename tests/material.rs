//! Viscoelastic materials against independent answers: the constant-loss-factor fit against
//! its target, a table made from a known Prony series fitted back, the continuum transfer
//! matrix of a viscoelastic segment against a hysteretic segment of the same `E*(omega)` at
//! each single frequency, and a uniform rod against the closed form with `E*(omega)`.

use std::path::Path;

mod common;

use mountsim::material::viscoelastic::{PronySeries, PronyTerm};
use mountsim::prelude::*;
use mountsim::scene::{read_mount, MountFile};
use mountsim::tmm::{omega_rad_s, PeriodicCell, C64};

fn log_spaced(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn shipped(name: &str) -> Mount {
    read_mount(Path::new(&format!("scenes/mounts/{name}.json"))).expect("shipped mount")
}

fn viscoelastic_rubber(mount: &Mount) -> Material {
    mount
        .segments()
        .find(|s| s.material.is_viscoelastic())
        .expect("a viscoelastic segment")
        .material
        .clone()
}

/// The shipped viscoelastic rubber (constant loss factor 0.1 over 10 Hz to 2 kHz, one
/// relaxation time per decade): `eta(f)` within 5 % of 0.1 at 200 log-spaced points, the
/// storage modulus 2.45 MPa at 141.4 Hz, and `E'` rising over the band as causality asks (the
/// constant-Q target rises `(200)^(2 atan(0.1) / pi) = 1.400` times).
#[test]
fn constant_loss_factor_fit_holds_eta_within_five_percent() {
    let rubber = viscoelastic_rubber(&shipped("fig10-material-ve"));
    let law = rubber.relaxation.as_ref().expect("law");
    assert_eq!(
        law.terms.len(),
        5,
        "one term per decade gives five branches"
    );
    let worst = log_spaced(10.0, 2000.0, 200)
        .into_iter()
        .map(|f| rel(law.loss_factor(f), 0.1))
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "largest loss-factor error {worst}");
    let at = (10.0f64 * 2000.0).sqrt();
    assert!(rel(law.storage_modulus_pa(at), 2.45e6) < 1e-12);
    let rise = law.storage_modulus_pa(2000.0) / law.storage_modulus_pa(10.0);
    let target_rise = 200f64.powf(2.0 / std::f64::consts::PI * 0.1f64.atan());
    eprintln!(
        "eta error {:.3} %, E' rise {rise:.4} (target {target_rise:.4}), E_inf {:.4e} Pa, glassy {:.4e} Pa",
        100.0 * worst,
        law.relaxed_modulus_pa,
        law.glassy_modulus_pa()
    );
    assert!((target_rise - 1.3996).abs() < 1e-4);
    assert!(rel(rise, target_rise) < 0.02, "rise {rise}");
    // The static modulus of the material is the relaxed one, below the storage modulus.
    assert_eq!(rubber.youngs_modulus_pa, law.relaxed_modulus_pa);
    assert!(rubber.youngs_modulus_pa < 0.8 * 2.45e6);
}

fn table_mount(known: &PronySeries, rows: usize, settings: serde_json::Value) -> Mount {
    let points: Vec<serde_json::Value> = log_spaced(1.0, 1.0e4, rows)
        .into_iter()
        .map(|f| {
            serde_json::json!({
                "frequency_hz": f,
                "storage_modulus_pa": known.storage_modulus_pa(f),
                "loss_modulus_pa": known.loss_modulus_pa(f),
            })
        })
        .collect();
    let mut table = settings;
    table["points"] = serde_json::Value::Array(points);
    let file: MountFile = serde_json::from_value(serde_json::json!({
        "materials": { "dma": { "density_kg_m3": 1200.0,
            "viscoelastic": { "table": table } } },
        "cell": [ { "material": "dma", "diameter_m": 0.043, "length_m": 0.075 } ],
        "cells": 1
    }))
    .expect("mount file");
    file.to_mount("dma").expect("fits")
}

fn three_branches(taus_s: [f64; 3]) -> PronySeries {
    PronySeries {
        relaxed_modulus_pa: 1.5e6,
        terms: [4.0e5, 6.0e5, 9.0e5]
            .into_iter()
            .zip(taus_s)
            .map(|(modulus_pa, relaxation_time_s)| PronyTerm {
                modulus_pa,
                relaxation_time_s,
            })
            .collect(),
    }
}

/// A DMA table computed from a known three-branch series (1 Hz to 10 kHz, 21 rows, given as
/// storage and loss modulus) and written into a mount file is fitted back. With relaxation
/// times on the fit's grid (two per decade from `1 / (2 pi 10^5 Hz)`), NNLS recovers the
/// series itself: every modulus to 1e-9 and the other candidates at zero. With relaxation
/// times between grid points (six candidates per decade, 41 rows), the curve to 0.5 % in
/// `E'` and 2 % in `eta` at every row.
#[test]
fn table_made_from_a_known_series_is_fitted_back() {
    let tau_min = 1.0 / (std::f64::consts::TAU * 1.0e5);
    let grid = |k: i32| tau_min * 10f64.powf(f64::from(k) / 2.0);
    let known = three_branches([grid(10), grid(7), grid(4)]);
    let mount = table_mount(&known, 21, serde_json::json!({ "tolerance": 1e-6 }));
    let law = viscoelastic_rubber(&mount).relaxation.expect("law");
    assert!(rel(law.relaxed_modulus_pa, known.relaxed_modulus_pa) < 1e-9);
    for t in &known.terms {
        let found = law
            .terms
            .iter()
            .find(|f| rel(f.relaxation_time_s, t.relaxation_time_s) < 1e-9)
            .expect("the known relaxation time is among the fitted ones");
        assert!(rel(found.modulus_pa, t.modulus_pa) < 1e-9);
    }
    let others: f64 = law.terms.iter().map(|t| t.modulus_pa).sum::<f64>()
        - known.terms.iter().map(|t| t.modulus_pa).sum::<f64>();
    assert!(others.abs() < 1e-9 * known.glassy_modulus_pa());

    let known = three_branches([2.0e-2, 1.0e-3, 5.0e-5]);
    let mount = table_mount(
        &known,
        41,
        serde_json::json!({ "tolerance": 0.02, "terms_per_decade": 6.0 }),
    );
    let law = viscoelastic_rubber(&mount).relaxation.expect("law");
    for f in log_spaced(1.0, 1.0e4, 41) {
        assert!(
            rel(law.storage_modulus_pa(f), known.storage_modulus_pa(f)) < 0.005,
            "E' at {f}"
        );
        assert!(
            rel(law.loss_factor(f), known.loss_factor(f)) < 0.02,
            "eta at {f}"
        );
    }
}

/// At each single frequency, a viscoelastic segment's transfer matrix equals that of a
/// hysteretic segment whose `E (1 + i eta)` is set to the law's `E*(omega)` there, for the
/// whole mount and for the prepared cell (which evaluates viscoelastic segments per
/// frequency and keeps the others prepared); and under `none` the cell is the hysteretic
/// one with `E = E'(omega)` and no loss.
#[test]
fn viscoelastic_tmm_equals_hysteretic_tmm_of_the_same_modulus_at_each_frequency() {
    let ve = shipped("fig10-material-ve");
    let cell = ve.continuum_cell(Damping::Hysteretic);
    let undamped = ve.continuum_cell(Damping::None);
    for f in log_spaced(5.0, 20_000.0, 60) {
        let w = omega_rad_s(f);
        let frozen = |loss: bool| -> Mount {
            let freeze = |s: &Segment| -> Segment {
                let mut out = s.clone();
                if let Some(law) = &s.material.relaxation {
                    let e = law.complex_modulus_pa(w);
                    out.material = Material {
                        youngs_modulus_pa: e.re,
                        loss_factor: if loss { e.im / e.re } else { 0.0 },
                        relaxation: None,
                        ..s.material.clone()
                    };
                } else if !loss {
                    out.material.loss_factor = 0.0;
                }
                out
            };
            Mount::new(
                "frozen",
                vec![],
                ve.cell().iter().map(freeze).collect(),
                ve.cells(),
                vec![],
            )
            .expect("mount")
        };
        let hysteretic = frozen(true);
        let close = |a: TransferMatrix, b: TransferMatrix| {
            let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
            (a - b).iter().map(|z| z.norm()).fold(0.0, f64::max) <= 1e-12 * scale
        };
        assert!(
            close(
                ve.transfer_matrix(w, Damping::Hysteretic),
                hysteretic.transfer_matrix(w, Damping::Hysteretic)
            ),
            "mount at {f} Hz"
        );
        assert!(
            close(
                cell.transfer_matrix(w),
                hysteretic
                    .continuum_cell(Damping::Hysteretic)
                    .transfer_matrix(w)
            ),
            "cell at {f} Hz"
        );
        assert!(
            close(
                undamped.undamped_transfer_matrix(w),
                frozen(false)
                    .continuum_cell(Damping::None)
                    .transfer_matrix(w)
            ),
            "undamped cell at {f} Hz"
        );
    }
}

/// A uniform viscoelastic rod against the closed form written out here with `num_complex`:
/// `k = omega sqrt(rho / E*(omega))`, `Z = E* A k`,
/// `T = [[cos kL, -sin kL / Z], [Z sin kL, cos kL]]`, with `E*(omega)` summed directly from
/// the terms; and the transmissibility of the free rod `1 / |cos kL|`.
#[test]
fn uniform_viscoelastic_rod_matches_the_closed_form() {
    let rod = shipped("plain-rubber-ve");
    let s = &rod.cell()[0];
    let law = s.material.relaxation.as_ref().expect("law");
    let area = std::f64::consts::PI * 0.043 * 0.043 / 4.0;
    for f in log_spaced(1.0, 10_000.0, 80) {
        let w = omega_rad_s(f);
        let mut e = C64::new(law.relaxed_modulus_pa, 0.0);
        for t in &law.terms {
            let iwt = C64::new(0.0, w * t.relaxation_time_s);
            e += t.modulus_pa * iwt / (1.0 + iwt);
        }
        let k = w * (C64::new(1200.0, 0.0) / e).sqrt();
        let z = e * area * k;
        let kl = k * 0.075;
        let expected = TransferMatrix::new(kl.cos(), -kl.sin() / z, z * kl.sin(), kl.cos());
        let got = rod.transfer_matrix(w, Damping::Hysteretic);
        for (a, b) in got.iter().zip(expected.iter()) {
            assert!((a - b).norm() <= 1e-10 * b.norm().max(1e-300), "{f} Hz");
        }
        let tr = 1.0 / got[(1, 1)].norm();
        assert!(rel(tr, 1.0 / kl.cos().norm()) < 1e-10);
    }
}

/// `mountsim material --json` on the shipped mount: both materials, the five terms, the
/// fit's errors within the 5 % asked, the relaxed modulus below the glassy one.
#[test]
fn material_command_reports_the_law_and_its_fit() {
    let out = common::bin()
        .args(["material", "scenes/mounts/fig10-material-ve.json", "--json"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let materials = report["materials"].as_array().expect("materials");
    assert_eq!(materials.len(), 2);
    let rubber = materials
        .iter()
        .find(|m| m["name"] == "rubber-ve")
        .expect("rubber-ve");
    assert_eq!(rubber["terms"].as_array().expect("terms").len(), 5);
    let fit = &rubber["fit"];
    assert!(fit["max_loss_factor_error_rel"].as_f64().expect("number") < 0.05);
    assert!(
        rubber["relaxed_modulus_pa"].as_f64().expect("number")
            < rubber["glassy_modulus_pa"].as_f64().expect("number")
    );
    let al = materials
        .iter()
        .find(|m| m["name"] == "aluminium")
        .expect("aluminium");
    assert_eq!(al["law"], "hysteretic");
}
