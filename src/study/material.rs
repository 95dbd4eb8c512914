//! The material laws of a mount file: for each material it uses, a viscoelastic material's
//! Prony terms, relaxed and glassy moduli, what its fit reached, and `E'(f)` and `eta(f)`
//! against the fit's target (the constant-Q model of a constant-loss-factor fit, or the
//! rows of a table); for a hysteretic one, `E` and `eta` (docs/physics.md, section 8).
//! `mountsim material` prints it.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::material::viscoelastic::{FitReport, PronySeries, PronyTerm};
use crate::material::Material;
use crate::plot::FrfSeries;
use crate::scene::{read_json, LawSource, MountFile, ResolvedMaterial};

/// One frequency of a material's curve.
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Storage modulus of the material's law, Pa.
    pub storage_modulus_pa: f64,
    /// Loss factor of the material's law.
    pub loss_factor: f64,
    /// The target's storage modulus there (constant-Q model or table row), Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_storage_modulus_pa: Option<f64>,
    /// The target's loss factor there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_loss_factor: Option<f64>,
}

/// One material's report.
#[derive(Debug, Serialize)]
pub struct MaterialReport {
    /// Its name.
    pub name: String,
    /// `hysteretic`, or `viscoelastic (terms | constant loss factor | table)`.
    pub law: String,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// The relaxed (static) modulus, Pa (E of a hysteretic material).
    pub relaxed_modulus_pa: f64,
    /// The glassy (instantaneous) modulus, Pa (E of a hysteretic material).
    pub glassy_modulus_pa: f64,
    /// Loss factor (nominal for a viscoelastic material).
    pub loss_factor: f64,
    /// The Maxwell branches, sorted by relaxation time.
    pub terms: Vec<PronyTerm>,
    /// What the fit reached, for a fitted law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitReport>,
    /// `E'(f)` and `eta(f)` over the curve's frequencies.
    pub points: Vec<CurvePoint>,
}

/// The whole report.
#[derive(Debug, Serialize)]
pub struct MaterialsReport {
    /// The file read.
    pub file: String,
    /// One entry per material the mount defines or uses.
    pub materials: Vec<MaterialReport>,
}

impl MaterialsReport {
    /// Reads the mount file at `path` (checked whole, as `bands` checks it) and reports each
    /// material it defines or uses, the curves with `per_decade` frequencies per decade.
    pub fn read(path: &Path, per_decade: usize) -> Result<MaterialsReport> {
        let file: MountFile = read_json(path)?;
        let defined = file
            .resolve_materials(path.parent())
            .map_err(|e| Error::field(path, e.field, e.reason))?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "mount".to_string());
        let mount = file
            .to_mount_in(&name, path.parent())
            .map_err(|e| Error::field(path, e.field, e.reason))?;
        let mut used: BTreeMap<String, ResolvedMaterial> = BTreeMap::new();
        for s in mount
            .engine_end()
            .iter()
            .chain(mount.cell())
            .chain(mount.receiver_end())
        {
            let name = s.material.name.clone();
            let resolved = defined.get(&name).cloned().unwrap_or(ResolvedMaterial {
                material: s.material.clone(),
                source: None,
            });
            used.entry(name).or_insert(resolved);
        }
        Ok(MaterialsReport {
            file: path.display().to_string(),
            materials: used
                .values()
                .map(|r| material_report(r, per_decade))
                .collect(),
        })
    }

    /// Each material's loss factor (in %) and storage modulus (in MPa) against log10 of
    /// frequency, then its targets' (dashed), for the plot.
    pub fn series(&self) -> Vec<FrfSeries> {
        let mut series = Vec::new();
        for m in &self.materials {
            let curve =
                |label: String, f: &dyn Fn(&CurvePoint) -> Option<f64>, dashed: bool| FrfSeries {
                    label,
                    points: m
                        .points
                        .iter()
                        .filter_map(|p| f(p).map(|v| (p.frequency_hz.log10(), v)))
                        .collect(),
                    dashed,
                };
            series.push(curve(
                format!("{}: loss factor (%)", m.name),
                &|p| Some(100.0 * p.loss_factor),
                false,
            ));
            series.push(curve(
                format!("{}: E' (MPa)", m.name),
                &|p| Some(p.storage_modulus_pa * 1e-6),
                false,
            ));
            if m.points.iter().any(|p| p.target_loss_factor.is_some()) {
                series.push(curve(
                    format!("{}: target loss factor (%)", m.name),
                    &|p| p.target_loss_factor.map(|v| 100.0 * v),
                    true,
                ));
                series.push(curve(
                    format!("{}: target E' (MPa)", m.name),
                    &|p| p.target_storage_modulus_pa.map(|v| v * 1e-6),
                    true,
                ));
            }
        }
        series
    }
}

fn log_grid(lo_hz: f64, hi_hz: f64, per_decade: usize) -> Vec<f64> {
    let decades = (hi_hz / lo_hz).log10();
    let n = ((decades * per_decade as f64).round() as usize).max(1);
    (0..=n)
        .map(|i| lo_hz * 10f64.powf(decades * i as f64 / n as f64))
        .collect()
}

fn material_report(r: &ResolvedMaterial, per_decade: usize) -> MaterialReport {
    let m: &Material = &r.material;
    let (law, fit) = match &r.source {
        None => ("hysteretic".to_string(), None),
        Some(LawSource::Terms) => ("viscoelastic (terms)".to_string(), None),
        Some(LawSource::ConstantLossFactor { report, .. }) => (
            "viscoelastic (constant loss factor fit)".to_string(),
            Some(report.clone()),
        ),
        Some(LawSource::Table { report, .. }) => {
            ("viscoelastic (table fit)".to_string(), Some(report.clone()))
        }
    };
    let series = m
        .relaxation
        .clone()
        .unwrap_or_else(|| PronySeries::elastic(m.youngs_modulus_pa));
    let mut terms = series.terms.clone();
    terms.sort_by(|a, b| a.relaxation_time_s.total_cmp(&b.relaxation_time_s));
    let points: Vec<CurvePoint> = match &r.source {
        Some(LawSource::Table { points, .. }) => points
            .iter()
            .map(|p| CurvePoint {
                frequency_hz: p.frequency_hz,
                storage_modulus_pa: series.storage_modulus_pa(p.frequency_hz),
                loss_factor: series.loss_factor(p.frequency_hz),
                target_storage_modulus_pa: Some(p.storage_modulus_pa),
                target_loss_factor: Some(p.loss_factor()),
            })
            .collect(),
        Some(LawSource::ConstantLossFactor { target, .. }) => {
            let model = target.constant_q_model();
            log_grid(target.band_lo_hz, target.band_hi_hz, per_decade)
                .into_iter()
                .map(|f| CurvePoint {
                    frequency_hz: f,
                    storage_modulus_pa: series.storage_modulus_pa(f),
                    loss_factor: series.loss_factor(f),
                    target_storage_modulus_pa: Some(model.storage_modulus_pa(f)),
                    target_loss_factor: Some(target.loss_factor),
                })
                .collect()
        }
        other => log_grid(1.0, 1.0e4, per_decade)
            .into_iter()
            .map(|f| {
                let hysteretic = other.is_none();
                CurvePoint {
                    frequency_hz: f,
                    storage_modulus_pa: if hysteretic {
                        m.youngs_modulus_pa
                    } else {
                        series.storage_modulus_pa(f)
                    },
                    loss_factor: if hysteretic {
                        m.loss_factor
                    } else {
                        series.loss_factor(f)
                    },
                    target_storage_modulus_pa: None,
                    target_loss_factor: None,
                }
            })
            .collect(),
    };
    MaterialReport {
        name: m.name.clone(),
        law,
        density_kg_m3: m.density_kg_m3,
        relaxed_modulus_pa: m.youngs_modulus_pa,
        glassy_modulus_pa: m.glassy_modulus_pa(),
        loss_factor: m.loss_factor,
        terms,
        fit,
        points,
    }
}

impl MaterialsReport {
    /// The table `mountsim material` prints: per material its law (the Maxwell terms and
    /// the fit's errors for a viscoelastic one) and `E'(f)`, `eta(f)` beside the fit's
    /// target.
    pub fn table(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            for m in &self.materials {
                write_material(f, m)?;
            }
            Ok(())
        })
    }

    /// Every material's curve as CSV (an empty field where there is no target).
    pub fn csv(&self) -> impl fmt::Display + '_ {
        fmt::from_fn(move |f| {
            writeln!(f, "material,frequency_hz,storage_modulus_pa,loss_factor,target_storage_modulus_pa,target_loss_factor")?;
            let or_empty = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            for m in &self.materials {
                for p in &m.points {
                    writeln!(
                        f,
                        "{},{},{},{},{},{}",
                        m.name,
                        p.frequency_hz,
                        p.storage_modulus_pa,
                        p.loss_factor,
                        or_empty(p.target_storage_modulus_pa),
                        or_empty(p.target_loss_factor)
                    )?;
                }
            }
            Ok(())
        })
    }
}

fn write_material(f: &mut fmt::Formatter<'_>, m: &MaterialReport) -> fmt::Result {
    writeln!(
        f,
        "{}: {}, density {} kg/m^3",
        m.name, m.law, m.density_kg_m3
    )?;
    if m.terms.is_empty() && m.fit.is_none() && m.law == "hysteretic" {
        return writeln!(
            f,
            "  E {:.6e} Pa, loss factor {} (E* = E (1 + i eta) in the frequency domain, dashpots c = eta k / omega_ref in the time domain)",
            m.relaxed_modulus_pa, m.loss_factor
        );
    }
    writeln!(
        f,
        "  relaxed (static) modulus {:.6e} Pa, glassy modulus {:.6e} Pa, nominal loss factor {}",
        m.relaxed_modulus_pa, m.glassy_modulus_pa, m.loss_factor
    )?;
    writeln!(f, "  {} Maxwell term(s):", m.terms.len())?;
    writeln!(
        f,
        "  {:>14} {:>14} {:>14}",
        "E_j Pa", "tau_j s", "corner Hz"
    )?;
    for t in &m.terms {
        writeln!(
            f,
            "  {:>14.6e} {:>14.6e} {:>14.4}",
            t.modulus_pa,
            t.relaxation_time_s,
            1.0 / (std::f64::consts::TAU * t.relaxation_time_s)
        )?;
    }
    if let Some(fit) = &m.fit {
        writeln!(
            f,
            "  fit over {} to {} Hz: largest E' error {:.3} % at {:.1} Hz, largest loss-factor error {:.3} % at {:.1} Hz ({} check points); E' rises {:.4}x over the band (target {:.4}x)",
            fit.band_lo_hz,
            fit.band_hi_hz,
            100.0 * fit.max_storage_error_rel,
            fit.max_storage_error_at_hz,
            100.0 * fit.max_loss_factor_error_rel,
            fit.max_loss_factor_error_at_hz,
            fit.points,
            fit.storage_rise,
            fit.target_storage_rise
        )?;
    }
    writeln!(
        f,
        "  {:>12} {:>14} {:>10} {:>14} {:>10}",
        "f Hz", "E' Pa", "eta", "target E' Pa", "target eta"
    )?;
    for p in &m.points {
        writeln!(
            f,
            "  {:>12.3} {:>14.6e} {:>10.5} {:>14} {:>10}",
            p.frequency_hz,
            p.storage_modulus_pa,
            p.loss_factor,
            p.target_storage_modulus_pa
                .map_or("-".to_string(), |v| format!("{v:.6e}")),
            p.target_loss_factor
                .map_or("-".to_string(), |v| format!("{v:.5}"))
        )?;
    }
    Ok(())
}
