//! The random perturbation of a mount's cells: the distribution of the relative deviations,
//! the seeded draws, and one realisation of a disordered mount.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::mount::Mount;
use crate::tmm::{Damping, EndCondition, Segment, TransferMatrix, TransmissibilityKind, C64};

/// Why a disorder study cannot run: the parameter (`sigma`, `samples`, `f_min_hz`,
/// `f_max_hz`, `points`, `damping`, `cells`, `batches`) and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{parameter}: {reason}")]
pub struct DisorderError {
    /// The offending parameter, by its name in this module's API.
    pub parameter: &'static str,
    /// Why it is rejected.
    pub reason: String,
}

impl DisorderError {
    /// An error of `parameter` for `reason`.
    pub fn new(parameter: &'static str, reason: impl Into<String>) -> Self {
        DisorderError {
            parameter,
            reason: reason.into(),
        }
    }
}

/// The distribution of each relative deviation `d`. Both have mean 0 and standard deviation
/// `sigma`, and both are bounded, so that a parameter `p (1 + d)` stays positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distribution {
    /// A normal distribution truncated at `|d| <= 3 sigma` (values beyond are redrawn) and
    /// scaled so that the truncated distribution's standard deviation is exactly `sigma`:
    /// the underlying normal has the standard deviation `sigma * 3 / t` with `t` the root of
    /// `9 v(t) = t^2`, where `v(t) = 1 - 2 t phi(t) / (2 Phi(t) - 1)` is the variance of a
    /// standard normal truncated at `+-t` (`t = 2.9545...`, so `3 / t = 1.0154...`). A
    /// normal truncated at 3 standard deviations without the scaling would have a standard
    /// deviation 1.3 % below `sigma`.
    Normal,
    /// A uniform distribution on `[-sqrt(3) sigma, sqrt(3) sigma]`.
    Uniform,
}

impl Distribution {
    /// The largest `|d|` the distribution can draw, in units of `sigma`: 3 for the
    /// truncated normal, `sqrt(3)` for the uniform.
    pub fn bound_in_sigmas(&self) -> f64 {
        match self {
            Distribution::Normal => 3.0,
            Distribution::Uniform => 3f64.sqrt(),
        }
    }

    /// Its name, `normal` or `uniform`.
    pub fn name(&self) -> &'static str {
        match self {
            Distribution::Normal => "normal",
            Distribution::Uniform => "uniform",
        }
    }
}

/// The truncation point `t` of the standard normal behind [`Distribution::Normal`]: the root
/// of `9 v(t) = t^2` (see there), so that `3 sigma / t` times a standard normal truncated at
/// `+-t` has the standard deviation `sigma` and the bound `3 sigma`.
pub(crate) const NORMAL_TRUNCATION: f64 = 2.954_538_559_349_336;

/// A checked disorder: the size and the distribution of the relative deviations, and the
/// seed of their generator.
///
/// Every cell segment's length, diameter and Young's modulus is multiplied by its own
/// `1 + d`, `d` drawn independently per parameter, segment, cell and sample: `L' = L (1 + d_L)`,
/// `D' = D (1 + d_D)`, `E' = E (1 + d_E)`. Densities and loss factors are not perturbed, nor
/// are the mount's end segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disorder {
    sigma: f64,
    distribution: Distribution,
    seed: u64,
}

impl Disorder {
    /// A disorder of standard deviation `sigma` (relative, dimensionless). Rejects a
    /// negative or non-finite `sigma`, and one so large that a parameter could reach zero or
    /// below (`sigma >= 1/3` for the normal, `sigma >= 1/sqrt(3)` for the uniform).
    pub fn new(sigma: f64, distribution: Distribution, seed: u64) -> Result<Self, DisorderError> {
        if !sigma.is_finite() || sigma < 0.0 {
            return Err(DisorderError::new(
                "sigma",
                format!("must be finite and not negative (got {sigma})"),
            ));
        }
        let bound = distribution.bound_in_sigmas();
        if bound * sigma >= 1.0 {
            return Err(DisorderError::new(
                "sigma",
                format!(
                    "{sigma} is too large for the {} distribution: its deviations reach {:.4} \
                     (+-{} sigma), so a length, diameter or modulus could become zero or negative; \
                     it must be below {:.6}",
                    distribution.name(),
                    bound * sigma,
                    if distribution == Distribution::Normal {
                        "3"
                    } else {
                        "sqrt(3)"
                    },
                    1.0 / bound
                ),
            ));
        }
        Ok(Disorder {
            sigma,
            distribution,
            seed,
        })
    }

    /// No disorder: every realisation is the periodic mount.
    pub fn none() -> Self {
        Disorder {
            sigma: 0.0,
            distribution: Distribution::Normal,
            seed: 0,
        }
    }

    /// The standard deviation of each relative deviation (dimensionless).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The distribution of the deviations.
    pub fn distribution(&self) -> Distribution {
        self.distribution
    }

    /// The seed of the generator.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The generator of sample `sample`: ChaCha8 keyed by the seed, on the stream numbered
    /// by the sample. Sample `i`'s draws are therefore the same whatever the number of
    /// samples, the order in which samples are evaluated or the number of threads.
    pub(crate) fn generator(&self, sample: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(sample);
        rng
    }

    /// One relative deviation drawn from `rng`.
    pub(crate) fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self.distribution {
            Distribution::Normal => loop {
                let z: f64 = rng.sample(StandardNormal);
                if z.abs() <= NORMAL_TRUNCATION {
                    break self.sigma * (3.0 / NORMAL_TRUNCATION) * z;
                }
            },
            Distribution::Uniform => {
                let u: f64 = rng.random_range(-1.0..1.0);
                self.sigma * 3f64.sqrt() * u
            }
        }
    }

    /// The deviations of the next segment from `rng`, drawn in the order length, diameter,
    /// modulus.
    pub(crate) fn draw_segment(&self, rng: &mut ChaCha8Rng) -> RelativeDeviation {
        let length = self.draw(rng);
        let diameter = self.draw(rng);
        let modulus = self.draw(rng);
        RelativeDeviation {
            length,
            diameter,
            modulus,
        }
    }
}

/// The relative deviations of one segment's parameters (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelativeDeviation {
    /// `d_L`: the length becomes `L (1 + d_L)`.
    pub length: f64,
    /// `d_D`: the diameter becomes `D (1 + d_D)`.
    pub diameter: f64,
    /// `d_E`: Young's modulus becomes `E (1 + d_E)`.
    pub modulus: f64,
}

impl RelativeDeviation {
    /// The perturbed segment. With every deviation zero it is `segment` bit for bit.
    pub fn apply(&self, segment: &Segment) -> Segment {
        let mut out = segment.clone();
        out.length_m = segment.length_m * (1.0 + self.length);
        out.diameter_m = segment.diameter_m * (1.0 + self.diameter);
        out.material = segment.material.with_modulus_scaled(1.0 + self.modulus);
        out
    }
}

/// The perturbed cells of a chain drawn from one sample's generator, cell after cell: cell
/// `k` of sample `i` does not depend on how many cells are drawn after it.
pub(crate) struct CellDraws<'a> {
    cell: &'a [Segment],
    disorder: Disorder,
    rng: ChaCha8Rng,
}

impl<'a> CellDraws<'a> {
    pub(crate) fn new(cell: &'a [Segment], disorder: &Disorder, sample: u64) -> Self {
        CellDraws {
            cell,
            disorder: *disorder,
            rng: disorder.generator(sample),
        }
    }

    /// The next cell's segments, written into `out` (same length as the cell).
    pub(crate) fn next_into(&mut self, out: &mut [Segment]) {
        for (segment, perturbed) in self.cell.iter().zip(out.iter_mut()) {
            let d = self.disorder.draw_segment(&mut self.rng);
            *perturbed = d.apply(segment);
        }
    }
}

/// One realisation of a disordered mount: sample `i` of a [`Disorder`], with its own
/// perturbed cells between the mount's unperturbed end segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Realisation {
    engine_end: Vec<Segment>,
    cells: Vec<Vec<Segment>>,
    receiver_end: Vec<Segment>,
}

impl Realisation {
    /// Sample `sample` of `mount` under `disorder`.
    pub fn draw(mount: &Mount, disorder: &Disorder, sample: u64) -> Self {
        let mut draws = CellDraws::new(mount.cell(), disorder, sample);
        let cells = (0..mount.cells())
            .map(|_| {
                let mut cell = mount.cell().to_vec();
                draws.next_into(&mut cell);
                cell
            })
            .collect();
        Realisation {
            engine_end: mount.engine_end().to_vec(),
            cells,
            receiver_end: mount.receiver_end().to_vec(),
        }
    }

    /// The perturbed cells, engine side first, each engine side first.
    pub fn cells(&self) -> &[Vec<Segment>] {
        &self.cells
    }

    /// The overall transfer matrix `T_receiver_end T_cell,N ... T_cell,1 T_engine_end` at
    /// `omega_rad_s`, evaluated in the same order of operations as
    /// [`Mount::transfer_matrix`], so that without disorder it is that matrix bit for bit.
    pub fn transfer_matrix(&self, omega_rad_s: f64, damping: Damping) -> TransferMatrix {
        let product = |segments: &[Segment]| {
            segments.iter().fold(TransferMatrix::identity(), |t, s| {
                s.transfer_matrix(omega_rad_s, damping) * t
            })
        };
        let mut t = product(&self.engine_end);
        for cell in &self.cells {
            t = product(cell) * t;
        }
        product(&self.receiver_end) * t
    }

    /// The acceleration transmissibility `a_N / a_0 = 1 / T22` with the receiver end free
    /// (docs/physics.md, section 2), through [`crate::tmm::transmissibility`].
    pub fn transmissibility(&self, omega_rad_s: f64, damping: Damping) -> C64 {
        crate::tmm::transmissibility(
            &self.transfer_matrix(omega_rad_s, damping),
            TransmissibilityKind::Acceleration,
            EndCondition::Free,
            omega_rad_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The truncation constant solves `9 v(t) = t^2`: Simpson's rule on the truncated
    /// standard normal's second moment.
    #[test]
    fn truncated_normal_has_standard_deviation_sigma() {
        let t = NORMAL_TRUNCATION;
        let n = 20_000;
        let h = 2.0 * t / n as f64;
        let (mut mass, mut second) = (0.0, 0.0);
        for i in 0..=n {
            let z = -t + h * i as f64;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let density = (-0.5 * z * z).exp();
            mass += w * density;
            second += w * z * z * density;
        }
        let variance = second / mass;
        assert!((9.0 * variance / (t * t) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn draws_are_bounded_and_have_standard_deviation_sigma() {
        for distribution in [Distribution::Normal, Distribution::Uniform] {
            let disorder = Disorder::new(0.1, distribution, 7).expect("valid");
            let mut rng = disorder.generator(3);
            let n = 200_000;
            let (mut sum, mut sum2, mut max) = (0.0, 0.0, 0.0f64);
            for _ in 0..n {
                let d = disorder.draw(&mut rng);
                sum += d;
                sum2 += d * d;
                max = max.max(d.abs());
            }
            let mean = sum / n as f64;
            let sd = (sum2 / n as f64 - mean * mean).sqrt();
            assert!(max <= distribution.bound_in_sigmas() * 0.1 + 1e-15);
            // The standard error of a sample standard deviation is about sd / sqrt(2 n),
            // 1.6e-4 here: 5 of them.
            assert!((sd - 0.1).abs() < 8e-4, "{distribution:?}: sd {sd}");
            assert!(mean.abs() < 5.0 * 0.1 / (n as f64).sqrt(), "mean {mean}");
        }
    }
}
