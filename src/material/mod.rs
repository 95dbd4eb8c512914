//! Materials of mount segments and their complex modulus.
//!
//! A material follows one of two laws:
//!
//! - **hysteretic / viscous** (no relaxation law, today's model and the default of every
//!   built-in material): in the frequency domain a constant loss factor,
//!   `E* = E (1 + i eta)` (docs/physics.md, section 1); in the time domain a dashpot
//!   `c = eta k / omega_ref` beside every lumped spring (docs/physics.md, section 3);
//! - **viscoelastic**: a generalised Maxwell (Prony) series, the same in every command,
//!
//!   ```text
//!   E*(omega) = E_inf + sum_j E_j (i omega tau_j) / (1 + i omega tau_j)
//!   ```
//!
//!   ([`viscoelastic`] has the law, its fits and the exact time-domain update). For such a
//!   material [`Material::youngs_modulus_pa`] is the relaxed (static) modulus `E_inf`, so that
//!   every static quantity (static stiffness, deflection, strain) uses the relaxed modulus,
//!   and [`Material::loss_factor`] is only the nominal loss factor the law was made for.
//!
//! The built-in table holds the paper's Table 2 (aluminium, steel, the Mearthane Durethane
//! rubber) with the default loss factors that docs/physics.md states, since the paper gives none:
//! 0.001 for the metals, 0.1 for the rubber. The built-in materials are hysteretic.
//! [`Material::rubber_viscoelastic`] is the documented viscoelastic rubber: the paper's
//! 2.45 MPa is read as the *storage modulus at 141.4 Hz*, the logarithmic centre of the band
//! 10 Hz to 2 kHz over which a constant loss factor of 0.1 is fitted (one relaxation time per
//! decade, five branches). Its relaxed modulus is lower, 1.853 MPa, so a rubber mount of it
//! sags 2.45 / 1.853 = 1.32 times as far under the same static load as the hysteretic rubber
//! and strains 1.32 times as much (the static equilibrium uses the relaxed modulus); its
//! glassy modulus is 3.250 MPa, and `E'` rises 1.41 times over the band.

pub mod viscoelastic;

use num_complex::Complex64;

pub use viscoelastic::{PronySeries, PronyTerm};

/// A linear material of a mount segment: hysteretic (constant loss factor) unless it carries
/// a relaxation law.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The name the material is known by (built-in or defined in a mount file).
    pub name: String,
    /// Density rho, kg/m^3.
    pub density_kg_m3: f64,
    /// Young's modulus E, Pa: the storage modulus of a hysteretic material, the relaxed
    /// (static) modulus `E_inf` of a viscoelastic one (equal to
    /// `relaxation.relaxed_modulus_pa`).
    pub youngs_modulus_pa: f64,
    /// Loss factor eta, dimensionless: `E* = E (1 + i eta)` of a hysteretic material; the
    /// nominal loss factor of a viscoelastic one (not used by its law).
    pub loss_factor: f64,
    /// The relaxation law of a viscoelastic material; `None` for a hysteretic (frequency
    /// domain) / viscous (time domain) one.
    pub relaxation: Option<PronySeries>,
}

/// The constant-loss-factor fit of [`Material::rubber_viscoelastic`]: its loss factor.
pub const RUBBER_FIT_LOSS_FACTOR: f64 = 0.1;
/// The fitted band of [`Material::rubber_viscoelastic`], Hz.
pub const RUBBER_FIT_BAND_HZ: [f64; 2] = [10.0, 2000.0];
/// The relaxation times per decade of [`Material::rubber_viscoelastic`]: one, which gives
/// five branches (the time domain pays one internal variable per branch and element) and a
/// largest loss-factor error of 3.4 % over the band, inside the 5 % asked; two per decade
/// give ten branches and 0.06 %.
pub const RUBBER_FIT_TERMS_PER_DECADE: f64 = 1.0;

impl Material {
    /// A viscoelastic material of density `density_kg_m3` following `law`, with nominal loss
    /// factor `loss_factor`; its [`Material::youngs_modulus_pa`] is the law's relaxed modulus.
    pub fn viscoelastic(
        name: impl Into<String>,
        density_kg_m3: f64,
        law: PronySeries,
        loss_factor: f64,
    ) -> Material {
        Material {
            name: name.into(),
            density_kg_m3,
            youngs_modulus_pa: law.relaxed_modulus_pa,
            loss_factor,
            relaxation: Some(law),
        }
    }

    /// The built-in rubber made viscoelastic: a constant loss factor
    /// [`RUBBER_FIT_LOSS_FACTOR`] over [`RUBBER_FIT_BAND_HZ`], with the paper's 2.45 MPa as
    /// the storage modulus at the band's logarithmic centre (141.4 Hz), fitted with
    /// [`RUBBER_FIT_TERMS_PER_DECADE`] relaxation time per decade (module docs).
    pub fn rubber_viscoelastic(
    ) -> Result<(Material, viscoelastic::FitReport), viscoelastic::FitError> {
        let base = Material::builtin("rubber").ok_or(viscoelastic::FitError::InvalidArgument {
            field: "rubber",
            value: f64::NAN,
            requirement: "must be a built-in material",
        })?;
        let [lo, hi] = RUBBER_FIT_BAND_HZ;
        let fit = viscoelastic::fit_constant_loss_factor_with(
            &viscoelastic::ConstantLossFactorTarget {
                loss_factor: RUBBER_FIT_LOSS_FACTOR,
                band_lo_hz: lo,
                band_hi_hz: hi,
                storage_modulus_pa: base.youngs_modulus_pa,
                at_frequency_hz: (lo * hi).sqrt(),
            },
            &viscoelastic::ConstantLossFactorSettings {
                relaxation_times: viscoelastic::RelaxationTimes::PerDecade(
                    RUBBER_FIT_TERMS_PER_DECADE,
                ),
                ..Default::default()
            },
            viscoelastic::FitTolerance::uniform(0.05),
        )?;
        Ok((
            Material::viscoelastic(
                "rubber",
                base.density_kg_m3,
                fit.series,
                RUBBER_FIT_LOSS_FACTOR,
            ),
            fit.report,
        ))
    }

    /// Whether the material carries a relaxation law.
    pub fn is_viscoelastic(&self) -> bool {
        self.relaxation.is_some()
    }

    /// The complex modulus of a hysteretic material, `E* = E (1 + i eta)`, Pa; for a
    /// viscoelastic one see [`Material::complex_modulus_at_pa`].
    pub fn complex_modulus_pa(&self) -> Complex64 {
        Complex64::new(
            self.youngs_modulus_pa,
            self.youngs_modulus_pa * self.loss_factor,
        )
    }

    /// The material's own complex modulus at `omega_rad_s`, Pa: `E*(omega)` of its relaxation
    /// law, or `E (1 + i eta)` at every frequency for a hysteretic material.
    #[inline]
    pub fn complex_modulus_at_pa(&self, omega_rad_s: f64) -> Complex64 {
        match &self.relaxation {
            Some(law) => law.complex_modulus_pa(omega_rad_s),
            None => self.complex_modulus_pa(),
        }
    }

    /// The glassy (instantaneous) modulus `E_inf + sum E_j` of a viscoelastic material, Pa;
    /// `E` for a hysteretic one.
    pub fn glassy_modulus_pa(&self) -> f64 {
        match &self.relaxation {
            Some(law) => law.glassy_modulus_pa(),
            None => self.youngs_modulus_pa,
        }
    }

    /// The same material with every modulus (and the relaxation law's moduli) multiplied by
    /// `factor`.
    pub fn with_modulus_scaled(&self, factor: f64) -> Material {
        Material {
            youngs_modulus_pa: self.youngs_modulus_pa * factor,
            relaxation: self.relaxation.as_ref().map(|law| law.scaled(factor)),
            ..self.clone()
        }
    }

    /// The longitudinal bar wave speed `c = sqrt(E / rho)` of the undamped material, m/s
    /// (with the relaxed modulus for a viscoelastic material: the slowest its waves travel).
    pub fn wave_speed_m_s(&self) -> f64 {
        (self.youngs_modulus_pa / self.density_kg_m3).sqrt()
    }

    /// The same material with its loss factor set to zero (a viscoelastic material loses its
    /// law and becomes elastic with its relaxed modulus).
    pub fn undamped(&self) -> Material {
        Material {
            loss_factor: 0.0,
            relaxation: None,
            ..self.clone()
        }
    }

    /// Looks a material up in the built-in table (case-insensitive): `aluminium`
    /// (alias `aluminum`), `steel`, `rubber`.
    pub fn builtin(name: &str) -> Option<Material> {
        let lower = name.to_ascii_lowercase();
        let (canonical, density_kg_m3, youngs_modulus_pa, loss_factor) = match lower.as_str() {
            "aluminium" | "aluminum" => ("aluminium", 2700.0, 69.0e9, 0.001),
            "steel" => ("steel", 7000.0, 207.0e9, 0.001),
            "rubber" => ("rubber", 1200.0, 2.45e6, 0.1),
            _ => return None,
        };
        Some(Material {
            name: canonical.to_string(),
            density_kg_m3,
            youngs_modulus_pa,
            loss_factor,
            relaxation: None,
        })
    }

    /// The names of the built-in materials, for error messages.
    pub const BUILTIN_NAMES: [&'static str; 3] = ["aluminium", "steel", "rubber"];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_two_values() {
        let al = Material::builtin("Aluminium").expect("built-in");
        assert_eq!(al.density_kg_m3, 2700.0);
        assert_eq!(al.youngs_modulus_pa, 69.0e9);
        let rubber = Material::builtin("rubber").expect("built-in");
        assert!((rubber.wave_speed_m_s() - (2.45e6f64 / 1200.0).sqrt()).abs() < 1e-12);
        assert!(Material::builtin("unobtainium").is_none());
    }

    /// The documented viscoelastic rubber: 2.45 MPa storage modulus at 141.4 Hz, five
    /// branches, loss factor within 5 % of 0.1 over 10 Hz to 2 kHz, relaxed modulus below it.
    #[test]
    fn viscoelastic_rubber_holds_table_two_at_the_band_centre() {
        let (rubber, report) = Material::rubber_viscoelastic().expect("fit");
        let law = rubber.relaxation.as_ref().expect("law");
        assert_eq!(law.terms.len(), 5);
        assert!(report.max_loss_factor_error_rel < 0.05);
        let at = (10.0f64 * 2000.0).sqrt();
        assert!((law.storage_modulus_pa(at) / 2.45e6 - 1.0).abs() < 1e-12);
        assert_eq!(rubber.youngs_modulus_pa, law.relaxed_modulus_pa);
        assert!(rubber.youngs_modulus_pa < 2.45e6 && rubber.glassy_modulus_pa() > 2.45e6);
    }
}
