//! A travel limiter (snubber): a stop that closes when the mount's compression leaves a gap
//! on either side, with a Hunt-Crossley contact law (docs/physics.md, section 12).
//!
//! The snubber acts in parallel with the mount's chain, on the relative displacement of the
//! mount's two attachment points along its axis `d`. With `c` the compression of the mount
//! from its working point, the static balance a run starts from (the engine point moving
//! towards the receiver point is positive), and `g_c`, `g_r` the compression and rebound
//! gaps (the clearances at that working point, as measured on an installed mount), the
//! penetration is `delta = c - g_c` on the compression side and `delta = -c - g_r` on the
//! rebound side (where positive). The contact force, pushing the two points apart
//! (compression side) or together (rebound side), is `F = k delta (1 + alpha d(delta)/dt)`,
//! clamped at `F >= 0` (a stop does not pull), with the contact stiffness `k` (N/m) and the
//! Hunt-Crossley damping `alpha` (s/m). The force is continuous at engagement and release (it
//! is zero at `delta = 0` whatever the speed), so the contact has no force jump and no
//! adhesion.
//!
//! **Restitution.** A mass `m` hitting the stop at speed `v` obeys
//! `m v dv/d(delta) = -k delta (1 + alpha v)` in contact. That separates:
//! `m v dv / (1 + alpha v) = -k delta d(delta)`, and integrating from engagement
//! (`delta = 0`, `v = v_in`) to release (`delta = 0`, `v = -e v_in`) gives the exact relation
//! [`hunt_crossley_restitution`] solves, `(1 - e a) = (1 + a) exp(-(1 + e) a)` with
//! `a = alpha v_in`, so `e = 1 - 2 a / 3 + O(a^2)`: Hunt and Crossley's
//! `alpha = 3 (1 - e) / (2 v_in)`. The restitution depends on the impact speed (slower impacts
//! bounce more), as a rubber stop does. Undamped (`alpha = 0`) the contact is half a period of
//! the mass on `k`: `t_c = pi sqrt(m / k)`, whatever the speed.

/// Which stop a contact is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactSide {
    /// The mount compressed beyond its compression gap.
    Compression,
    /// The mount extended beyond its rebound gap.
    Rebound,
}

impl ContactSide {
    /// The side's name in reports: `compression` or `rebound`.
    pub fn name(self) -> &'static str {
        match self {
            ContactSide::Compression => "compression",
            ContactSide::Rebound => "rebound",
        }
    }
}

/// A checked snubber: gaps (at least one), a contact stiffness and a damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snubber {
    /// Free travel in compression from the static balance, m (None: no stop).
    pub compression_gap_m: Option<f64>,
    /// Free travel in rebound (extension) from the static balance, m (None: no stop).
    pub rebound_gap_m: Option<f64>,
    /// Contact stiffness `k`, N/m (> 0).
    pub contact_stiffness_n_m: f64,
    /// Hunt-Crossley damping `alpha`, s/m (>= 0).
    pub hunt_crossley_damping_s_m: f64,
}

/// The state of a snubber at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnubberContact {
    /// The side in contact.
    pub side: ContactSide,
    /// The penetration `delta`, m (> 0).
    pub penetration_m: f64,
    /// The contact force, pushing the points apart on the compression side and together on
    /// the rebound side, N (>= 0).
    pub force_n: f64,
}

impl Snubber {
    /// The contact for a compression `compression_m` from the static balance changing at
    /// `rate_m_s`, if a stop is closed.
    pub fn contact(&self, compression_m: f64, rate_m_s: f64) -> Option<SnubberContact> {
        let (side, penetration, penetration_rate) =
            match (self.compression_gap_m, self.rebound_gap_m) {
                (Some(g), _) if compression_m > g => {
                    (ContactSide::Compression, compression_m - g, rate_m_s)
                }
                (_, Some(g)) if -compression_m > g => {
                    (ContactSide::Rebound, -compression_m - g, -rate_m_s)
                }
                _ => return None,
            };
        let force = self.contact_stiffness_n_m
            * penetration
            * (1.0 + self.hunt_crossley_damping_s_m * penetration_rate);
        Some(SnubberContact {
            side,
            penetration_m: penetration,
            force_n: force.max(0.0),
        })
    }

    /// The snubber's force along the compression, N: positive resists compression (the
    /// compression stop), negative resists extension (the rebound stop), zero when open.
    pub fn compression_force_n(&self, compression_m: f64, rate_m_s: f64) -> f64 {
        match self.contact(compression_m, rate_m_s) {
            Some(SnubberContact {
                side: ContactSide::Compression,
                force_n,
                ..
            }) => force_n,
            Some(SnubberContact {
                side: ContactSide::Rebound,
                force_n,
                ..
            }) => -force_n,
            None => 0.0,
        }
    }

    /// The elastic energy stored in the closed stop, `k delta^2 / 2`, J.
    pub fn elastic_energy_j(&self, compression_m: f64) -> f64 {
        self.contact(compression_m, 0.0).map_or(0.0, |c| {
            0.5 * self.contact_stiffness_n_m * c.penetration_m.powi(2)
        })
    }

    /// The gap on `side`, m, if that stop exists.
    pub fn gap_m(&self, side: ContactSide) -> Option<f64> {
        match side {
            ContactSide::Compression => self.compression_gap_m,
            ContactSide::Rebound => self.rebound_gap_m,
        }
    }
}

/// The coefficient of restitution of a mass hitting a Hunt-Crossley stop at
/// `impact_speed_m_s` with damping `alpha_s_m`: the root `e` in `(0, 1]` of
/// `(1 - e a) = (1 + a) exp(-(1 + e) a)`, `a = alpha v_in` (see the module documentation),
/// found by bisection to rounding. It does not depend on the mass or the stiffness.
pub fn hunt_crossley_restitution(alpha_s_m: f64, impact_speed_m_s: f64) -> f64 {
    let a = alpha_s_m * impact_speed_m_s.abs();
    if a == 0.0 {
        return 1.0;
    }
    // g(e) = ln(1 - e a) - ln(1 + a) + (1 + e) a: g(0) = a - ln(1 + a) > 0, and g falls
    // below zero before e reaches min(1, 1/a) (g(1) = 2 a - 2 atanh(a) < 0 for a < 1).
    let g = |e: f64| (-e * a).ln_1p() - a.ln_1p() + (1.0 + e) * a;
    let mut lo = 0.0;
    let mut hi = if a < 1.0 { 1.0 } else { 1.0 / a };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_follows_the_small_damping_expansion() {
        // e = 1 - 2a/3 + O(a^2): the second-order term is of order a^2.
        for a in [1e-4, 1e-3, 1e-2] {
            let e = hunt_crossley_restitution(a, 1.0);
            assert!((e - (1.0 - 2.0 * a / 3.0)).abs() < a * a, "a {a}: e {e}");
        }
    }

    #[test]
    fn restitution_satisfies_its_relation() {
        for a in [0.05, 0.3, 1.0, 3.0] {
            let e = hunt_crossley_restitution(a, 1.0);
            let lhs = 1.0 - e * a;
            let rhs = (1.0 + a) * (-(1.0 + e) * a).exp();
            assert!((lhs - rhs).abs() < 1e-12, "a {a}: {lhs} vs {rhs}");
            assert!(e > 0.0 && e < 1.0);
        }
    }

    #[test]
    fn force_is_continuous_at_the_gaps_and_never_pulls() {
        let s = Snubber {
            compression_gap_m: Some(2e-3),
            rebound_gap_m: Some(3e-3),
            contact_stiffness_n_m: 1e6,
            hunt_crossley_damping_s_m: 0.5,
        };
        assert_eq!(s.compression_force_n(2e-3, 1.0), 0.0);
        assert_eq!(s.compression_force_n(-3e-3, -1.0), 0.0);
        assert!(s.compression_force_n(2e-3 + 1e-12, 1.0) < 1e-5);
        // Fast separation with large damping: the law would pull; the stop does not.
        assert_eq!(s.compression_force_n(2.5e-3, -10.0), 0.0);
        assert!(s.compression_force_n(-4e-3, 0.0) < 0.0);
        assert_eq!(s.elastic_energy_j(-4e-3), 0.5 * 1e6 * 1e-6);
    }
}
