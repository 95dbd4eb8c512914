//! The workflow every design study shares, the cell design's ([`Study`]) and the placement's
//! ([`PlacementStudy`]):
//!
//! 1. the starts, points of the unit hypercube drawn by a Latin hypercube, are dealt
//!    round-robin into shards and a shard's are evaluated in parallel ([`evaluate_shard`]);
//! 2. the shard files ([`Candidates`]) are merged ([`super::merge`]) and read back, checked to
//!    be every start of this very study ([`read_whole_study`]);
//! 3. the evaluated starts are concluded into the study's report
//!    ([`StudyProblem::conclude`]);
//! 4. the winner's scene keeps its steps stable ([`keep_steps_stable`]) and, once written,
//!    must load ([`check_written_scene`]).
//!
//! What differs between the two studies (how a point is evaluated, how the study concludes)
//! is the [`StudyProblem`] each problem implements.

use std::collections::BTreeMap;
use std::path::Path;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;

use super::candidate::{dimensions, Violation};
use super::placement::{PlacementEvaluation, PlacementProblem, PlacementStudy};
use super::search::{evaluate_point, latin_hypercube, Candidates, Evaluation, Shard};
use super::spec::DesignProblem;
use super::study::Study;
use crate::error::{Error, Result};
use crate::linear::LinearModel;
use crate::model::Model;
use crate::progress::Progress;
use crate::scene::{read_json, SceneFile};

/// A design problem as the shared workflow sees it: its starts live in the unit hypercube of
/// its variables, and its evaluated starts conclude into a report.
pub trait StudyProblem: Sync {
    /// One evaluated point.
    type Evaluation: Evaluated + Clone + Send + Serialize + DeserializeOwned;
    /// What the study concludes.
    type Report: Serialize;

    /// The spec file.
    fn spec_path(&self) -> &Path;
    /// The spec as written; shard files carry it, so that a merge refuses a mix of specs.
    fn spec_value(&self) -> Result<serde_json::Value>;
    /// The number of start samples of the whole study.
    fn samples(&self) -> usize;
    /// Overrides the number of start samples (in the spec as written too, which the shard
    /// files carry).
    fn set_samples(&mut self, samples: usize);
    /// The seed of the Latin hypercube.
    fn seed(&self) -> u64;
    /// The number of unit-hypercube coordinates.
    fn dimensions(&self) -> usize;
    /// Evaluates start `index`, at `x`.
    fn evaluate_start(&self, index: usize, x: Vec<f64>) -> Self::Evaluation;
    /// Concludes the study from every start, evaluated.
    fn conclude(
        &self,
        candidates: &Candidates<Self::Evaluation>,
        progress: &dyn Progress,
    ) -> Result<Self::Report>;
}

/// What the workflow reads of an evaluated point, whichever the study.
pub trait Evaluated {
    /// Its unit coordinates.
    fn coordinates(&self) -> &[f64];
    /// The constraints (and targets) it breaks.
    fn violations(&self) -> &[Violation];
    /// Why it could not be evaluated, if so.
    fn error(&self) -> Option<&str>;
    /// Its rank: the feasibility class, then the value within it.
    fn rank_key(&self) -> (u8, f64);
}

/// Both studies' evaluations hold their coordinates, violations and error alike, and rank
/// themselves.
macro_rules! evaluated {
    ($evaluation:ty) => {
        impl Evaluated for $evaluation {
            fn coordinates(&self) -> &[f64] {
                &self.x
            }
            fn violations(&self) -> &[Violation] {
                &self.violations
            }
            fn error(&self) -> Option<&str> {
                self.error.as_deref()
            }
            fn rank_key(&self) -> (u8, f64) {
                <$evaluation>::rank_key(self)
            }
        }
    };
}

evaluated!(Evaluation);
evaluated!(PlacementEvaluation);

/// Evaluates the starts `shard` owns in parallel, calling `step` once per start.
pub fn sample_shard<P: StudyProblem>(
    problem: &P,
    shard: Shard,
    step: &(dyn Fn() + Sync),
) -> Result<Candidates<P::Evaluation>> {
    let n = problem.samples();
    let points = latin_hypercube(n, problem.dimensions(), problem.seed());
    let starts: Vec<(usize, P::Evaluation)> = points
        .into_par_iter()
        .enumerate()
        .filter(|(i, _)| shard.owns(*i))
        .map(|(i, x)| {
            let e = problem.evaluate_start(i, x);
            step();
            (i, e)
        })
        .collect();
    Ok(Candidates {
        spec: problem.spec_value()?,
        samples: n,
        shards: vec![shard.index],
        shard_count: shard.count,
        starts,
    })
}

/// [`sample_shard`] as the stage `starts` of `progress`.
pub fn evaluate_shard<P: StudyProblem>(
    problem: &P,
    shard: Shard,
    progress: &dyn Progress,
) -> Result<Candidates<P::Evaluation>> {
    let owned = (0..problem.samples()).filter(|&i| shard.owns(i)).count();
    progress.begin("starts", owned);
    let candidates = sample_shard(problem, shard, &|| progress.step());
    progress.end();
    candidates
}

/// Reads a candidates file (merged shard outputs) and checks that it is a whole study of this
/// problem: the same spec, the same number of starts, every shard, each start in place.
pub fn read_whole_study<P: StudyProblem>(
    path: &Path,
    problem: &P,
) -> Result<Candidates<P::Evaluation>> {
    let c: Candidates<P::Evaluation> = read_json(path)?;
    if c.spec != problem.spec_value()? {
        return Err(Error::field(
            path,
            "spec",
            format!(
                "these starts were evaluated for another spec than {}",
                problem.spec_path().display()
            ),
        ));
    }
    if c.samples != problem.samples() {
        return Err(Error::field(
            path,
            "samples",
            format!(
                "{} starts, but the study has {}",
                c.samples,
                problem.samples()
            ),
        ));
    }
    if c.shards.len() != c.shard_count || c.starts.len() != c.samples {
        return Err(Error::field(
            path,
            "shards",
            format!(
                "holds {} of {} shards ({} of {} starts): merge every shard first",
                c.shards.len(),
                c.shard_count,
                c.starts.len(),
                c.samples
            ),
        ));
    }
    let dims = problem.dimensions();
    for (k, (i, e)) in c.starts.iter().enumerate() {
        let x = e.coordinates();
        if *i != k || x.len() != dims || !x.iter().all(|v| (0.0..=1.0).contains(v)) {
            return Err(Error::field(
                path,
                format!("starts[{k}]"),
                format!(
                    "is not start {k} of this study (index {i}, {dims} coordinates in [0, 1] expected, {} given)",
                    x.len()
                ),
            ));
        }
    }
    Ok(c)
}

/// Sorts evaluations best first by their rank key: the feasibility class, then the value
/// (totally ordered, so that a NaN cannot scramble the ranking).
pub fn rank<E: Evaluated>(evaluations: &mut [E]) {
    evaluations.sort_by(|a, b| {
        let (ka, kb) = (a.rank_key(), b.rank_key());
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
}

/// Every start and refinement, best first.
pub fn ranked<E: Evaluated + Clone>(starts: &[(usize, E)], refined: Vec<E>) -> Vec<E> {
    let mut all: Vec<E> = starts
        .iter()
        .map(|(_, e)| e.clone())
        .chain(refined)
        .collect();
    rank(&mut all);
    all
}

/// What binds when no start is feasible: the constraint or target (its spec field, the name
/// up to any note in parentheses) that the most evaluated starts break, how many break it,
/// and the least excess any start has on it.
pub fn binding_when_infeasible<E: Evaluated>(
    starts: &[(usize, E)],
) -> Option<(String, usize, f64)> {
    let mut counts: BTreeMap<&str, (usize, f64)> = BTreeMap::new();
    for (_, e) in starts.iter().filter(|(_, e)| e.error().is_none()) {
        for v in e.violations() {
            let field = v.constraint.split(' ').next().unwrap_or("");
            let entry = counts.entry(field).or_insert((0, f64::INFINITY));
            entry.0 += 1;
            entry.1 = entry.1.min(v.excess);
        }
    }
    counts
        .into_iter()
        .max_by_key(|(_, (n, _))| *n)
        .map(|(c, (n, least))| (c.to_string(), n, least))
}

/// The most common reason a start could not be evaluated, and how many starts it stopped.
pub fn most_common_error<E: Evaluated>(starts: &[(usize, E)]) -> Option<(String, usize)> {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for (_, e) in starts {
        if let Some(err) = e.error() {
            *counts.entry(err).or_default() += 1;
        }
    }
    counts
        .into_iter()
        .max_by_key(|(_, n)| *n)
        .map(|(e, n)| (e.to_string(), n))
}

/// The weight of a unit relative excess against the log of the objective in a refinement's
/// cost.
const PENALTY: f64 = 50.0;

/// The cost a refinement minimises at unit coordinates `y`:
/// `ln(objective + floor) + 50 x (excess + distance outside the unit box)`, or `1e6` plus
/// that distance where there is no objective. `floor` keeps a perfect objective (zero) from
/// outweighing any excess.
pub fn penalised_cost(y: &[f64], objective: Option<f64>, excess: f64, floor: f64) -> f64 {
    let outside: f64 = y.iter().map(|v| (v - v.clamp(0.0, 1.0)).abs()).sum();
    match objective {
        Some(objective) => (objective + floor).ln() + PENALTY * (excess + outside),
        None => 1e6 + outside,
    }
}

/// A cost function given as a closure.
struct Cost<F>(F);

impl<F: Fn(&[f64]) -> f64> CostFunction for Cost<F> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, y: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(y))
    }
}

/// Nelder-Mead (argmin) from `y0` on `cost`, for at most `iterations`: the first simplex
/// steps 0.05 of each unit coordinate inward. The best point, or None when no iteration ran.
pub fn nelder_mead(
    y0: &[f64],
    sd_tolerance: f64,
    iterations: u64,
    cost: impl Fn(&[f64]) -> f64,
) -> std::result::Result<Option<Vec<f64>>, argmin::core::Error> {
    let mut simplex = vec![y0.to_vec()];
    for k in 0..y0.len() {
        let mut y = y0.to_vec();
        y[k] = if y[k] > 0.5 { y[k] - 0.05 } else { y[k] + 0.05 };
        simplex.push(y);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(sd_tolerance)?;
    let result = Executor::new(Cost(cost), solver)
        .configure(|s| s.max_iters(iterations))
        .run()?;
    Ok(result.state().get_best_param().cloned())
}

/// Keeps the steps of a scene written for `model` stable: a margin of 10 % below each stable
/// step, the body step a whole number of steps per recorded sample, the chain sub-step
/// rounded down to two digits.
pub fn keep_steps_stable(scene: &mut SceneFile, model: &Model) -> Result<()> {
    let (body_dt, chain_dt) = LinearModel::assemble(model).stable_steps()?;
    if scene.time.dt_s > 0.9 * body_dt {
        let per_sample = (1.0 / (scene.time.record_rate_hz * 0.9 * body_dt)).ceil();
        scene.time.dt_s = 1.0 / (scene.time.record_rate_hz * per_sample);
    }
    if scene.time.chain_substep_max_s > 0.9 * chain_dt {
        scene.time.chain_substep_max_s = crate::round_down(0.9 * chain_dt, 2);
    }
    Ok(())
}

/// Checks that the scene written at `written` (the file that becomes `target`) loads as a
/// scene, with the files it names in place.
pub fn check_written_scene(written: &Path, target: &Path) -> Result<()> {
    crate::load(written).map(drop).map_err(|e| Error::Write {
        path: target.to_path_buf(),
        reason: format!("the scene written does not load: {e}"),
    })
}

/// The path of `target` as a scene at `scene` names it: relative to the scene's folder when
/// it lies below it, else absolute.
pub fn path_from_scene(target: &Path, scene: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (target, folder) = (abs(target), abs(scene.parent().unwrap_or(Path::new("."))));
    match target.strip_prefix(&folder) {
        Ok(rel) => rel.display().to_string(),
        Err(_) => target.display().to_string(),
    }
}

/// Both problems hold their spec file, their spec as written and their search settings alike.
macro_rules! spec_and_search {
    () => {
        fn spec_path(&self) -> &Path {
            &self.spec_path
        }
        fn spec_value(&self) -> Result<serde_json::Value> {
            serde_json::to_value(&self.spec).map_err(|e| Error::Write {
                path: self.spec_path.clone(),
                reason: e.to_string(),
            })
        }
        fn samples(&self) -> usize {
            self.search.samples
        }
        fn set_samples(&mut self, samples: usize) {
            self.search.samples = samples;
            self.spec.search.samples = samples;
        }
        fn seed(&self) -> u64 {
            self.search.seed
        }
    };
}

impl StudyProblem for DesignProblem {
    type Evaluation = Evaluation;
    type Report = Study;

    spec_and_search!();
    fn dimensions(&self) -> usize {
        dimensions(self)
    }
    fn evaluate_start(&self, index: usize, x: Vec<f64>) -> Evaluation {
        evaluate_point(self, format!("start {index}"), x, false)
    }
    fn conclude(&self, candidates: &Candidates, progress: &dyn Progress) -> Result<Study> {
        Study::conclude(self, candidates, progress)
    }
}

impl StudyProblem for PlacementProblem {
    type Evaluation = PlacementEvaluation;
    type Report = PlacementStudy;

    spec_and_search!();
    fn dimensions(&self) -> usize {
        PlacementProblem::dimensions(self)
    }
    fn evaluate_start(&self, index: usize, x: Vec<f64>) -> PlacementEvaluation {
        super::placement::layout::evaluate_point(self, format!("start {index}"), x)
    }
    fn conclude(
        &self,
        candidates: &Candidates<PlacementEvaluation>,
        progress: &dyn Progress,
    ) -> Result<PlacementStudy> {
        PlacementStudy::conclude(self, candidates, progress)
    }
}
