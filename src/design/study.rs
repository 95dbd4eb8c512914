//! A whole design study, from the evaluated starts to the verdict: refinement of the best
//! starts, ranking, confirmation of the winner and the baselines on the fine rpm grid, the
//! comparison of their dynamics, and the scene that carries the winner.
//!
//! [`Study::conclude`] is the workflow; the command line only evaluates the starts (or reads
//! them), calls it, and writes what it returns.

use serde::Serialize;

use super::candidate::{
    binding, linear_about_rest, model_with_mount, scene_with_mount, variables_at_bounds,
};
use super::explain::{comparison, dynamics, order_ranges, MountDynamics, OrderRange};
use super::objective::{adaptive_rpm_grid, grid_reach_hz, resonances, uniform_rpm_grid, RpmCurve};
use super::search::{evaluate_baselines, refine, refinement_starts, Candidates, Evaluation};
use super::spec::{DesignProblem, Objective};
use super::workflow::{binding_when_infeasible, keep_steps_stable, most_common_error, ranked};
use crate::error::{Error, Result};
use crate::linear::LinearModel;
use crate::progress::Progress;
use crate::scene::{MountFile, SceneFile};

/// An evaluation with its objective confirmed on the fine uniform rpm grid.
#[derive(Debug, Clone, Serialize)]
pub struct Scored {
    /// The evaluation (adaptive grid).
    #[serde(flatten)]
    pub evaluation: Evaluation,
    /// The objective on the confirmation grid (transmitted-RMS objective only).
    pub confirmed_objective: Option<f64>,
}

impl Scored {
    /// The value the verdict uses: the confirmed objective where there is one.
    pub fn final_objective(&self) -> Option<f64> {
        self.confirmed_objective.or(self.evaluation.objective)
    }
}

/// What a design study found. Its JSON form is what `mountsim design --json` prints.
#[derive(Debug, Serialize)]
pub struct Study {
    /// The spec file.
    pub spec: String,
    /// The spec's scene.
    pub scene: String,
    /// What the objective measures, with its unit.
    pub objective: &'static str,
    /// The frequency range each order sweeps.
    pub orders: Vec<OrderRange>,
    /// The winner.
    pub best: Scored,
    /// The spec's baselines, in its order.
    pub baselines: Vec<Scored>,
    /// Every start and refinement, best first.
    pub candidates: Vec<Evaluation>,
    /// The winner's dynamics first, then each baseline's that could be computed.
    pub dynamics: Vec<MountDynamics>,
    /// The verdict against each baseline and how it wins, one line each.
    pub explanation: Vec<String>,
    /// The constraints and variable bounds the winner sits on.
    pub binding: Vec<String>,
    /// Whether the winner beats every baseline.
    pub beats_every_baseline: bool,
    /// The winner as a mount file.
    #[serde(skip)]
    pub best_mount: MountFile,
    /// The transmitted RMS against rpm on the confirmation grid, per baseline that could be
    /// evaluated and then the winner (transmitted-RMS objective only).
    #[serde(skip)]
    pub curves: Vec<(String, RpmCurve)>,
    /// The number of starts.
    #[serde(skip)]
    pub starts: usize,
    /// The number of feasible starts.
    #[serde(skip)]
    pub feasible_starts: usize,
}

/// What the objective measures, with its unit.
pub fn objective_name(problem: &DesignProblem) -> &'static str {
    match problem.objective {
        Objective::TransmittedRms { .. } => "transmitted RMS over the rpm range, m/s^2",
        Objective::StopBandCoverage { .. } => "1 - stop-band coverage of the band",
    }
}

impl Study {
    /// Concludes the study from its evaluated starts: refines the best feasible ones, ranks
    /// all, confirms the winner and the baselines on the fine grid and explains the verdict.
    /// Fails, naming the spec and the binding constraint, when no start is feasible.
    pub fn conclude(
        problem: &DesignProblem,
        candidates: &Candidates,
        progress: &dyn Progress,
    ) -> Result<Study> {
        let feasible_starts = candidates
            .starts
            .iter()
            .filter(|(_, e)| e.is_feasible())
            .count();
        if feasible_starts == 0 {
            return Err(no_feasible_start(problem, candidates));
        }

        let starts = refinement_starts(candidates, problem.search.refine);
        progress.begin("refinement", starts.len());
        let refined = refine(problem, &starts, &|| progress.step());
        progress.end();

        let all = ranked(&candidates.starts, refined);
        let best = all[0].clone();
        let baselines = evaluate_baselines(problem);
        let best_mount = best.design.mount_file(
            format!(
                "Designed by mountsim {} from {} ({}): {}",
                env!("CARGO_PKG_VERSION"),
                problem.spec_path.display(),
                best.origin,
                best.design.summary()
            ),
            &problem.spec.materials,
        );

        // Confirmation on the fine uniform grid, and the plot's curves.
        let best_curve = confirmed_curve(problem, &best_mount)?;
        let mut curves: Vec<(String, RpmCurve)> = Vec::new();
        let mut scored_baselines = Vec::new();
        for (b, e) in problem.baselines.iter().zip(baselines) {
            let c = if e.error.is_none() {
                confirmed_curve(problem, &b.mount)?
            } else {
                None
            };
            scored_baselines.push(Scored {
                evaluation: e,
                confirmed_objective: c.as_ref().map(RpmCurve::overall_rms_m_s2),
            });
            if let Some(c) = c {
                curves.push((b.label.clone(), c));
            }
        }
        let best = Scored {
            confirmed_objective: best_curve.as_ref().map(RpmCurve::overall_rms_m_s2),
            evaluation: best,
        };
        if let Some(c) = best_curve {
            curves.push(("best design".into(), c));
        }

        // How it wins.
        let ranges = order_ranges(problem);
        let mut dyn_all = vec![dynamics(problem, "best design", &best_mount)?];
        let mut explanation = Vec::new();
        let mut beats_all = true;
        for (b, e) in problem.baselines.iter().zip(&scored_baselines) {
            // A baseline whose dynamics cannot be computed is still scored; its verdict just
            // has no explanation lines, and the error is the evaluation's own.
            let baseline_dynamics = dynamics(problem, &b.label, &b.mount).ok().map(|d| {
                dyn_all.push(d);
                dyn_all.len() - 1
            });
            let (Some(v), Some(best_v)) = (e.final_objective(), best.final_objective()) else {
                beats_all = false;
                explanation.push(format!(
                    "against {}: not compared, it could not be evaluated ({})",
                    b.label,
                    e.evaluation.error.as_deref().unwrap_or("no objective")
                ));
                continue;
            };
            let beats = best_v < v;
            beats_all &= beats;
            explanation.push(match problem.objective {
                Objective::TransmittedRms { .. } => format!(
                    "against {}: {:.2} dB {} ({:.5e} against {:.5e} m/s^2)",
                    b.label,
                    20.0 * (v / best_v).log10(),
                    if beats { "better" } else { "worse" },
                    best_v,
                    v
                ),
                Objective::StopBandCoverage { .. } => format!(
                    "against {}: coverage {:.1} % against {:.1} %",
                    b.label,
                    100.0 * (1.0 - best_v),
                    100.0 * (1.0 - v)
                ),
            });
            if let Some(k) = baseline_dynamics {
                explanation.extend(
                    comparison(&ranges, &dyn_all[0], &dyn_all[k])
                        .into_iter()
                        .map(|s| format!("  {s}")),
                );
            }
        }
        let mut binding_now = best
            .evaluation
            .properties
            .as_ref()
            .map(|p| binding(&problem.constraints, p, 0.02))
            .unwrap_or_default();
        binding_now.extend(variables_at_bounds(problem, &best.evaluation.x, 1e-3));
        if !beats_all {
            explanation.push(format!(
                "the best design does not beat every baseline; what binds it: {}",
                if binding_now.is_empty() {
                    "no constraint is active (a wider search may do better)".to_string()
                } else {
                    binding_now.join(", ")
                }
            ));
        }

        Ok(Study {
            spec: problem.spec_path.display().to_string(),
            scene: problem.scene_path.display().to_string(),
            objective: objective_name(problem),
            orders: ranges,
            best,
            baselines: scored_baselines,
            candidates: all,
            dynamics: dyn_all,
            explanation,
            binding: binding_now,
            beats_every_baseline: beats_all,
            best_mount,
            curves,
            starts: candidates.starts.len(),
            feasible_starts,
        })
    }

    /// The number of refinements.
    pub fn refinements(&self) -> usize {
        self.candidates.len() - self.starts
    }

    /// The spec's scene with every mount replaced by the winner, read from `mount_file` (as
    /// the scene names it), with its steps kept stable for the winner's chain: a margin of
    /// 10 % below each stable step, the body step a whole number of steps per recorded
    /// sample, the chain sub-step rounded down to two digits.
    pub fn scene(&self, problem: &DesignProblem, mount_file: &str) -> Result<SceneFile> {
        let length_m = self
            .best
            .evaluation
            .properties
            .as_ref()
            .map_or(0.0, |p| p.length_m);
        let mut scene = scene_with_mount(problem, &self.best_mount, length_m);
        scene.description = format!(
            "{} With every mount replaced by the design of {} ({}), lumped for {} Hz.",
            problem.scene.description,
            problem.spec_path.display(),
            self.best.evaluation.design.summary(),
            problem.lumping_f_max_hz
        );
        for m in &mut scene.mounts {
            m.mount = None;
            m.mount_file = Some(mount_file.to_string());
        }
        let (_, model) = model_with_mount(problem, &self.best_mount)?;
        keep_steps_stable(&mut scene, &model)?;
        Ok(scene)
    }
}

/// Why no start is feasible: the binding constraint and how close the best start came, or
/// the most common evaluation error.
fn no_feasible_start(problem: &DesignProblem, candidates: &Candidates) -> Error {
    let n = candidates.starts.len();
    let evaluated = candidates
        .starts
        .iter()
        .filter(|(_, e)| e.error.is_none())
        .count();
    let (field, reason) = match (
        binding_when_infeasible(&candidates.starts),
        most_common_error(&candidates.starts),
    ) {
        (Some((constraint, broken, least)), _) if evaluated > 0 => (
            constraint.clone(),
            format!(
                "no start of {n} meets the constraints; the binding one is {constraint}: {broken} of the {evaluated} evaluated starts break it, the closest by {:.1} %",
                100.0 * least
            ),
        ),
        (_, Some((error, count))) => (
            "cell".to_string(),
            format!("no start of {n} could be evaluated; {count} failed with: {error}"),
        ),
        _ => (
            "constraints".to_string(),
            format!("no start of {n} meets the constraints"),
        ),
    };
    Error::field(&problem.spec_path, field, reason)
}

/// The transmitted RMS against rpm on the confirmation grid (transmitted-RMS objective).
fn confirmed_curve(problem: &DesignProblem, mount: &MountFile) -> Result<Option<RpmCurve>> {
    let Objective::TransmittedRms {
        rpm_min,
        rpm_max,
        orders,
    } = &problem.objective
    else {
        return Ok(None);
    };
    let (_, model) = model_with_mount(problem, mount)?;
    let linear = linear_about_rest(&model, &LinearModel::assemble(&model))?;
    // The fine uniform grid, with the adaptive points added: a crossing narrower than the
    // uniform step is still resolved.
    let mut grid = uniform_rpm_grid(*rpm_min, *rpm_max, problem.search.confirm_step_rpm);
    grid.extend(adaptive_rpm_grid(
        *rpm_min,
        *rpm_max,
        orders,
        &resonances(&linear, grid_reach_hz(*rpm_max, orders)),
        problem.search.confirm_step_rpm,
        problem.search.points_per_half_width,
    ));
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    Ok(Some(RpmCurve::new(&linear, &model, grid, orders)))
}
