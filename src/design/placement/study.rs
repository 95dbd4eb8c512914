//! A whole placement study: from the starts (evaluated per shard by the workflow the cell
//! design shares, [`crate::design::workflow`]), the refinement of the best feasible ones by
//! Nelder-Mead, the ranking, the comparison with the scene's own
//! placement and the explanation, and the scene that carries the winner.

use rayon::prelude::*;
use serde::Serialize;

use super::layout::{evaluate, evaluate_point, MountPlacement, PlacementEvaluation};
use super::spec::{PlacementObjective, PlacementProblem, VariableKind, MODE_NAMES};
use crate::design::candidate::near_limit;
use crate::design::search::Candidates;
use crate::design::workflow::{
    binding_when_infeasible, keep_steps_stable, most_common_error, nelder_mead, penalised_cost,
    ranked,
};
use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::scene::SceneFile;

/// Keeps `ln` of an objective that reaches zero (a perfectly decoupled roll mode, a mode
/// exactly on its target) finite: far below any share the eigen solver resolves.
const FLOOR: f64 = 1e-14;

/// Nelder-Mead from a start, over every coordinate; the first simplex steps 0.05 of each
/// range inward, as the cell design's does.
fn refine_one(problem: &PlacementProblem, origin: usize, start: &[f64]) -> PlacementEvaluation {
    let cost = |y: &[f64]| {
        let e = evaluate_point(problem, String::new(), y.to_vec());
        penalised_cost(y, e.objective, e.total_excess(), FLOOR)
    };
    let origin_text = format!("refined from start {origin}");
    match nelder_mead(start, 1e-12, problem.search.iterations, cost) {
        Ok(best) => match best {
            Some(best) => {
                let x: Vec<f64> = best.iter().map(|v| v.clamp(0.0, 1.0)).collect();
                evaluate_point(problem, origin_text, x)
            }
            None => evaluate_point(problem, origin_text, start.to_vec()),
        },
        Err(e) => {
            let mut failed = evaluate_point(problem, origin_text, start.to_vec());
            failed.objective = None;
            failed.error = Some(format!("Nelder-Mead failed: {e}"));
            failed
        }
    }
}

/// What a placement study found. Its JSON form is what `mountsim design --json` prints for
/// a placement spec.
#[derive(Debug, Serialize)]
pub struct PlacementStudy {
    /// The spec file.
    pub spec: String,
    /// The spec's scene.
    pub scene: String,
    /// What the objective measures.
    pub objective: String,
    /// The winner.
    pub best: PlacementEvaluation,
    /// The scene's own placement, evaluated alike.
    pub before: PlacementEvaluation,
    /// Every start and refinement, best first.
    pub candidates: Vec<PlacementEvaluation>,
    /// How the winner differs from the scene's placement and why it wins, one line each.
    pub explanation: Vec<String>,
    /// The targets, constraints and variable bounds the winner sits on.
    pub binding: Vec<String>,
    /// The number of starts.
    pub starts: usize,
    /// The number of feasible starts.
    pub feasible_starts: usize,
}

/// What the objective measures.
pub fn objective_name(problem: &PlacementProblem) -> String {
    match &problem.objective {
        PlacementObjective::RollDecoupling => {
            "1 - the roll mode's TRA roll share (the part of its kinetic energy that is not pure roll about the torque roll axis)".into()
        }
        PlacementObjective::ModeFrequency { mode, frequency_hz } => format!(
            "|ln(f / {frequency_hz} Hz)| of the {} mode",
            MODE_NAMES[*mode]
        ),
    }
}

impl PlacementStudy {
    /// Concludes the study from its evaluated starts. Fails, naming the spec and the
    /// binding target or constraint, when no start is feasible.
    pub fn conclude(
        problem: &PlacementProblem,
        candidates: &Candidates<PlacementEvaluation>,
        progress: &dyn Progress,
    ) -> Result<PlacementStudy> {
        let before = evaluate(
            problem,
            "scene".into(),
            Vec::new(),
            problem
                .scene
                .mounts
                .iter()
                .map(|m| MountPlacement::unchanged(&m.name))
                .collect(),
        );
        let feasible_starts = candidates
            .starts
            .iter()
            .filter(|(_, e)| e.is_feasible())
            .count();
        if feasible_starts == 0 {
            return Err(no_feasible_start(problem, candidates));
        }
        let mut feasible: Vec<&(usize, PlacementEvaluation)> = candidates
            .starts
            .iter()
            .filter(|(_, e)| e.is_feasible())
            .collect();
        feasible.sort_by(|a, b| a.1.rank_key().1.total_cmp(&b.1.rank_key().1));
        let starts: Vec<(usize, Vec<f64>)> = feasible
            .iter()
            .take(problem.search.refine)
            .map(|(i, e)| (*i, e.x.clone()))
            .collect();
        progress.begin("refinement", starts.len());
        let refined: Vec<PlacementEvaluation> = starts
            .par_iter()
            .map(|(i, x)| {
                let r = refine_one(problem, *i, x);
                progress.step();
                r
            })
            .collect();
        progress.end();
        let all = ranked(&candidates.starts, refined);
        let best = all[0].clone();
        let binding = binding(problem, &best);
        let explanation = explain(problem, &before, &best, &binding);
        Ok(PlacementStudy {
            spec: problem.spec_path.display().to_string(),
            scene: problem.scene_path.display().to_string(),
            objective: objective_name(problem),
            best,
            before,
            candidates: all,
            explanation,
            binding,
            starts: candidates.starts.len(),
            feasible_starts,
        })
    }

    /// The number of refinements.
    pub fn refinements(&self) -> usize {
        self.candidates.len() - self.starts
    }

    /// The spec's scene with the winner's placement, every mount inline (so that the scene
    /// loads wherever it is written), its steps kept stable as a cell design's scene is.
    pub fn scene(&self, problem: &PlacementProblem) -> Result<SceneFile> {
        let mut scene = super::layout::scene_with_placement(problem, &self.best.placement, true);
        scene.description = format!(
            "{} With the mounts placed by {} ({}).",
            problem.scene.description,
            problem.spec_path.display(),
            self.best.origin
        );
        let model = crate::model::Model::from_scene(&scene, &problem.scene_path)?;
        keep_steps_stable(&mut scene, &model)?;
        Ok(scene)
    }
}

/// The targets and constraints within 2 % of their limits and the variables within 1e-3 of
/// a bound.
fn binding(problem: &PlacementProblem, e: &PlacementEvaluation) -> Vec<String> {
    let mut out = Vec::new();
    let Some(p) = &e.properties else {
        return out;
    };
    let slack = 0.02;
    if let Some(min) = problem.targets.min_roll_tra_share {
        if p.roll.tra_roll_share <= min * (1.0 + slack) {
            out.push(format!(
                "targets.min_roll_tra_share ({:.4} of {min:.4})",
                p.roll.tra_roll_share
            ));
        }
    }
    for &(m, (lo, hi)) in &problem.targets.bands_hz {
        let f = p.modes[m].frequency_hz;
        if f <= lo * (1.0 + slack) || f >= hi * (1.0 - slack) {
            out.push(format!(
                "targets.frequency_bands_hz.{} ({f:.2} Hz in {lo}-{hi} Hz)",
                MODE_NAMES[m]
            ));
        }
    }
    for (f_x, margin, field) in &problem.targets.away_from {
        for m in &p.modes {
            let off = (m.frequency_hz / f_x - 1.0).abs();
            if off <= margin * (1.0 + slack) {
                out.push(format!(
                    "{field} ({} mode {:.2} Hz, {:.1} % from {f_x:.2} Hz)",
                    m.name,
                    m.frequency_hz,
                    100.0 * off
                ));
            }
        }
    }
    for (name, value, limit) in p.static_limits(&problem.constraints) {
        out.extend(near_limit(name, value, limit, slack));
    }
    for ((_, var), &u) in problem.variables().zip(&e.x) {
        if u <= 1e-3 {
            out.push(format!("{} at its lower bound {}", var.field, var.bounds.0));
        } else if u >= 1.0 - 1e-3 {
            out.push(format!("{} at its upper bound {}", var.field, var.bounds.1));
        }
    }
    out
}

/// The value of each variable of the winner, the modes before and after, the roll mode's
/// decoupling and the lateral elastic centre, and what binds.
fn explain(
    problem: &PlacementProblem,
    before: &PlacementEvaluation,
    best: &PlacementEvaluation,
    binding: &[String],
) -> Vec<String> {
    let mut out = Vec::new();
    let values: Vec<String> = problem
        .variables()
        .zip(&best.x)
        .map(|((_, var), &u)| {
            let (lo, hi) = var.bounds;
            let v = lo + u * (hi - lo);
            let unit = match var.kind {
                VariableKind::Offset(_) => " m",
                VariableKind::LateralTilt | VariableKind::LongitudinalTilt => " deg",
                VariableKind::RateScale => "",
            };
            format!("{} = {v:.4}{unit}", var.field)
        })
        .collect();
    out.push(format!("placement: {}", values.join(", ")));
    let (Some(a), Some(b)) = (&before.properties, &best.properties) else {
        out.push(format!(
            "the scene's own placement could not be evaluated: {}",
            before.error.as_deref().unwrap_or("unknown")
        ));
        return out;
    };
    out.push(format!(
        "roll mode: {:.3} Hz with {:.1} % pure TRA roll ({:.1} % in the roll coordinate, {:.1} % in the receiver) before, {:.3} Hz with {:.2} % ({:.2} %, {:.2} %) after",
        a.roll.frequency_hz,
        100.0 * a.roll.tra_roll_share,
        100.0 * a.roll.roll_energy_share,
        100.0 * a.roll.receiver_energy_share,
        b.roll.frequency_hz,
        100.0 * b.roll.tra_roll_share,
        100.0 * b.roll.roll_energy_share,
        100.0 * b.roll.receiver_energy_share
    ));
    let modes: Vec<String> = a
        .modes
        .iter()
        .zip(&b.modes)
        .map(|(x, y)| {
            format!(
                "{} {:.2} -> {:.2} Hz ({:.0} -> {:.0} %)",
                x.name,
                x.frequency_hz,
                y.frequency_hz,
                100.0 * x.share,
                100.0 * y.share
            )
        })
        .collect();
    out.push(format!(
        "the engine's modes (frequency, share of their own coordinate): {}",
        modes.join(", ")
    ));
    if let (Some(za), Some(zb)) = (a.lateral_elastic_centre_m, b.lateral_elastic_centre_m) {
        out.push(format!(
            "lateral elastic centre (where a lateral force turns the engine not at all; 0 decouples lateral from roll): {za:+.4} m from the centre of mass before, {zb:+.4} m after"
        ));
    }
    if !before.violations.is_empty() {
        let names: Vec<&str> = before
            .violations
            .iter()
            .map(|v| v.constraint.as_str())
            .collect();
        out.push(format!(
            "the scene's own placement misses: {}",
            names.join(", ")
        ));
    }
    out.push(if binding.is_empty() {
        "nothing binds the winner: it is an interior optimum of the objective".to_string()
    } else {
        format!("what binds the winner: {}", binding.join(", "))
    });
    out
}

/// Why no start is feasible: the target or constraint the most starts miss, and how close
/// the best came; or the most common evaluation error.
fn no_feasible_start(
    problem: &PlacementProblem,
    candidates: &Candidates<PlacementEvaluation>,
) -> Error {
    let n = candidates.starts.len();
    if let Some((field, broken, least)) = binding_when_infeasible(&candidates.starts) {
        return Error::field(
            &problem.spec_path,
            field.clone(),
            format!(
                "no start of {n} meets the targets and constraints; the binding one is {field}: {broken} starts miss it, the closest by {:.1} %",
                100.0 * least
            ),
        );
    }
    let (error, count) =
        most_common_error(&candidates.starts).unwrap_or_else(|| ("none".into(), 0));
    Error::field(
        &problem.spec_path,
        "placement",
        format!("no start of {n} could be evaluated; {count} failed with: {error}"),
    )
}
