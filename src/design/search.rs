//! The search: a Latin-hypercube start over the whole design space, evaluated in parallel
//! (and splittable into shards), then Nelder-Mead (argmin) from the best distinct starts
//! over their continuous variables, with the cell count and materials held.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::candidate::{
    continuous_coordinates, decode, linear_about_rest, model_with_mount, properties, violations,
    Design, Properties, Violation,
};
use super::objective::objective_value;
use super::spec::DesignProblem;
use super::workflow::{nelder_mead, penalised_cost};
use crate::error::{Error, Result};
use crate::linear::LinearModel;
use crate::scene::MountFile;

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Where it came from: `start N`, `refined from start N`, or a baseline's label.
    pub origin: String,
    /// Its unit coordinates (empty for a baseline).
    pub x: Vec<f64>,
    /// The design.
    pub design: Design,
    /// Its properties (None if its model could not be built).
    pub properties: Option<Properties>,
    /// The constraints it breaks (empty: feasible).
    pub violations: Vec<Violation>,
    /// The objective (m/s^2, or one minus the coverage); None if not evaluated.
    pub objective: Option<f64>,
    /// Why it could not be evaluated, if so.
    pub error: Option<String>,
}

impl Evaluation {
    /// Feasible and evaluated.
    pub fn is_feasible(&self) -> bool {
        self.violations.is_empty() && self.objective.is_some()
    }

    /// The sum of the relative excesses of its violations.
    pub fn total_excess(&self) -> f64 {
        if self.error.is_some() {
            return f64::INFINITY;
        }
        self.violations.iter().map(|v| v.excess).sum()
    }

    /// The ranking key: feasible candidates by objective first, then the others by their
    /// total excess.
    pub fn rank_key(&self) -> (u8, f64) {
        match (self.is_feasible(), self.objective) {
            (true, Some(o)) => (0, o),
            _ => (1, self.total_excess()),
        }
    }
}

/// Evaluates a design in the problem's scene. `always_objective`: evaluate the objective of
/// an infeasible candidate too (the refinement's penalty needs it).
pub fn evaluate_mount(
    problem: &DesignProblem,
    origin: String,
    x: Vec<f64>,
    design: Design,
    violations_in: Vec<Violation>,
    always_objective: bool,
) -> Evaluation {
    let file = design.mount_file("", &problem.spec.materials);
    evaluate_file(
        problem,
        origin,
        x,
        design,
        &file,
        violations_in,
        always_objective,
    )
}

/// Evaluates a mount file (which may define its own materials) whose cell is `design`.
pub fn evaluate_file(
    problem: &DesignProblem,
    origin: String,
    x: Vec<f64>,
    design: Design,
    file: &MountFile,
    mut violations_in: Vec<Violation>,
    always_objective: bool,
) -> Evaluation {
    let failed = |error: String, violations: Vec<Violation>| Evaluation {
        origin: origin.clone(),
        x: x.clone(),
        design: design.clone(),
        properties: None,
        violations,
        objective: None,
        error: Some(error),
    };
    let (mount, model) = match model_with_mount(problem, file) {
        Ok(v) => v,
        Err(e) => return failed(e.to_string(), violations_in),
    };
    let reference = LinearModel::assemble(&model);
    let props = match properties(&mount, &reference) {
        Ok(p) => p,
        Err(e) => return failed(e.to_string(), violations_in),
    };
    let linear = match linear_about_rest(&model, &reference) {
        Ok(linear) => linear,
        Err(e) => {
            return Evaluation {
                properties: Some(props),
                ..failed(e.to_string(), violations_in)
            }
        }
    };
    violations_in.extend(violations(&problem.constraints, &props));
    let objective = if violations_in.is_empty() || always_objective {
        let value = objective_value(
            &problem.objective,
            &mount,
            &model,
            &linear,
            problem.search.base_step_rpm,
            problem.search.points_per_half_width,
        );
        if !value.is_finite() {
            return Evaluation {
                properties: Some(props),
                ..failed(
                    format!("the objective is not finite ({value})"),
                    violations_in,
                )
            };
        }
        Some(value)
    } else {
        None
    };
    Evaluation {
        origin,
        x,
        design,
        properties: Some(props),
        violations: violations_in,
        objective,
        error: None,
    }
}

/// Evaluates unit coordinates.
pub fn evaluate_point(
    problem: &DesignProblem,
    origin: String,
    x: Vec<f64>,
    always: bool,
) -> Evaluation {
    let (design, v) = decode(problem, &x);
    evaluate_mount(problem, origin, x, design, v.into_iter().collect(), always)
}

/// A Latin-hypercube sample of `n` points in `[0, 1)^dims`: each coordinate's `n` strata
/// are used once, in an order drawn from `seed`, with a uniform offset inside each.
pub fn latin_hypercube(n: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        for (p, s) in points.iter_mut().zip(strata) {
            p[d] = (s as f64 + rng.random::<f64>()) / n as f64;
        }
    }
    points
}

/// Why a shard's text `I/N` is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Not of the form `I/N`.
    #[error("expected I/N, such as 2/8 (got \"{0}\")")]
    Syntax(String),
    /// `I` or `N` is not a whole number.
    #[error("\"{part}\" is not a whole number (in \"{text}\")")]
    NotANumber {
        /// The offending part.
        part: String,
        /// The whole text.
        text: String,
    },
    /// Not `1 <= I <= N`.
    #[error("needs 1 <= I <= N (got {index}/{count})")]
    OutOfRange {
        /// `I`.
        index: usize,
        /// `N`.
        count: usize,
    },
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        Shard::parse(s)
    }
}

/// Why shard outputs cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no shard files given")]
    NoParts,
    /// A shard of the study is in none of the files.
    #[error("shard {shard}/{count} is missing")]
    Missing {
        /// The missing shard, 1-based.
        shard: usize,
        /// Out of how many.
        count: usize,
    },
    /// The files together do not hold every start once.
    #[error("the shards do not hold each of the study's {samples} starts exactly once ({records} records)")]
    NotExactlyOnce {
        /// The study's number of starts.
        samples: usize,
        /// The records the files hold.
        records: usize,
    },
    /// A file's field contradicts the others (the error names the file and the field).
    #[error(transparent)]
    File(#[from] Error),
}

/// A deterministic part of a study: shard `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `I/N` with `1 <= I <= N`.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Syntax(s.to_string()))?;
        let parse = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| ShardError::NotANumber {
                    part: t.to_string(),
                    text: s.to_string(),
                })
        };
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Whether item `i` (0-based) belongs to this shard: items are dealt round-robin.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

/// The start stage's output: every start this shard owns, evaluated (a cell design's
/// [`Evaluation`]s by default, a placement's otherwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidates<E = Evaluation> {
    /// The spec as written (a merge refuses shards of different specs).
    pub spec: serde_json::Value,
    /// The number of start samples of the whole study.
    pub samples: usize,
    /// The shards this file holds, 1-based, ascending.
    pub shards: Vec<usize>,
    /// Out of how many.
    pub shard_count: usize,
    /// `(start index, evaluation)`, ascending by index.
    pub starts: Vec<(usize, E)>,
}

/// Evaluates the starts of `shard` in parallel; `progress` is called once per start.
pub fn evaluate_starts(
    problem: &DesignProblem,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> Result<Candidates> {
    super::workflow::sample_shard(problem, shard, progress)
}

/// Combines shard outputs: the same spec and sample count, each shard once, all shards
/// present. The result is what one unsharded run writes. `names` label the inputs in
/// errors.
pub fn merge<E: Clone>(parts: Vec<(String, Candidates<E>)>) -> Result<Candidates<E>, MergeError> {
    let Some((first_name, first)) = parts.first() else {
        return Err(MergeError::NoParts);
    };
    let (spec, samples, count) = (first.spec.clone(), first.samples, first.shard_count);
    if count == 0 || count > samples.max(1) {
        return Err(MergeError::File(Error::field(
            first_name,
            "shard_count",
            format!("must lie in 1..={samples} (the number of starts), got {count}"),
        )));
    }
    let mut seen = vec![None::<String>; count];
    let mut starts = Vec::new();
    for (name, part) in &parts {
        let refuse =
            |field: &str, reason: String| MergeError::File(Error::field(name, field, reason));
        if part.spec != spec {
            return Err(refuse(
                "spec",
                format!("comes from another design spec than {first_name}"),
            ));
        }
        if part.samples != samples {
            return Err(refuse(
                "samples",
                format!(
                    "{} start samples, but {first_name} has {samples}",
                    part.samples
                ),
            ));
        }
        if part.shard_count != count {
            return Err(refuse(
                "shard_count",
                format!(
                    "split in {} shards, but {first_name} in {count}",
                    part.shard_count
                ),
            ));
        }
        for &s in &part.shards {
            if s == 0 || s > count {
                return Err(refuse(
                    "shards",
                    format!("shard {s} of {count} does not exist"),
                ));
            }
            if let Some(other) = &seen[s - 1] {
                return Err(refuse(
                    "shards",
                    format!("shard {s}/{count} is also in {other}"),
                ));
            }
            seen[s - 1] = Some(name.clone());
        }
        for (i, _) in &part.starts {
            let owner = Shard {
                index: 1 + i % count,
                count,
            };
            if !part.shards.contains(&owner.index) || *i >= samples {
                return Err(refuse(
                    "starts",
                    format!(
                        "start {i} does not belong to the shards {:?} of {count}",
                        part.shards
                    ),
                ));
            }
        }
        starts.extend(part.starts.iter().cloned());
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(MergeError::Missing {
            shard: missing + 1,
            count,
        });
    }
    starts.sort_by_key(|(i, _)| *i);
    if starts.len() != samples || starts.iter().enumerate().any(|(k, (i, _))| *i != k) {
        return Err(MergeError::NotExactlyOnce {
            samples,
            records: starts.len(),
        });
    }
    Ok(Candidates {
        spec,
        samples,
        shards: (1..=count).collect(),
        shard_count: count,
        starts,
    })
}

/// Nelder-Mead from `start` (a feasible start's coordinates).
fn refine_one(problem: &DesignProblem, origin: usize, start: &[f64]) -> Option<Evaluation> {
    let free = continuous_coordinates(problem);
    if free.is_empty() {
        return None;
    }
    let y0: Vec<f64> = free.iter().map(|&i| start[i]).collect();
    // The continuous coordinates `y` put into the start's.
    let point = |y: &[f64]| {
        let mut x = start.to_vec();
        for (&i, &v) in free.iter().zip(y) {
            x[i] = v;
        }
        x
    };
    // The penalty's epsilon keeps a perfect stop-band coverage (objective 0) from
    // outweighing any constraint excess.
    let cost = |y: &[f64]| {
        let e = evaluate_point(problem, String::new(), point(y), true);
        penalised_cost(y, e.objective, e.total_excess(), 1e-6)
    };
    let origin_text = format!("refined from start {origin}");
    let outcome = nelder_mead(&y0, 1e-6, problem.search.iterations, cost);
    let best = match outcome {
        Ok(best) => best,
        Err(e) => {
            // The start stays in the ranking on its own; this record says why it has no
            // refinement (it counts as not evaluated, so it cannot win).
            let mut failed = evaluate_point(problem, origin_text, start.to_vec(), false);
            failed.objective = None;
            failed.error = Some(format!("Nelder-Mead failed: {e}"));
            return Some(failed);
        }
    };
    // No best point only when no iteration ran (a spec with zero iterations): then there is
    // no refinement to report.
    let best = best?;
    let mut x = start.to_vec();
    for (&i, &v) in free.iter().zip(&best) {
        x[i] = v.clamp(0.0, 1.0);
    }
    Some(evaluate_point(problem, origin_text, x, false))
}

/// The starts to refine: the best feasible start of each distinct cell count and material
/// choice, the `count` best of those.
pub fn refinement_starts(candidates: &Candidates, count: usize) -> Vec<(usize, Vec<f64>)> {
    if count == 0 {
        return Vec::new();
    }
    let mut feasible: Vec<&(usize, Evaluation)> = candidates
        .starts
        .iter()
        .filter(|(_, e)| e.is_feasible())
        .collect();
    feasible.sort_by(|a, b| {
        a.1.rank_key()
            .partial_cmp(&b.1.rank_key())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut kinds: Vec<(usize, Vec<String>)> = Vec::new();
    let mut out = Vec::new();
    for (i, e) in feasible {
        let kind = (
            e.design.cells,
            e.design.cell.iter().map(|s| s.material.clone()).collect(),
        );
        if kinds.contains(&kind) {
            continue;
        }
        kinds.push(kind);
        out.push((*i, e.x.clone()));
        if out.len() == count {
            break;
        }
    }
    out
}

/// Refines the starts in parallel.
pub fn refine(
    problem: &DesignProblem,
    starts: &[(usize, Vec<f64>)],
    progress: &(dyn Fn() + Sync),
) -> Vec<Evaluation> {
    starts
        .par_iter()
        .filter_map(|(i, x)| {
            let r = refine_one(problem, *i, x);
            progress();
            r
        })
        .collect()
}

/// Evaluates the baselines (their constraint violations are reported, not enforced).
pub fn evaluate_baselines(problem: &DesignProblem) -> Vec<Evaluation> {
    problem
        .baselines
        .par_iter()
        .map(|b| {
            let design = Design {
                cells: b.mount.cells,
                cell: b.mount.cell.clone(),
            };
            let mut e = evaluate_file(
                problem,
                b.label.clone(),
                Vec::new(),
                design,
                &b.mount,
                Vec::new(),
                true,
            );
            if !b.mount.engine_end.is_empty() || !b.mount.receiver_end.is_empty() {
                e.error = Some("end segments are not supported in a design study".into());
                e.objective = None;
            }
            e
        })
        .collect()
}

/// Sorts evaluations best first.
pub fn rank(evaluations: &mut [Evaluation]) {
    super::workflow::rank(evaluations);
}
