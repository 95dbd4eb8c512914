//! A mount: rod segments in a repeating cell, `N` cells, and optional end segments; and its
//! lumped mass-spring chain ([`LumpedChain`]).
//!
//! The segments run along the mount's axis from the engine side (left, station 0, the driven
//! end of a transmissibility) to the receiver side (right, station N). The overall transfer
//! matrix is `T = T_receiver_end T_cell^N T_engine_end` (docs/physics.md, section 2).
//!
//! A mount may carry a travel limiter ([`Snubber`]) in parallel with its chain.

mod lumped;
mod snubber;

pub use lumped::{
    mount_loss_factor, ChainSpring, LumpedCell, LumpedChain, LumpingRule, MountLumping,
    SegmentLumping,
};
pub use snubber::{hunt_crossley_restitution, ContactSide, Snubber, SnubberContact};

use crate::tmm::{point_mass, Damping, PeriodicCell, PreparedSegment, Segment, TransferMatrix};

/// Why a mount description is not a mount: the field (a path inside the mount description,
/// such as `cell[1].length_m`) and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct MountError {
    /// The offending field, as a path inside the mount description.
    pub field: String,
    /// Why it is rejected.
    pub reason: String,
}

impl MountError {
    /// An error at `field` for `reason`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        MountError {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// The most cells a mount may have. Real periodic mounts have a handful; the bound keeps
/// the cell products (one matrix product per cell and frequency) and the lumped chains of a
/// mistyped count from running for hours.
pub const MAX_CELLS: usize = 10_000;

fn check_cells(cells: usize) -> Result<(), MountError> {
    if cells == 0 {
        return Err(MountError::new(
            "cells",
            "a mount needs at least one cell (got 0)",
        ));
    }
    if cells > MAX_CELLS {
        return Err(MountError::new(
            "cells",
            format!("{cells} cells is more than the {MAX_CELLS} a mount may have"),
        ));
    }
    Ok(())
}

/// A checked mount: every length, diameter, density and modulus positive, finite and within
/// its physical range (`SEGMENT_RANGES`), every loss factor finite, non-negative and at most
/// 10, at least one segment in the cell, and between 1 and [`MAX_CELLS`] cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    name: String,
    engine_end: Vec<Segment>,
    cell: Vec<Segment>,
    cells: usize,
    receiver_end: Vec<Segment>,
}

impl Mount {
    /// Builds a mount, checking every segment. Field paths in errors are `cell[i].field`,
    /// `engine_end[i].field`, `receiver_end[i].field` and `cells`.
    pub fn new(
        name: impl Into<String>,
        engine_end: Vec<Segment>,
        cell: Vec<Segment>,
        cells: usize,
        receiver_end: Vec<Segment>,
    ) -> Result<Self, MountError> {
        if cell.is_empty() {
            return Err(MountError::new("cell", "a cell needs at least one segment"));
        }
        check_cells(cells)?;
        for (group, segments) in [
            ("engine_end", &engine_end),
            ("cell", &cell),
            ("receiver_end", &receiver_end),
        ] {
            for (i, s) in segments.iter().enumerate() {
                check_segment(s).map_err(|(field, reason)| {
                    MountError::new(format!("{group}[{i}].{field}"), reason)
                })?;
            }
        }
        Ok(Mount {
            name: name.into(),
            engine_end,
            cell,
            cells,
            receiver_end,
        })
    }

    /// The mount's name (its file stem when read from a file).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The repeating cell, engine side first.
    pub fn cell(&self) -> &[Segment] {
        &self.cell
    }

    /// The number of cells, at least 1.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// The segments before the first cell (engine side).
    pub fn engine_end(&self) -> &[Segment] {
        &self.engine_end
    }

    /// The segments after the last cell (receiver side).
    pub fn receiver_end(&self) -> &[Segment] {
        &self.receiver_end
    }

    /// The same mount with `cells` cells (at least 1).
    pub fn with_cells(&self, cells: usize) -> Result<Mount, MountError> {
        check_cells(cells)?;
        Ok(Mount {
            cells,
            ..self.clone()
        })
    }

    /// The number of segments with the cells expanded: `cells` times the cell's segments,
    /// plus the ends (what [`Mount::segments`] yields), saturating rather than overflowing.
    pub fn segment_count(&self) -> usize {
        self.cell
            .len()
            .saturating_mul(self.cells)
            .saturating_add(self.engine_end.len())
            .saturating_add(self.receiver_end.len())
    }

    /// Every segment from the engine side to the receiver side, cells expanded.
    pub fn segments(&self) -> impl Iterator<Item = &Segment> + '_ {
        self.engine_end
            .iter()
            .chain((0..self.cells).flat_map(move |_| self.cell.iter()))
            .chain(self.receiver_end.iter())
    }

    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.segments().map(|s| s.length_m).sum()
    }

    /// Total mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.segments().map(Segment::mass_kg).sum()
    }

    /// Static axial compliance: the sum of `L / (E A)` over the segments, m/N.
    pub fn static_compliance_m_n(&self) -> f64 {
        self.segments()
            .map(|s| 1.0 / s.static_stiffness_n_m())
            .sum()
    }

    /// Static axial stiffness `1 / sum(L / (E A))`, N/m.
    pub fn static_stiffness_n_m(&self) -> f64 {
        1.0 / self.static_compliance_m_n()
    }

    /// The repeating cell as a [`PeriodicCell`] with the given damping model.
    pub fn continuum_cell(&self, damping: Damping) -> ContinuumCell {
        ContinuumCell::new(&self.cell, damping)
    }

    /// The continuum transfer matrix of the whole mount, `T_receiver_end T_cell^N
    /// T_engine_end`, at `omega_rad_s`.
    pub fn transfer_matrix(&self, omega_rad_s: f64, damping: Damping) -> TransferMatrix {
        let product = |segments: &[Segment]| {
            segments.iter().fold(identity(), |t, s| {
                s.transfer_matrix(omega_rad_s, damping) * t
            })
        };
        let cell = product(&self.cell);
        let mut t = product(&self.engine_end);
        for _ in 0..self.cells {
            t = cell * t;
        }
        product(&self.receiver_end) * t
    }
}

/// The physical range of each segment quantity: `(field, lowest, highest, unit)`. Values
/// outside are typing errors (a diameter of 1e160 m overflows the transfer matrices into
/// NaN); the bounds are decades beyond any engine mount.
const SEGMENT_RANGES: [(&str, f64, f64); 4] = [
    ("length_m", 1e-6, 10.0),
    ("diameter_m", 1e-6, 10.0),
    ("material.density_kg_m3", 1.0, 1e5),
    ("material.youngs_modulus_pa", 1e3, 1e13),
];

/// A number as people read it: plain unless very large or small.
fn readable(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The largest loss factor accepted.
const MAX_LOSS_FACTOR: f64 = 10.0;

fn check_segment(s: &Segment) -> Result<(), (&'static str, String)> {
    let values = [
        s.length_m,
        s.diameter_m,
        s.material.density_kg_m3,
        s.material.youngs_modulus_pa,
    ];
    for ((name, lo, hi), value) in SEGMENT_RANGES.into_iter().zip(values) {
        if !(value.is_finite() && value > 0.0) {
            return Err((name, format!("must be positive and finite (got {value})")));
        }
        if !(lo..=hi).contains(&value) {
            return Err((
                name,
                format!(
                    "{} is outside the physical range [{lo:e}, {hi:e}] of a mount segment",
                    readable(value)
                ),
            ));
        }
    }
    let eta = s.material.loss_factor;
    if !(eta.is_finite() && eta >= 0.0) {
        return Err((
            "material.loss_factor",
            format!("must be finite and not negative (got {eta})"),
        ));
    }
    if eta > MAX_LOSS_FACTOR {
        return Err((
            "material.loss_factor",
            format!("{eta} is above {MAX_LOSS_FACTOR}, beyond any solid material"),
        ));
    }
    if let Some(law) = &s.material.relaxation {
        law.validate().map_err(|e| {
            (
                "material.viscoelastic",
                format!("{}: {}", e.field, e.requirement),
            )
        })?;
        if law.relaxed_modulus_pa != s.material.youngs_modulus_pa {
            return Err((
                "material.youngs_modulus_pa",
                format!(
                    "a viscoelastic material's Young's modulus is its relaxed modulus {} Pa (got {} Pa)",
                    law.relaxed_modulus_pa, s.material.youngs_modulus_pa
                ),
            ));
        }
    }
    Ok(())
}

/// The 2x2 identity transfer matrix.
pub(crate) fn identity() -> TransferMatrix {
    point_mass(0.0, 0.0)
}

/// A continuum cell prepared for fast evaluation over many frequencies.
///
/// A segment of constant modulus is reduced once to a [`PreparedSegment`]; a viscoelastic
/// segment (or any segment under the viscous model) is evaluated at each frequency with its
/// `E*(omega)`. A cell with no such segment keeps the all-prepared fast path.
#[derive(Debug, Clone)]
pub struct ContinuumCell {
    segments: Vec<Segment>,
    damped: Vec<PreparedSegment>,
    undamped: Vec<PreparedSegment>,
    damping: Damping,
    damped_per_frequency: Vec<bool>,
    undamped_per_frequency: Vec<bool>,
    any_damped_per_frequency: bool,
    any_undamped_per_frequency: bool,
}

impl ContinuumCell {
    /// Prepares `segments` (engine side first) under `damping`.
    pub fn new(segments: &[Segment], damping: Damping) -> Self {
        let damped_per_frequency: Vec<bool> = segments
            .iter()
            .map(|s| s.is_frequency_dependent(damping))
            .collect();
        let undamped_per_frequency: Vec<bool> = segments
            .iter()
            .map(|s| s.is_frequency_dependent(Damping::None))
            .collect();
        ContinuumCell {
            segments: segments.to_vec(),
            damped: segments.iter().map(|s| s.prepare(damping)).collect(),
            undamped: segments.iter().map(|s| s.prepare(Damping::None)).collect(),
            damping,
            any_damped_per_frequency: damped_per_frequency.iter().any(|&b| b),
            any_undamped_per_frequency: undamped_per_frequency.iter().any(|&b| b),
            damped_per_frequency,
            undamped_per_frequency,
        }
    }

    fn product(
        &self,
        omega_rad_s: f64,
        damping: Damping,
        prepared: &[PreparedSegment],
        per_frequency: &[bool],
        any_per_frequency: bool,
    ) -> TransferMatrix {
        if !any_per_frequency {
            return prepared
                .iter()
                .fold(identity(), |t, s| s.transfer_matrix(omega_rad_s) * t);
        }
        self.segments.iter().zip(prepared).zip(per_frequency).fold(
            identity(),
            |t, ((s, p), &each)| {
                let ts = if each {
                    s.transfer_matrix(omega_rad_s, damping)
                } else {
                    p.transfer_matrix(omega_rad_s)
                };
                ts * t
            },
        )
    }
}

impl PeriodicCell for ContinuumCell {
    #[inline]
    fn transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix {
        self.product(
            omega_rad_s,
            self.damping,
            &self.damped,
            &self.damped_per_frequency,
            self.any_damped_per_frequency,
        )
    }

    #[inline]
    fn undamped_transfer_matrix(&self, omega_rad_s: f64) -> TransferMatrix {
        self.product(
            omega_rad_s,
            Damping::None,
            &self.undamped,
            &self.undamped_per_frequency,
            self.any_undamped_per_frequency,
        )
    }

    fn travel_time_s(&self) -> f64 {
        self.segments.iter().map(Segment::travel_time_s).sum()
    }
}
