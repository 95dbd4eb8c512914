//! Materials of mount segments and their complex modulus.
//!
//! A material is linear elastic with a hysteretic loss factor:
//! `E* = E (1 + i eta)` (PHYSICS.md section 1). The built-in table holds the paper's Table 2
//! (aluminium, steel, the Mearthane Durethane rubber) with the default loss factors that
//! PHYSICS.md fixes, since the paper gives none: 0.001 for the metals, 0.1 for the rubber.

use num_complex::Complex64;

/// A linear viscoelastic material with a constant (hysteretic) loss factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// The name the material is known by (built-in or defined in a mount file).
    pub name: String,
    /// Density rho, kg/m^3.
    pub density_kg_m3: f64,
    /// Young's modulus E (the storage modulus), Pa.
    pub youngs_modulus_pa: f64,
    /// Loss factor eta, dimensionless: `E* = E (1 + i eta)`.
    pub loss_factor: f64,
}

impl Material {
    /// The complex modulus `E* = E (1 + i eta)`, Pa.
    pub fn complex_modulus_pa(&self) -> Complex64 {
        Complex64::new(
            self.youngs_modulus_pa,
            self.youngs_modulus_pa * self.loss_factor,
        )
    }

    /// The longitudinal bar wave speed `c = sqrt(E / rho)` of the undamped material, m/s.
    pub fn wave_speed_m_s(&self) -> f64 {
        (self.youngs_modulus_pa / self.density_kg_m3).sqrt()
    }

    /// The same material with its loss factor set to zero.
    pub fn undamped(&self) -> Material {
        Material {
            loss_factor: 0.0,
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
}
