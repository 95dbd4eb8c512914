//! The ensemble of disordered mounts over a frequency grid: per frequency, the statistics of
//! the samples' transmissibility and the localisation factor of the chain of all their
//! cells, beside the periodic mount's.

use rayon::prelude::*;

use super::localisation::{rescale_by_power_of_two, scaled, BatchPlan, ChainStart, Localisation};
use super::sampling::{Disorder, DisorderError, Realisation};
use crate::mount::Mount;
use crate::tmm::{
    omega_rad_s, propagation_constant, sin_cos, transmissibility, Damping, EndCondition,
    PeriodicCell, Segment, TransferMatrix, TransmissibilityKind, C64,
};

/// A linear frequency grid, both ends included: `f_i = f_min + (f_max - f_min) i / (n - 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyGrid {
    f_min_hz: f64,
    f_max_hz: f64,
    points: usize,
}

impl FrequencyGrid {
    /// The grid from `f_min_hz` to `f_max_hz` in `points` points. Checks
    /// `0 < f_min < f_max`, both finite, and `points >= 2`.
    pub fn linear(f_min_hz: f64, f_max_hz: f64, points: usize) -> Result<Self, DisorderError> {
        if !(f_min_hz.is_finite() && f_min_hz > 0.0) {
            return Err(DisorderError::new(
                "f_min_hz",
                format!("must be positive and finite (got {f_min_hz})"),
            ));
        }
        if !(f_max_hz.is_finite() && f_max_hz > f_min_hz) {
            return Err(DisorderError::new(
                "f_max_hz",
                format!(
                    "must be finite and above the lowest frequency (got {f_max_hz} Hz, lowest {f_min_hz} Hz)"
                ),
            ));
        }
        if points < 2 {
            return Err(DisorderError::new(
                "points",
                format!("needs at least 2 points (got {points})"),
            ));
        }
        Ok(FrequencyGrid {
            f_min_hz,
            f_max_hz,
            points,
        })
    }

    /// The number of frequencies.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Frequency `i`, Hz (the same expression as the other commands' grids).
    pub fn frequency_hz(&self, i: usize) -> f64 {
        let n = self.points - 1;
        self.f_min_hz + (self.f_max_hz - self.f_min_hz) * i as f64 / n as f64
    }

    /// The spacing, Hz.
    pub fn step_hz(&self) -> f64 {
        (self.f_max_hz - self.f_min_hz) / (self.points - 1) as f64
    }

    /// Every frequency, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.points).map(|i| self.frequency_hz(i)).collect()
    }
}

/// The settings of an ensemble study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnsembleParameters {
    /// Number of samples (realisations), at least 1. Default 1000.
    pub samples: usize,
    /// Damping model: [`Damping::None`] or [`Damping::Hysteretic`] (the viscous model's
    /// modulus depends on frequency, which the frequency recurrence does not handle).
    /// Default hysteretic, as `mountsim frf`.
    pub damping: Damping,
    /// Batches of the localisation factor's standard error (batch means over consecutive
    /// cells of the chain), at least 1; fewer are used if the chain is shorter. Default 20.
    pub batches: usize,
}

impl Default for EnsembleParameters {
    fn default() -> Self {
        EnsembleParameters {
            samples: 1000,
            damping: Damping::Hysteretic,
            batches: 20,
        }
    }
}

/// The ensemble's statistics at one frequency. Transmissibilities are the acceleration
/// transmissibility `|a_N / a_0| = 1 / |T22|` with the receiver end free, in dB
/// (`20 log10`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EnsemblePoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// The periodic (unperturbed) mount's transmissibility, dB.
    pub periodic_db: f64,
    /// The mean of the samples' transmissibility in dB, dB.
    pub mean_db: f64,
    /// The mean of the samples' `|TR|`, in dB.
    pub mean_magnitude_db: f64,
    /// The 5th percentile of the samples' transmissibility, dB.
    pub p5_db: f64,
    /// The median, dB.
    pub median_db: f64,
    /// The 95th percentile, dB.
    pub p95_db: f64,
    /// The smallest sample's transmissibility, dB.
    pub min_db: f64,
    /// The largest sample's transmissibility, dB.
    pub max_db: f64,
    /// The localisation factor `gamma` of the chain of every sample's cells, nepers per
    /// cell.
    pub localisation_np: f64,
    /// Its batch-means standard error, nepers per cell.
    pub localisation_error_np: f64,
    /// The periodic cell's attenuation `alpha = Re mu`, nepers per cell (same damping).
    pub periodic_alpha_np: f64,
    /// The periodic cell's phase `beta = Im mu`, rad per cell.
    pub periodic_beta_rad: f64,
}

/// The result of [`ensemble`].
#[derive(Debug, Clone, PartialEq)]
pub struct Ensemble {
    /// One point per grid frequency, in order.
    pub points: Vec<EnsemblePoint>,
    /// Samples evaluated.
    pub samples: usize,
    /// Cells per sample.
    pub cells: usize,
    /// Cells in the localisation chain (`samples * cells`).
    pub chain_cells: u64,
    /// Batches of the localisation factor's standard error.
    pub batches: usize,
}

/// The most memory an ensemble holds at once (the perturbed segments of every sample, and
/// one frequency block's transmissibilities per thread), bytes.
pub const MEMORY_LIMIT_BYTES: usize = 1 << 30;

/// Frequencies per block: the unit of parallel work, of the frequency recurrence (re-seeded
/// at every block's first frequency) and of the transmissibilities held at once.
const LANES: usize = 64;
/// The recurrence fills the first `STRIDE` frequencies of a block from the seed by rotations
/// of 1, 2 and 4 grid steps (`log2 STRIDE` levels), then advances `STRIDE` interleaved
/// sequences by `STRIDE` steps at a time, so that no value is more than
/// `3 + LANES / STRIDE - 1` = 10 rotations from its directly evaluated seed.
const STRIDE: usize = 8;
/// `log2 STRIDE`.
const STRIDE_LEVELS: usize = 3;

/// The samples' transmissibility statistics and the localisation factor of `mount` under
/// `disorder` at every frequency of `grid`; see the module documentation for the method.
/// `progress`, if given, is called with the number of frequencies finished since its last
/// call (from any thread).
pub fn ensemble(
    mount: &Mount,
    disorder: &Disorder,
    grid: &FrequencyGrid,
    parameters: &EnsembleParameters,
    progress: Option<&(dyn Fn(usize) + Sync)>,
) -> Result<Ensemble, DisorderError> {
    let samples = parameters.samples;
    if samples == 0 {
        return Err(DisorderError::new(
            "samples",
            "needs at least 1 sample (got 0)",
        ));
    }
    if parameters.batches == 0 {
        return Err(DisorderError::new(
            "batches",
            "needs at least 1 batch (got 0)",
        ));
    }
    if let Damping::Viscous { .. } = parameters.damping {
        return Err(DisorderError::new(
            "damping",
            "the viscous model's modulus depends on frequency, which the ensemble's frequency \
             recurrence does not model; use none or hysteretic",
        ));
    }
    let cells = mount.cells();
    let per_cell = mount.cell().len();
    let segment_bytes = samples
        .saturating_mul(cells * per_cell)
        .saturating_mul(std::mem::size_of::<WaveSegment>());
    let block_bytes = samples.saturating_mul(rayon::current_num_threads() * LANES * 8);
    if segment_bytes.saturating_add(block_bytes) > MEMORY_LIMIT_BYTES {
        return Err(DisorderError::new(
            "samples",
            format!(
                "{samples} samples of {cells} cells would hold about {} MiB at once, above the \
                 {} MiB limit; use fewer samples or cells",
                segment_bytes.saturating_add(block_bytes) >> 20,
                MEMORY_LIMIT_BYTES >> 20
            ),
        ));
    }

    let step_omega = omega_rad_s(grid.step_hz());
    let mut waves = vec![WaveSegment::default(); samples * cells * per_cell];
    waves
        .par_chunks_mut(cells * per_cell)
        .enumerate()
        .for_each(|(sample, out)| {
            let realisation = Realisation::draw(mount, disorder, sample as u64);
            let drawn = realisation
                .cells()
                .iter()
                .flat_map(|c| c.iter().enumerate());
            for (w, (position, s)) in out.iter_mut().zip(drawn) {
                *w = WaveSegment::new(
                    s,
                    &mount.cell()[position],
                    position,
                    parameters.damping,
                    step_omega,
                );
            }
        });

    let plan = BatchPlan::new((samples * cells) as u64, parameters.batches);
    let context = Context {
        mount,
        first_cell: Realisation::draw(mount, disorder, 0).cells()[0].clone(),
        grid,
        damping: parameters.damping,
        waves: &waves,
        samples,
        cells,
        per_cell,
        plan,
    };
    let blocks = grid.points().div_ceil(LANES);
    let points: Vec<Vec<EnsemblePoint>> = (0..blocks)
        .into_par_iter()
        .map(|b| {
            let points = context.block(b * LANES);
            if let Some(p) = progress {
                p(points.len());
            }
            points
        })
        .collect();
    let points: Vec<EnsemblePoint> = points.into_iter().flatten().collect();
    if let Some(bad) = points
        .iter()
        .find(|p| !(p.mean_db.is_finite() && p.localisation_np.is_finite()))
    {
        return Err(DisorderError::new(
            "f_max_hz",
            format!(
                "the transfer matrices overflow at {} Hz (the attenuation over one segment \
                 exceeds the floating-point range); lower the highest frequency",
                bad.frequency_hz
            ),
        ));
    }
    Ok(Ensemble {
        points,
        samples,
        cells,
        chain_cells: plan.cells(),
        batches: plan.batches(),
    })
}

/// A rotation of `(sin x, cos x)` by an angle `h`: `(sin h, cos h)`.
#[derive(Debug, Clone, Copy, Default)]
struct Rotation {
    sin: C64,
    cos: C64,
}

/// A perturbed segment reduced to what its transfer matrix needs over a uniform grid:
/// `kL = omega s L`, `Z = omega z`, and the rotations of `(sin kL, cos kL)` by 1, 2, 4 and
/// `STRIDE` grid steps. A segment whose modulus depends on frequency (a viscoelastic
/// material) carries instead how it scales its unperturbed segment's `E*(omega)`
/// ([`FrequencyDependent`]), and the rest is unused.
#[derive(Debug, Clone, Copy, Default)]
struct WaveSegment {
    slowness_s_m: C64,
    length_m: f64,
    impedance_per_omega: C64,
    minus_admittance_per_omega: C64,
    rotations: [Rotation; STRIDE_LEVELS + 1],
    frequency_dependent: Option<FrequencyDependent>,
}

/// A perturbed segment of modulus `E*(omega) = q E0*(omega)`, length `L` and area `A`, where
/// `E0*` is the modulus of the unperturbed segment at position `position` of the cell and
/// `q = 1 + d_E`: with `s0 = sqrt(rho / E0*)` it has `kL = omega s0 L / sqrt(q)` and
/// `z = E* A s = sqrt(q) A E0* s0`, so the per-frequency work on `E0*` is shared by every
/// sample ([`FrequencyDependentLanes`]).
#[derive(Debug, Clone, Copy)]
struct FrequencyDependent {
    position: usize,
    /// `L / sqrt(q)`, m.
    length_over_root_scale_m: f64,
    /// `A sqrt(q)`, m^2.
    area_times_root_scale_m2: f64,
}

impl WaveSegment {
    /// `s = sqrt(rho / E*)`, `z = E* A s` exactly as [`Segment::prepare`] computes them. A
    /// segment whose modulus depends on frequency under `damping` records its scale against
    /// `unperturbed`, the segment of the mount's cell at `position` it was drawn from.
    fn new(
        segment: &Segment,
        unperturbed: &Segment,
        position: usize,
        damping: Damping,
        step_omega: f64,
    ) -> Self {
        if segment.is_frequency_dependent(damping) {
            // The perturbation scales the whole law (`Material::with_modulus_scaled`), so
            // the ratio of the relaxed moduli is `q` (exactly 1 without disorder).
            let scale = segment.material.youngs_modulus_pa / unperturbed.material.youngs_modulus_pa;
            let root_scale = scale.sqrt();
            return WaveSegment {
                length_m: segment.length_m,
                frequency_dependent: Some(FrequencyDependent {
                    position,
                    length_over_root_scale_m: segment.length_m / root_scale,
                    area_times_root_scale_m2: segment.area_m2() * root_scale,
                }),
                ..WaveSegment::default()
            };
        }
        let prepared_factor = match damping {
            Damping::Hysteretic => C64::new(1.0, segment.material.loss_factor),
            Damping::None | Damping::Viscous { .. } => C64::new(1.0, 0.0),
        };
        let modulus = prepared_factor * segment.material.youngs_modulus_pa;
        let slowness_s_m = (C64::new(segment.material.density_kg_m3, 0.0) / modulus).sqrt();
        let impedance_per_omega = modulus * segment.area_m2() * slowness_s_m;
        let mut rotations = [Rotation::default(); STRIDE_LEVELS + 1];
        for (level, r) in rotations.iter_mut().enumerate() {
            let steps = (1 << level) as f64;
            let (sin, cos) = sin_cos(slowness_s_m * (steps * step_omega * segment.length_m));
            *r = Rotation { sin, cos };
        }
        WaveSegment {
            slowness_s_m,
            length_m: segment.length_m,
            impedance_per_omega,
            minus_admittance_per_omega: -C64::new(1.0, 0.0) / impedance_per_omega,
            rotations,
            frequency_dependent: None,
        }
    }
}

/// The unperturbed modulus of one cell position at every frequency of a block, reduced to
/// `s0 = sqrt(rho / E0*)` and `E0* s0` (see [`FrequencyDependent`]); evaluated once per
/// block with [`Segment::modulus_pa`], as every other command evaluates it.
struct FrequencyDependentLanes {
    slowness_s_m: [C64; LANES],
    modulus_times_slowness: [C64; LANES],
}

impl FrequencyDependentLanes {
    fn new(segment: &Segment, damping: Damping, omega: &[f64; LANES]) -> Self {
        let mut lanes = FrequencyDependentLanes {
            slowness_s_m: [C64::new(0.0, 0.0); LANES],
            modulus_times_slowness: [C64::new(0.0, 0.0); LANES],
        };
        for (j, &w) in omega.iter().enumerate() {
            let modulus = segment.modulus_pa(w, damping);
            let slowness = (C64::new(segment.material.density_kg_m3, 0.0) / modulus).sqrt();
            lanes.slowness_s_m[j] = slowness;
            lanes.modulus_times_slowness[j] = modulus * slowness;
        }
        lanes
    }
}

/// Complex numbers, one per frequency of a block, as separate real and imaginary arrays (so
/// that the per-frequency loops vectorise).
#[derive(Clone, Copy)]
struct Lanes {
    re: [f64; LANES],
    im: [f64; LANES],
}

impl Lanes {
    fn zero() -> Self {
        Lanes {
            re: [0.0; LANES],
            im: [0.0; LANES],
        }
    }
}

/// A state per frequency in the scaled variables `(u, G)`, `G = F / omega`, with the power of
/// two it has been divided by. In them a segment's matrix `[[c, -sin kL / Z], [Z sin kL, c]]`
/// becomes `[[c, -y sin kL], [z sin kL, c]]` (`Z = omega z`, `y = 1 / z`): no factor of
/// `omega` per segment. A constant change of variables per frequency changes no growth rate.
#[derive(Clone, Copy)]
struct States {
    u: Lanes,
    g: Lanes,
    exponent: [i64; LANES],
}

impl States {
    fn zero() -> Self {
        States {
            u: Lanes::zero(),
            g: Lanes::zero(),
            exponent: [0; LANES],
        }
    }

    /// `(u, G) <- [[c, b], [a, c]] (u, G)` in lane `j`, `m = [re c, im c, re a, im a, re b,
    /// im b]`, then, if `RESCALE`, divided by a power of two as
    /// [`rescale_by_power_of_two`] does.
    #[inline(always)]
    fn multiply_lane<const RESCALE: bool>(&mut self, j: usize, m: &[f64; 6]) {
        let [cr, ci, ar, ai, br, bi] = *m;
        let (ur, ui) = (self.u.re[j], self.u.im[j]);
        let (gr, gi) = (self.g.re[j], self.g.im[j]);
        let mut v = [
            cr * ur - ci * ui + (br * gr - bi * gi),
            cr * ui + ci * ur + (br * gi + bi * gr),
            ar * ur - ai * ui + (cr * gr - ci * gi),
            ar * ui + ai * ur + (cr * gi + ci * gr),
        ];
        if RESCALE {
            self.exponent[j] += rescale_by_power_of_two(&mut v);
        }
        [self.u.re[j], self.u.im[j], self.g.re[j], self.g.im[j]] = v;
    }

    fn lane(&self, j: usize) -> [f64; 4] {
        [self.u.re[j], self.u.im[j], self.g.re[j], self.g.im[j]]
    }
}

/// One segment's `(sin kL, cos kL)` per frequency of a block, and, for a segment whose
/// modulus depends on frequency, its `z` and `-1 / z` per frequency.
struct SegmentLanes {
    sin: Lanes,
    cos: Lanes,
    impedance: Lanes,
    minus_admittance: Lanes,
}

impl SegmentLanes {
    /// `(sin kL, cos kL)` over the block from `omega_first`: the seed directly, then by
    /// angle addition (`sin(x + h) = sin x cos h + cos x sin h`,
    /// `cos(x + h) = cos x cos h - sin x sin h`), `STRIDE` independent rotations at a time
    /// where they can be (see [`STRIDE`]).
    #[inline]
    fn evaluate(&mut self, w: &WaveSegment, omega_first: f64) {
        let (s0, c0) = sin_cos(w.slowness_s_m * (omega_first * w.length_m));
        let (s, c) = (&mut self.sin, &mut self.cos);
        s.re[0] = s0.re;
        s.im[0] = s0.im;
        c.re[0] = c0.re;
        c.im[0] = c0.im;
        // Lanes [width, 2 width) from lanes [0, width) by `width` steps, width = 1, 2, 4, ...,
        // then every chunk of STRIDE lanes from the one before by STRIDE steps.
        let mut width = 1;
        for (level, h) in w.rotations.iter().enumerate() {
            let chunks = if level < STRIDE_LEVELS {
                1
            } else {
                LANES / STRIDE - 1
            };
            for chunk in 0..chunks {
                let at = width + chunk * width;
                let (s_re_prev, s_re) = s.re.split_at_mut(at);
                let (s_im_prev, s_im) = s.im.split_at_mut(at);
                let (c_re_prev, c_re) = c.re.split_at_mut(at);
                let (c_im_prev, c_im) = c.im.split_at_mut(at);
                let from = at - width;
                let (hs, hc) = (h.sin, h.cos);
                for l in 0..width {
                    let (sr, si) = (s_re_prev[from + l], s_im_prev[from + l]);
                    let (cr, ci) = (c_re_prev[from + l], c_im_prev[from + l]);
                    s_re[l] = sr * hc.re - si * hc.im + (cr * hs.re - ci * hs.im);
                    s_im[l] = sr * hc.im + si * hc.re + (cr * hs.im + ci * hs.re);
                    c_re[l] = cr * hc.re - ci * hc.im - (sr * hs.re - si * hs.im);
                    c_im[l] = cr * hc.im + ci * hc.re - (sr * hs.im + si * hs.re);
                }
            }
            if level < STRIDE_LEVELS {
                width *= 2;
            }
        }
    }

    /// `(sin kL, cos kL)`, `z` and `-1 / z` of a segment of frequency-dependent modulus at
    /// every frequency of the block, evaluated directly (its `kL` is not linear in omega).
    #[inline]
    fn evaluate_frequency_dependent(
        &mut self,
        d: &FrequencyDependent,
        unperturbed: &FrequencyDependentLanes,
        omega: &[f64; LANES],
    ) {
        for (j, &w) in omega.iter().enumerate() {
            let kl = unperturbed.slowness_s_m[j] * (w * d.length_over_root_scale_m);
            let (s, c) = sin_cos(kl);
            let z = unperturbed.modulus_times_slowness[j] * d.area_times_root_scale_m2;
            let y = -C64::new(1.0, 0.0) / z;
            (self.sin.re[j], self.sin.im[j]) = (s.re, s.im);
            (self.cos.re[j], self.cos.im[j]) = (c.re, c.im);
            (self.impedance.re[j], self.impedance.im[j]) = (z.re, z.im);
            (self.minus_admittance.re[j], self.minus_admittance.im[j]) = (y.re, y.im);
        }
    }

    /// [`SegmentLanes::apply`] with the impedance of each frequency (after
    /// [`SegmentLanes::evaluate_frequency_dependent`]).
    #[inline]
    fn apply_frequency_dependent<const RESCALE: bool>(&self, x: &mut States, v: &mut States) {
        for j in 0..LANES {
            let (sr, si) = (self.sin.re[j], self.sin.im[j]);
            let (cr, ci) = (self.cos.re[j], self.cos.im[j]);
            let (zr, zi) = (self.impedance.re[j], self.impedance.im[j]);
            let (yr, yi) = (self.minus_admittance.re[j], self.minus_admittance.im[j]);
            let (ar, ai) = (zr * sr - zi * si, zr * si + zi * sr);
            let (br, bi) = (yr * sr - yi * si, yr * si + yi * sr);
            let m = [cr, ci, ar, ai, br, bi];
            x.multiply_lane::<RESCALE>(j, &m);
            v.multiply_lane::<RESCALE>(j, &m);
        }
    }

    /// Multiplies both states by the segment `w`'s matrix at every frequency of the block
    /// starting at `omega[0]`, renormalising them if `RESCALE`: by the recurrence of
    /// [`SegmentLanes::evaluate`], or directly for a frequency-dependent modulus.
    #[inline]
    fn advance<const RESCALE: bool>(
        &mut self,
        w: &WaveSegment,
        frequency_dependent: &[Option<FrequencyDependentLanes>],
        omega: &[f64; LANES],
        x: &mut States,
        v: &mut States,
    ) {
        match &w.frequency_dependent {
            None => {
                self.evaluate(w, omega[0]);
                self.apply::<RESCALE>(w, x, v);
            }
            Some(d) => {
                let unperturbed = frequency_dependent[d.position]
                    .as_ref()
                    .expect("lanes of every frequency-dependent cell position");
                self.evaluate_frequency_dependent(d, unperturbed, omega);
                self.apply_frequency_dependent::<RESCALE>(x, v);
            }
        }
    }

    /// Multiplies both states by the segment's matrix `[[c, -y sin kL], [z sin kL, c]]` at
    /// every frequency (scaled variables, see [`States`]), and, if `RESCALE`, renormalises
    /// them.
    #[inline]
    fn apply<const RESCALE: bool>(&self, w: &WaveSegment, x: &mut States, v: &mut States) {
        let (zr, zi) = (w.impedance_per_omega.re, w.impedance_per_omega.im);
        let (yr, yi) = (
            w.minus_admittance_per_omega.re,
            w.minus_admittance_per_omega.im,
        );
        for j in 0..LANES {
            let (sr, si) = (self.sin.re[j], self.sin.im[j]);
            let (cr, ci) = (self.cos.re[j], self.cos.im[j]);
            let (ar, ai) = (zr * sr - zi * si, zr * si + zi * sr);
            let (br, bi) = (yr * sr - yi * si, yr * si + yi * sr);
            let m = [cr, ci, ar, ai, br, bi];
            x.multiply_lane::<RESCALE>(j, &m);
            v.multiply_lane::<RESCALE>(j, &m);
        }
    }
}

/// The angular frequencies of a block (lanes past the grid's end continue it and are
/// discarded).
struct BlockFrequencies {
    omega: [f64; LANES],
}

/// What every block reads.
struct Context<'a> {
    mount: &'a Mount,
    first_cell: Vec<Segment>,
    grid: &'a FrequencyGrid,
    damping: Damping,
    waves: &'a [WaveSegment],
    samples: usize,
    cells: usize,
    per_cell: usize,
    plan: BatchPlan,
}

impl Context<'_> {
    /// The points of the block of frequencies starting at grid index `first`.
    fn block(&self, first: usize) -> Vec<EnsemblePoint> {
        let count = LANES.min(self.grid.points() - first);
        let mut frequencies = BlockFrequencies {
            omega: [0.0; LANES],
        };
        for j in 0..LANES {
            frequencies.omega[j] = omega_rad_s(self.grid.frequency_hz(first + j));
        }
        let product = |segments: &[Segment], omega: f64| {
            segments.iter().fold(TransferMatrix::identity(), |t, s| {
                s.transfer_matrix(omega, self.damping) * t
            })
        };
        let engine: Vec<TransferMatrix> = frequencies
            .omega
            .iter()
            .map(|&w| product(self.mount.engine_end(), w))
            .collect();
        let receiver: Vec<TransferMatrix> = frequencies
            .omega
            .iter()
            .map(|&w| product(self.mount.receiver_end(), w))
            .collect();

        // The localisation chain starts at the dominant eigenvector of its first cell and
        // is measured in that cell's eigenbasis, in the scaled variables (u, F / omega), as
        // `localisation_factor` does.
        let mut v = States::zero();
        let mut log_at_batch_start = [0.0f64; LANES];
        let starts: Vec<ChainStart> = (0..LANES)
            .map(|j| {
                let w = frequencies.omega[j];
                let start = ChainStart::new(&scaled(&product(&self.first_cell, w), w));
                [v.u.re[j], v.u.im[j], v.g.re[j], v.g.im[j]] = start.state;
                log_at_batch_start[j] = start.ln_measure(&start.state);
                start
            })
            .collect();
        let batches = self.plan.batches();
        let mut batch_logs = vec![[0.0f64; LANES]; batches];
        let mut batch = 0;
        let mut next_boundary = self.plan.start(1);

        let mut db = vec![0.0f64; count * self.samples];
        let mut sum_magnitude = [0.0f64; LANES];
        let mut segment = SegmentLanes {
            sin: Lanes::zero(),
            cos: Lanes::zero(),
            impedance: Lanes::zero(),
            minus_admittance: Lanes::zero(),
        };
        let frequency_dependent: Vec<Option<FrequencyDependentLanes>> = self
            .mount
            .cell()
            .iter()
            .map(|s| {
                s.is_frequency_dependent(self.damping)
                    .then(|| FrequencyDependentLanes::new(s, self.damping, &frequencies.omega))
            })
            .collect();
        let per_sample = self.cells * self.per_cell;
        for sample in 0..self.samples {
            // x carries the second column of the product, T e2, from the engine end (scaled
            // variables).
            let mut x = States::zero();
            for (j, t) in engine.iter().enumerate() {
                let w = frequencies.omega[j];
                x.u.re[j] = t[(0, 1)].re;
                x.u.im[j] = t[(0, 1)].im;
                x.g.re[j] = t[(1, 1)].re / w;
                x.g.im[j] = t[(1, 1)].im / w;
            }
            let waves = &self.waves[sample * per_sample..(sample + 1) * per_sample];
            for (k, cell) in waves.chunks_exact(self.per_cell).enumerate() {
                let (last, rest) = cell.split_last().expect("a cell has a segment");
                for w in rest {
                    segment.advance::<false>(
                        w,
                        &frequency_dependent,
                        &frequencies.omega,
                        &mut x,
                        &mut v,
                    );
                }
                segment.advance::<true>(
                    last,
                    &frequency_dependent,
                    &frequencies.omega,
                    &mut x,
                    &mut v,
                );
                let g = (sample * self.cells + k) as u64;
                if g + 1 == next_boundary {
                    for j in 0..LANES {
                        let log = v.exponent[j] as f64 * std::f64::consts::LN_2
                            + starts[j].ln_measure(&v.lane(j));
                        batch_logs[batch][j] = log - log_at_batch_start[j];
                        log_at_batch_start[j] = log;
                    }
                    batch += 1;
                    next_boundary = self.plan.start(batch + 1);
                }
            }
            for j in 0..count {
                // T22 = (R T_cells E e2)_2 = R21 x_u + R22 omega x_G, times 2^exponent.
                let r = &receiver[j];
                let t22 = r[(1, 0)] * C64::new(x.u.re[j], x.u.im[j])
                    + r[(1, 1)] * frequencies.omega[j] * C64::new(x.g.re[j], x.g.im[j]);
                let n2 = t22.norm_sqr();
                let exponent = x.exponent[j];
                let ln_t22 = exponent as f64 * std::f64::consts::LN_2 + 0.5 * n2.ln();
                db[j * self.samples + sample] = -20.0 * std::f64::consts::LOG10_E * ln_t22;
                // |TR| = 2^-exponent / |T22 / 2^exponent|; beyond +-2000 it is 0 or inf in f64.
                let power = 2f64.powi((-exponent).clamp(-2000, 2000) as i32);
                sum_magnitude[j] += power / n2.sqrt();
            }
        }

        let cell = self.mount.continuum_cell(self.damping);
        (0..count)
            .map(|j| {
                let f = self.grid.frequency_hz(first + j);
                let w = frequencies.omega[j];
                let periodic = transmissibility(
                    &self.mount.transfer_matrix(w, self.damping),
                    TransmissibilityKind::Acceleration,
                    EndCondition::Free,
                    w,
                );
                let mu = propagation_constant(&cell.transfer_matrix(w));
                let values = &mut db[j * self.samples..(j + 1) * self.samples];
                let n = values.len() as f64;
                let mean_db = values.iter().sum::<f64>() / n;
                let (min_db, max_db) = values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                        (lo.min(x), hi.max(x))
                    });
                let localisation: Localisation =
                    self.plan.finish(batch_logs.iter().map(|logs| logs[j]));
                EnsemblePoint {
                    frequency_hz: f,
                    periodic_db: 20.0 * periodic.norm().log10(),
                    mean_db,
                    mean_magnitude_db: 20.0 * (sum_magnitude[j] / n).log10(),
                    p5_db: percentile(values, 5.0),
                    median_db: percentile(values, 50.0),
                    p95_db: percentile(values, 95.0),
                    min_db,
                    max_db,
                    localisation_np: localisation.factor_np,
                    localisation_error_np: localisation.standard_error_np,
                    periodic_alpha_np: mu.alpha_np,
                    periodic_beta_rad: mu.beta_rad,
                }
            })
            .collect()
    }
}

/// The `p`-th percentile of `values` (reordered), interpolating linearly between the closest
/// ranks: rank `p / 100 (n - 1)` of the sorted values (numpy's default, Hyndman and Fan's
/// definition 7).
pub(crate) fn percentile(values: &mut [f64], p: f64) -> f64 {
    let rank = p / 100.0 * (values.len() - 1) as f64;
    let lo = rank.floor() as usize;
    let frac = rank - lo as f64;
    let (_, &mut at_lo, above) = values.select_nth_unstable_by(lo, f64::total_cmp);
    if frac == 0.0 || above.is_empty() {
        return at_lo;
    }
    let next = above.iter().copied().fold(f64::INFINITY, f64::min);
    at_lo + frac * (next - at_lo)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_between_ranks() {
        let mut v: Vec<f64> = (0..11).rev().map(f64::from).collect();
        assert_eq!(percentile(&mut v, 50.0), 5.0);
        assert_eq!(percentile(&mut v, 5.0), 0.5);
        assert_eq!(percentile(&mut v, 95.0), 9.5);
        assert_eq!(percentile(&mut [3.0], 95.0), 3.0);
        let mut w = [4.0, 1.0];
        assert_eq!(percentile(&mut w, 50.0), 2.5);
    }

    /// The recurrence against direct evaluation of `sin kL`, `cos kL` over a block, for a
    /// lightly and a heavily damped segment far up in frequency: 15 rotations of a few
    /// roundings each stay within 1e-14 of the values' size.
    #[test]
    fn recurrence_drift_is_bounded() {
        use crate::material::Material;
        for (name, eta, f0) in [
            ("rubber", 0.1, 4900.0),
            ("aluminium", 0.001, 10.0),
            ("rubber", 0.0, 1000.0),
        ] {
            let segment = Segment {
                material: Material {
                    loss_factor: eta,
                    ..Material::builtin(name).expect("built-in")
                },
                diameter_m: 0.043,
                length_m: 0.015,
            };
            let step = omega_rad_s(2.5);
            let w = WaveSegment::new(&segment, &segment, 0, Damping::Hysteretic, step);
            let mut lanes = SegmentLanes {
                sin: Lanes::zero(),
                cos: Lanes::zero(),
                impedance: Lanes::zero(),
                minus_admittance: Lanes::zero(),
            };
            let omega0 = omega_rad_s(f0);
            lanes.evaluate(&w, omega0);
            let mut worst = 0.0f64;
            for j in 0..LANES {
                let kl = w.slowness_s_m * ((omega0 + j as f64 * step) * w.length_m);
                let (s, c) = (kl.sin(), kl.cos());
                let size = s.norm().max(c.norm());
                worst = worst
                    .max((C64::new(lanes.sin.re[j], lanes.sin.im[j]) - s).norm() / size)
                    .max((C64::new(lanes.cos.re[j], lanes.cos.im[j]) - c).norm() / size);
            }
            eprintln!("{name}, eta {eta}, from {f0} Hz: drift {worst:e}");
            assert!(worst < 1e-14, "{name} eta {eta}: drift {worst:e}");
        }
    }
}
