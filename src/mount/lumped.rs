//! The lumped mass-spring chain of a mount (docs/physics.md, section 3).
//!
//! # Derivation
//!
//! A rod element of length `h`, stiffness `k = E A / h` and mass `m = rho A h` is lumped as
//! `m/2 - spring k - m/2`, with the transfer matrix `T_e = M(m/2) S(k) M(m/2)`. A chain of
//! such elements has the dispersion `omega = 2 sqrt(k/m) sin(kappa h / 2)`: at a given
//! frequency its wave number is too large by the relative amount `(kappa h)^2 / 24` (the
//! element's *dispersion error*), and every resonance and band edge it carries is too low by
//! as much. With nearest-neighbour springs and node masses only, the order cannot be raised:
//! the interior masses and stiffnesses are fixed by keeping the total mass and the static
//! stiffness exact. So the rule chooses `h` from an error budget instead of a fixed number of
//! elements per wavelength (docs/physics.md section 3):
//!
//! - **The target.** The free-end acceleration transmissibility of the whole mount, as the
//!   relative error of its magnitude, within `epsilon`
//!   ([`LumpingRule::transmissibility_tolerance`], 1 %) at every frequency below `f_max`,
//!   deep stop bands included (no floor).
//! - **From frequency to transmissibility.** A relative frequency error `delta` moves `|T|`
//!   by about `delta / eta` on the flank of a resonance of loss factor `eta` (the largest
//!   slope of `1 / |1 - x^2 + i eta|` in `ln x` is `1 / eta`), and in a stop band each of the
//!   `N` cells adds its error of the attenuation, so `|T|` moves by up to `A delta` with
//!   `A = N / eta`. `eta` is the mount's compliance-weighted loss factor
//!   ([`mount_loss_factor`]): the loss factor of its quasi-static deformation. The measured
//!   `A` of the shipped mounts is 0.7 to 0.95 of `N / eta`.
//! - **The budget.** Half of `epsilon` goes to the elements' dispersion, half to rigid lumps:
//!   every element and every rigid lump may make `delta = (epsilon / 2) eta / N` at `f_max`
//!   ([`LumpingRule::dispersion_budget`]; `N` counts the cells, plus one for end segments).
//!   A segment gets the fewest elements with `(kappa h)^2 / 24 <= delta`,
//!   `n = ceil(kappa L / sqrt(24 delta))`, `kappa = 2 pi f_max / c` with the relaxed
//!   modulus of a viscoelastic material (its lowest, so its shortest wavelength).
//! - **Rigid lumps.** One rigid mass `M(rho A L)` stands for a segment's
//!   `[[cos kappa L, ..], [E A kappa sin kappa L, ..]]`, whose inertia term is
//!   `omega^2 rho A L (1 - (kappa L)^2 / 6)`: a segment is lumped rigid when
//!   `(kappa L)^2 / 6 <= delta` at `f_max`, the same budget. So the aluminium of the
//!   material mount is rigid for `f_max` 600 Hz and cut into elements at 2 kHz.
//! - **An undamped mount** (`eta = 0`) has infinite `|T|` at its resonances, so no relative
//!   bound on `|T|` exists; the rule then only promises the band edges, `delta = epsilon / 2`.
//!
//! A rigid segment's (tiny) compliance `L / (E A)` is not lost: the compliances of all the
//! chain's springs are scaled by one common factor so that the chain's static compliance
//! equals the mount's, `sum 1/k_i = sum L/(E A)`. Total mass and static stiffness are
//! therefore kept exactly.
//!
//! Adjacent half-masses merge into nodes: node 0 is the engine-side end, the last node the
//! receiver-side end, and spring `i` joins node `i` to node `i + 1`. Each spring carries the
//! loss factor of its segment's material; the time domain gives it a dashpot
//! `c = eta k / omega_ref` ([`LumpedChain::dashpots_n_s_m`]). A spring of a viscoelastic
//! material carries the material's law instead: its stiffness is the relaxed `k_inf`, in
//! parallel with Maxwell branches `(k_j, c_j = k_j tau_j)` with `k_j / k_inf = E_j / E_inf`,
//! so that `k*(omega) = k_inf E*(omega) / E_inf` ([`LumpedChain::spring_law`]). The chain's own transfer matrix
//! `M(m_n) S(k_(n-1)) ... S(k_0) M(m_0)` is built from the same element matrices as
//! [`crate::tmm`], and since mass matrices add, `N` cells of the chain have exactly
//! `T_cell^N`.

use crate::material::PronySeries;
use crate::tmm::{point_mass, spring, Damping, PeriodicCell, Segment, TransferMatrix, C64};

use super::{Mount, MountError};

/// How one segment is lumped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SegmentLumping {
    /// One rigid mass.
    Rigid,
    /// `n >= 1` equal elements `m/2 - k - m/2`.
    Elements(usize),
}

impl std::fmt::Display for SegmentLumping {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SegmentLumping::Rigid => write!(f, "rigid"),
            SegmentLumping::Elements(n) => write!(f, "{n}"),
        }
    }
}

/// The automatic choice of element counts for a target frequency, from an error budget on
/// the transmissibility (see the module doc and docs/physics.md section 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpingRule {
    /// The frequency up to which the chain must reproduce the continuum, Hz.
    pub f_max_hz: f64,
    /// The relative error of the transmissibility magnitude allowed below `f_max_hz`.
    /// Default 0.01.
    pub transmissibility_tolerance: f64,
}

impl LumpingRule {
    /// The default rule for `f_max_hz`: 1 % on the transmissibility.
    pub fn for_f_max(f_max_hz: f64) -> Self {
        LumpingRule {
            f_max_hz,
            transmissibility_tolerance: 0.01,
        }
    }

    /// The relative frequency error each element (and each rigid lump) of `mount` may make at
    /// `f_max_hz`: `delta = (epsilon / 2) eta / N` for a damped mount, `epsilon / 2` for an
    /// undamped one (whose only promise is the band edges), with `eta` the mount's
    /// compliance-weighted loss factor ([`mount_loss_factor`]) and `N` the number of cells
    /// (plus one for any end segments).
    pub fn dispersion_budget(&self, mount: &Mount) -> f64 {
        let half = 0.5 * self.transmissibility_tolerance;
        let eta = mount_loss_factor(mount);
        if eta > 0.0 {
            let n = mount.cells() as f64
                + if mount.engine_end().is_empty() && mount.receiver_end().is_empty() {
                    0.0
                } else {
                    1.0
                };
            half * eta.min(1.0) / n
        } else {
            half
        }
    }

    /// The lumping of one segment under this rule, for the budget `delta`
    /// ([`LumpingRule::dispersion_budget`]): rigid when a rigid mass's error
    /// `(kappa L)^2 / 6` at `f_max_hz` is within `delta`, else the fewest elements whose
    /// dispersion error `(kappa h)^2 / 24` is within it.
    pub fn lump(&self, segment: &Segment, delta: f64) -> SegmentLumping {
        let kappa_l = self.phase_at_f_max(segment);
        if kappa_l * kappa_l / 6.0 <= delta {
            SegmentLumping::Rigid
        } else {
            SegmentLumping::Elements(self.element_count(segment, delta))
        }
    }

    /// `kappa L` at `f_max_hz`, with the wave speed of the (relaxed) modulus: the lowest
    /// storage modulus of a viscoelastic material, so the shortest wavelength.
    fn phase_at_f_max(&self, segment: &Segment) -> f64 {
        std::f64::consts::TAU * self.f_max_hz * segment.length_m / segment.material.wave_speed_m_s()
    }

    fn element_count(&self, segment: &Segment, delta: f64) -> usize {
        let n = self.phase_at_f_max(segment) / (24.0 * delta).sqrt();
        // `as` saturates, so an absurd count is usize::MAX rather than a wrap.
        (n.ceil() as usize).max(1)
    }
}

/// The loss factor of a mount's quasi-static deformation: each segment's nominal loss factor
/// weighted by its share of the static compliance `L / (E A)` (the share of the strain
/// energy it stores under a force through the mount), cells counted `N` times.
pub fn mount_loss_factor(mount: &Mount) -> f64 {
    let (mut weighted, mut total) = (0.0, 0.0);
    for (segments, repeat) in [
        (mount.engine_end(), 1.0),
        (mount.cell(), mount.cells() as f64),
        (mount.receiver_end(), 1.0),
    ] {
        for s in segments {
            let c = repeat / s.static_stiffness_n_m();
            weighted += s.material.loss_factor * c;
            total += c;
        }
    }
    weighted / total
}

/// The lumping of every segment of a mount: one entry per segment of the engine end, the
/// cell (shared by all cells) and the receiver end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MountLumping {
    /// One entry per engine-end segment.
    pub engine_end: Vec<SegmentLumping>,
    /// One entry per cell segment.
    pub cell: Vec<SegmentLumping>,
    /// One entry per receiver-end segment.
    pub receiver_end: Vec<SegmentLumping>,
}

impl MountLumping {
    /// The number of nodes of the chain this lumping gives `mount` (its elements plus one),
    /// without building it: saturating, so that an absurd element count gives `usize::MAX`
    /// rather than an overflow. Lets a caller refuse a chain too large to build.
    pub fn chain_nodes(&self, mount: &Mount) -> usize {
        let elements = |lumps: &[SegmentLumping]| {
            lumps.iter().fold(0usize, |sum, l| match *l {
                SegmentLumping::Rigid => sum,
                SegmentLumping::Elements(n) => sum.saturating_add(n),
            })
        };
        elements(&self.cell)
            .saturating_mul(mount.cells())
            .saturating_add(elements(&self.engine_end))
            .saturating_add(elements(&self.receiver_end))
            .saturating_add(1)
    }

    /// The automatic lumping of `mount` under `rule`. If the rule would make every segment
    /// rigid (no spring at all), the segment with the lowest internal resonance gets
    /// elements instead, since a mount must have a spring.
    pub fn automatic(mount: &Mount, rule: &LumpingRule) -> Self {
        let delta = rule.dispersion_budget(mount);
        let lump = |segments: &[Segment]| segments.iter().map(|s| rule.lump(s, delta)).collect();
        let mut lumping = MountLumping {
            engine_end: lump(mount.engine_end()),
            cell: lump(mount.cell()),
            receiver_end: lump(mount.receiver_end()),
        };
        let all_rigid = lumping
            .engine_end
            .iter()
            .chain(&lumping.cell)
            .chain(&lumping.receiver_end)
            .all(|l| *l == SegmentLumping::Rigid);
        if all_rigid {
            let (softest, segment) = mount
                .cell()
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    a.1.first_resonance_hz()
                        .total_cmp(&b.1.first_resonance_hz())
                })
                .expect("a mount's cell is never empty");
            lumping.cell[softest] = SegmentLumping::Elements(rule.element_count(segment, delta));
        }
        lumping
    }

    /// Checks that the lumping fits `mount` (one entry per segment, at least one element
    /// wherever elements are asked for, at least one spring in all).
    pub fn check(&self, mount: &Mount) -> Result<(), MountError> {
        for (group, lumps, segments) in [
            ("engine_end", &self.engine_end, mount.engine_end()),
            ("cell", &self.cell, mount.cell()),
            ("receiver_end", &self.receiver_end, mount.receiver_end()),
        ] {
            if lumps.len() != segments.len() {
                return Err(MountError::new(
                    group,
                    format!(
                        "{} lumping entries for {} segments",
                        lumps.len(),
                        segments.len()
                    ),
                ));
            }
            if let Some(i) = lumps.iter().position(|l| *l == SegmentLumping::Elements(0)) {
                return Err(MountError::new(
                    format!("{group}[{i}]"),
                    "an element count must be at least 1 (use \"rigid\" for a rigid mass)",
                ));
            }
        }
        let has_spring = self
            .engine_end
            .iter()
            .chain(&self.cell)
            .chain(&self.receiver_end)
            .any(|l| matches!(l, SegmentLumping::Elements(_)));
        if !has_spring {
            return Err(MountError::new(
                "cell",
                "every segment is rigid: a lumped mount needs at least one spring",
            ));
        }
        Ok(())
    }
}

/// One spring of a chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSpring {
    /// Stiffness, N/m: the relaxed stiffness `k_inf` of a viscoelastic spring.
    pub stiffness_n_m: f64,
    /// Loss factor of its material (dimensionless; nominal for a viscoelastic one).
    pub loss_factor: f64,
    /// The index of its material's relaxation law in the chain's laws (normalised to a
    /// relaxed modulus of 1), or `None` for a hysteretic / viscous spring.
    pub relaxation: Option<usize>,
}

/// A lumped chain: node masses joined by springs, node 0 at the engine side.
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedChain {
    node_masses_kg: Vec<f64>,
    springs: Vec<ChainSpring>,
    /// The distinct relaxation laws of the chain's materials, each scaled to `E_inf = 1`.
    relaxations: Vec<PronySeries>,
}

impl LumpedChain {
    /// The chain of the whole mount under `lumping`.
    pub fn of_mount(mount: &Mount, lumping: &MountLumping) -> Result<Self, MountError> {
        lumping.check(mount)?;
        let scale = compliance_scale(mount, lumping);
        let mut chain = ChainBuilder::new(scale);
        chain.add(mount.engine_end(), &lumping.engine_end);
        for _ in 0..mount.cells() {
            chain.add(mount.cell(), &lumping.cell);
        }
        chain.add(mount.receiver_end(), &lumping.receiver_end);
        Ok(chain.finish())
    }

    /// The chain of one cell of `mount`, with the same spring scaling as the whole mount's
    /// chain, so that `N` of them make the cells of [`LumpedChain::of_mount`].
    pub fn of_cell(mount: &Mount, lumping: &MountLumping) -> Result<Self, MountError> {
        lumping.check(mount)?;
        let mut chain = ChainBuilder::new(compliance_scale(mount, lumping));
        chain.add(mount.cell(), &lumping.cell);
        Ok(chain.finish())
    }

    /// The node masses, kg, engine side first.
    pub fn node_masses_kg(&self) -> &[f64] {
        &self.node_masses_kg
    }

    /// The springs; spring `i` joins node `i` and node `i + 1`.
    pub fn springs(&self) -> &[ChainSpring] {
        &self.springs
    }

    /// The dashpot beside each spring, `c = eta k / omega_ref`, N s/m; zero for a
    /// viscoelastic spring, whose damping is in its Maxwell branches.
    pub fn dashpots_n_s_m(&self, reference_omega_rad_s: f64) -> Vec<f64> {
        self.springs
            .iter()
            .map(|s| match s.relaxation {
                Some(_) => 0.0,
                None => s.loss_factor * s.stiffness_n_m / reference_omega_rad_s,
            })
            .collect()
    }

    /// Whether any spring is viscoelastic.
    pub fn is_viscoelastic(&self) -> bool {
        !self.relaxations.is_empty()
    }

    /// The law of spring `i` in N/m: `k_inf` and its Maxwell branches `(k_j, tau_j)`, or
    /// `None` for a hysteretic / viscous spring.
    pub fn spring_law(&self, i: usize) -> Option<PronySeries> {
        let s = self.springs.get(i)?;
        s.relaxation
            .map(|r| self.relaxations[r].scaled(s.stiffness_n_m))
    }

    /// The complex stiffness of spring `i` at `omega_rad_s` under `damping`, N/m: a
    /// viscoelastic spring follows its law (`k*(omega)` under hysteretic and viscous, its
    /// storage stiffness `k'(omega)` under none), a hysteretic one `k` times
    /// [`Damping::modulus_factor`].
    #[inline]
    pub fn spring_stiffness_n_m(&self, i: usize, omega_rad_s: f64, damping: Damping) -> C64 {
        let s = &self.springs[i];
        match s.relaxation {
            Some(r) => {
                let k = self.relaxations[r].complex_modulus_pa(omega_rad_s) * s.stiffness_n_m;
                match damping {
                    Damping::None => C64::new(k.re, 0.0),
                    _ => k,
                }
            }
            None => damping.modulus_factor(s.loss_factor, omega_rad_s) * s.stiffness_n_m,
        }
    }

    /// Total mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.node_masses_kg.iter().sum()
    }

    /// Static stiffness `1 / sum(1/k_i)`, N/m.
    pub fn static_stiffness_n_m(&self) -> f64 {
        1.0 / self
            .springs
            .iter()
            .map(|s| 1.0 / s.stiffness_n_m)
            .sum::<f64>()
    }

    /// The chain's transfer matrix `M(m_n) S(k_(n-1)) ... S(k_0) M(m_0)` at `omega_rad_s`,
    /// each spring's stiffness complex according to `damping`.
    pub fn transfer_matrix(&self, omega_rad_s: f64, damping: Damping) -> TransferMatrix {
        let mut t = point_mass(self.node_masses_kg[0], omega_rad_s);
        for (i, &m) in self.node_masses_kg[1..].iter().enumerate() {
            let k = self.spring_stiffness_n_m(i, omega_rad_s, damping);
            t = point_mass(m, omega_rad_s) * spring(k) * t;
        }
        t
    }

    /// This chain as a [`PeriodicCell`] under `damping`.
    pub fn as_cell(&self, damping: Damping) -> LumpedCell<'_> {
        LumpedCell {
            chain: self,
            damping,
        }
    }
}

/// A lumped chain seen as one periodic cell, with a damping model.
#[derive(Debug, Clone, Copy)]
pub struct LumpedCell<'a> {
    chain: &'a LumpedChain,
    damping: Damping,
}

impl PeriodicCell for LumpedCell<'_> {
    fn transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix {
        self.chain.transfer_matrix(omega_rad_s, self.damping)
    }

    fn undamped_transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix {
        self.chain.transfer_matrix(omega_rad_s, Damping::None)
    }

    fn travel_time_s(&self) -> f64 {
        // Every node on the softest spring bounds the fastest phase change, including the
        // local resonances of rigid masses between soft springs.
        let k_min = self
            .chain
            .springs
            .iter()
            .map(|s| s.stiffness_n_m)
            .fold(f64::INFINITY, f64::min);
        2.0 * self
            .chain
            .node_masses_kg
            .iter()
            .map(|m| (m / k_min).sqrt())
            .sum::<f64>()
    }
}

/// The common factor by which spring compliances are scaled so that the chain's static
/// compliance equals the mount's (rigid segments' compliance redistributed).
fn compliance_scale(mount: &Mount, lumping: &MountLumping) -> f64 {
    let groups = [
        (mount.engine_end(), &lumping.engine_end),
        (mount.cell(), &lumping.cell),
        (mount.receiver_end(), &lumping.receiver_end),
    ];
    let mut spring_compliance = 0.0;
    for (i, (segments, lumps)) in groups.iter().enumerate() {
        let repeat = if i == 1 { mount.cells() as f64 } else { 1.0 };
        for (s, l) in segments.iter().zip(lumps.iter()) {
            if let SegmentLumping::Elements(_) = l {
                spring_compliance += repeat / s.static_stiffness_n_m();
            }
        }
    }
    mount.static_compliance_m_n() / spring_compliance
}

struct ChainBuilder {
    scale: f64,
    node_masses_kg: Vec<f64>,
    springs: Vec<ChainSpring>,
    relaxations: Vec<PronySeries>,
}

impl ChainBuilder {
    fn new(scale: f64) -> Self {
        ChainBuilder {
            scale,
            node_masses_kg: vec![0.0],
            springs: Vec::new(),
            relaxations: Vec::new(),
        }
    }

    fn last_node(&mut self) -> &mut f64 {
        self.node_masses_kg
            .last_mut()
            .expect("a chain always has its first node")
    }

    fn add(&mut self, segments: &[Segment], lumps: &[SegmentLumping]) {
        for (s, l) in segments.iter().zip(lumps) {
            match *l {
                SegmentLumping::Rigid => *self.last_node() += s.mass_kg(),
                SegmentLumping::Elements(n) => {
                    let element_mass = s.mass_kg() / n as f64;
                    let relaxation = s.material.relaxation.as_ref().map(|law| {
                        let normalised = law.scaled(1.0 / law.relaxed_modulus_pa);
                        match self.relaxations.iter().position(|r| *r == normalised) {
                            Some(r) => r,
                            None => {
                                self.relaxations.push(normalised);
                                self.relaxations.len() - 1
                            }
                        }
                    });
                    let spring = ChainSpring {
                        stiffness_n_m: n as f64 * s.static_stiffness_n_m() / self.scale,
                        loss_factor: s.material.loss_factor,
                        relaxation,
                    };
                    for _ in 0..n {
                        *self.last_node() += 0.5 * element_mass;
                        self.springs.push(spring);
                        self.node_masses_kg.push(0.5 * element_mass);
                    }
                }
            }
        }
    }

    fn finish(self) -> LumpedChain {
        LumpedChain {
            node_masses_kg: self.node_masses_kg,
            springs: self.springs,
            relaxations: self.relaxations,
        }
    }
}
