//! A candidate placement: its decoding from the unit hypercube, the scene it makes, and its
//! evaluation (the engine's six rigid-body modes named by their largest engine coordinate,
//! the roll mode's decoupling, the static deflections and the targets it misses).

use nalgebra::{DMatrix, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use super::spec::{
    PlacementConstraints, PlacementObjective, PlacementProblem, VariableKind, MODE_NAMES,
};
use crate::decoupling;
use crate::design::candidate::{linear_about_rest, Violation};
use crate::error::Result;
use crate::linear::LinearModel;
use crate::model::Model;
use crate::scene::{ReceiverSpec, SceneFile};
use crate::study::scene_torque_axis;

/// Where one mount goes, relative to the scene: the values its group's variables take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MountPlacement {
    /// The mount's name.
    pub mount: String,
    /// The engine attachment's offset `[x, y, z]`, m, x and y outward.
    pub offset_m: [f64; 3],
    /// The turn about world x, degrees, engine end inward.
    pub lateral_tilt_deg: f64,
    /// The turn about world y, degrees, engine end inward.
    pub longitudinal_tilt_deg: f64,
    /// The rate scale.
    pub rate_scale: f64,
}

impl MountPlacement {
    /// The scene's own placement of `mount`.
    pub fn unchanged(mount: &str) -> MountPlacement {
        MountPlacement {
            mount: mount.to_string(),
            offset_m: [0.0; 3],
            lateral_tilt_deg: 0.0,
            longitudinal_tilt_deg: 0.0,
            rate_scale: 1.0,
        }
    }
}

/// Decodes unit coordinates into every mount's placement (mounts in no group unchanged).
pub fn decode(problem: &PlacementProblem, x: &[f64]) -> Vec<MountPlacement> {
    let mut out: Vec<MountPlacement> = problem
        .scene
        .mounts
        .iter()
        .map(|m| MountPlacement::unchanged(&m.name))
        .collect();
    for ((g, var), &u) in problem.variables().zip(x) {
        let (lo, hi) = var.bounds;
        let value = lo + u.clamp(0.0, 1.0) * (hi - lo);
        for &i in &problem.groups[g].mounts {
            let p = &mut out[i];
            match var.kind {
                VariableKind::Offset(axis) => p.offset_m[axis] = value,
                VariableKind::LateralTilt => p.lateral_tilt_deg = value,
                VariableKind::LongitudinalTilt => p.longitudinal_tilt_deg = value,
                VariableKind::RateScale => p.rate_scale = value,
            }
        }
    }
    out
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

/// The side of `value` for outward and inward senses: +1 on the positive side and on the
/// plane itself, -1 on the negative side.
fn side(value: f64) -> f64 {
    if value < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The scene with every mount placed. The engine attachment moves by the offset; the axis
/// `u` (receiver end to engine end) turns by `R_y(-s_x b) R_x(s_y a)` (`a` the lateral tilt,
/// `b` the longitudinal, `s_x`, `s_y` the mount's side of the centre of mass, so that the
/// engine end leans inward for positive tilts); the receiver attachment goes to the engine
/// attachment minus the mount's length along the new axis. A rate scale `s` multiplies every
/// segment's diameter by `sqrt(s)` (its area, hence its axial rate, by `s`) and the lateral
/// stiffness by `s`; such a mount is written inline. With `inline_all`, every mount is.
pub fn scene_with_placement(
    problem: &PlacementProblem,
    placement: &[MountPlacement],
    inline_all: bool,
) -> SceneFile {
    let mut scene = problem.scene.clone();
    let engine_at = v3(scene.engine.position_m);
    let com = engine_at + v3(scene.engine.center_of_mass_m);
    let receiver_at = match &scene.receiver {
        ReceiverSpec::Fixed { .. } => Vector3::zeros(),
        ReceiverSpec::Body(b) => v3(b.position_m),
    };
    for (i, p) in placement.iter().enumerate() {
        let m = problem.scene.mounts[i].clone();
        let top = engine_at + v3(scene.engine.points_m[&m.engine_point]);
        let bottom = receiver_at
            + v3(match &problem.scene.receiver {
                ReceiverSpec::Fixed { points_m } => points_m[&m.receiver_point],
                ReceiverSpec::Body(b) => b.points_m[&m.receiver_point],
            });
        let span = top - bottom;
        let length = span.norm();
        let u = span / length;
        let (sx, sy) = (side(top.x - com.x), side(top.y - com.y));
        let offset = Vector3::new(sx * p.offset_m[0], sy * p.offset_m[1], p.offset_m[2]);
        let turn = Rotation3::from_axis_angle(
            &Vector3::y_axis(),
            -sx * p.longitudinal_tilt_deg.to_radians(),
        ) * Rotation3::from_axis_angle(
            &Vector3::x_axis(),
            sy * p.lateral_tilt_deg.to_radians(),
        );
        let u_new = turn * u;
        let top_new = top + offset;
        let bottom_new = top_new - u_new * length;
        let arr = |v: Vector3<f64>| [v.x, v.y, v.z];
        scene
            .engine
            .points_m
            .insert(m.engine_point.clone(), arr(top_new - engine_at));
        match &mut scene.receiver {
            ReceiverSpec::Fixed { points_m } => {
                points_m.insert(m.receiver_point.clone(), arr(bottom_new));
            }
            ReceiverSpec::Body(b) => {
                b.points_m
                    .insert(m.receiver_point.clone(), arr(bottom_new - receiver_at));
            }
        }
        let out = &mut scene.mounts[i];
        // The scene's axis keeps its sense.
        let sense = if v3(m.axis).dot(&u) < 0.0 { -1.0 } else { 1.0 };
        out.axis = arr(u_new * sense);
        if p.rate_scale != 1.0 || inline_all {
            let mut file = problem.mount_files[i].clone();
            let root = p.rate_scale.sqrt();
            for s in file
                .engine_end
                .iter_mut()
                .chain(file.cell.iter_mut())
                .chain(file.receiver_end.iter_mut())
            {
                s.diameter_m *= root;
            }
            if p.rate_scale != 1.0 {
                file.description = format!(
                    "{} Rates scaled by {} (every diameter by its square root).",
                    file.description, p.rate_scale
                );
            }
            out.mount_file = None;
            out.mount = Some(file);
            out.lateral_stiffness_n_m *= p.rate_scale;
        }
    }
    scene
}

/// One of the engine's six rigid-body modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedMode {
    /// Its name: the engine coordinate it is assigned to.
    pub name: String,
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// The share of its kinetic energy in that coordinate.
    pub share: f64,
    /// The share of its kinetic energy that is pure roll about the torque roll axis.
    pub tra_roll_share: f64,
}

/// The roll mode: the mode of largest TRA roll share (as `modes` reports it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RollMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// The share of its kinetic energy that is pure roll about the TRA.
    pub tra_roll_share: f64,
    /// The share of its kinetic energy in the engine's rotation about x.
    pub roll_energy_share: f64,
    /// The share of its kinetic energy in the receiver (zero for a fixed receiver).
    pub receiver_energy_share: f64,
}

/// The engine's lateral-roll coupling: with the receiver held and the chains condensed
/// statically, the height above the centre of mass at which a lateral force (along y)
/// turns the engine not at all about x, `z_e = -K_(y,rx) / K_(y,y)`, m.
pub fn lateral_elastic_centre_m(linear: &LinearModel) -> Option<f64> {
    let k = &linear.stiffness;
    let n = k.nrows();
    let bodies = linear.dofs.bodies();
    let chain: Vec<usize> = (bodies..n).collect();
    let mut engine = k.view((0, 0), (6, 6)).into_owned();
    if !chain.is_empty() {
        let kcc = DMatrix::from_fn(chain.len(), chain.len(), |i, j| k[(chain[i], chain[j])]);
        let kce = DMatrix::from_fn(chain.len(), 6, |i, j| k[(chain[i], j)]);
        let solved = kcc.lu().solve(&kce)?;
        engine -= kce.transpose() * solved;
    }
    let kyy = engine[(1, 1)];
    (kyy > 0.0).then(|| -engine[(1, 3)] / kyy)
}

/// What a placement is: its modes, its decoupling, its statics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacementProperties {
    /// The engine's six modes, in the order of [`MODE_NAMES`].
    pub modes: Vec<NamedMode>,
    /// The roll mode.
    pub roll: RollMode,
    /// The lateral elastic centre above the centre of mass, m.
    pub lateral_elastic_centre_m: Option<f64>,
    /// Largest static axial deflection of a mount, m.
    pub static_deflection_m: f64,
    /// Largest static compressive strain of any segment.
    pub max_static_strain: f64,
    /// Largest segment diameter, m.
    pub max_diameter_m: f64,
}

/// One evaluated placement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacementEvaluation {
    /// Where it came from (`start 12`, `refined from start 12`, `scene`).
    pub origin: String,
    /// Its unit coordinates.
    pub x: Vec<f64>,
    /// Every mount's placement.
    pub placement: Vec<MountPlacement>,
    /// Its properties, if it could be evaluated.
    pub properties: Option<PlacementProperties>,
    /// The value minimised (None if not evaluated).
    pub objective: Option<f64>,
    /// The targets and constraints it misses.
    pub violations: Vec<Violation>,
    /// Why it could not be evaluated.
    pub error: Option<String>,
}

impl PlacementEvaluation {
    /// Evaluated and meeting every target and constraint.
    pub fn is_feasible(&self) -> bool {
        self.error.is_none() && self.violations.is_empty()
    }

    /// The sum of the relative excesses.
    pub fn total_excess(&self) -> f64 {
        self.violations.iter().map(|v| v.excess).sum()
    }

    /// Feasible first by objective, then infeasible by excess, then errors.
    pub fn rank_key(&self) -> (u8, f64) {
        match (self.error.is_some(), self.objective) {
            (false, Some(v)) if self.violations.is_empty() => (0, v),
            (false, Some(_)) => (1, self.total_excess()),
            _ => (2, 0.0),
        }
    }
}

/// The checked model of the scene placed so, and its linear model about the rest state.
pub fn placed_model(
    problem: &PlacementProblem,
    placement: &[MountPlacement],
) -> Result<(Model, LinearModel, LinearModel)> {
    let scene = scene_with_placement(problem, placement, false);
    let model = Model::from_scene(&scene, &problem.scene_path)?;
    let reference = LinearModel::assemble(&model);
    let linear = linear_about_rest(&model, &reference)?;
    Ok((model, reference, linear))
}

/// The six modes of largest engine energy share among `shares`, assigned to the six engine
/// coordinates by the permutation of largest summed share (ties by frequency order).
fn assign(shares: &[[f64; 6]]) -> Option<[usize; 6]> {
    if shares.len() < 6 {
        return None;
    }
    let mut by_engine: Vec<usize> = (0..shares.len()).collect();
    by_engine.sort_by(|&a, &b| {
        let s = |i: usize| shares[i].iter().sum::<f64>();
        s(b).total_cmp(&s(a))
    });
    let mut chosen: Vec<usize> = by_engine[..6].to_vec();
    chosen.sort_unstable();
    let mut best = (f64::NEG_INFINITY, [0usize; 6]);
    let mut perm = [0usize, 1, 2, 3, 4, 5];
    // Heap's algorithm over the 720 permutations: perm[k] is the coordinate of chosen[k].
    let mut c = [0usize; 6];
    let mut score = |perm: &[usize; 6]| {
        let s: f64 = (0..6).map(|k| shares[chosen[k]][perm[k]]).sum();
        if s > best.0 {
            let mut of_coordinate = [0usize; 6];
            for k in 0..6 {
                of_coordinate[perm[k]] = chosen[k];
            }
            best = (s, of_coordinate);
        }
    };
    score(&perm);
    let mut i = 0;
    while i < 6 {
        if c[i] < i {
            if i % 2 == 0 {
                perm.swap(0, i);
            } else {
                perm.swap(c[i], i);
            }
            score(&perm);
            c[i] += 1;
            i = 0;
        } else {
            c[i] = 0;
            i += 1;
        }
    }
    Some(best.1)
}

/// The properties of the placed scene.
pub fn properties(
    problem: &PlacementProblem,
    model: &Model,
    reference: &LinearModel,
    linear: &LinearModel,
) -> std::result::Result<PlacementProperties, String> {
    let found = linear.modes_below(problem.modes_below_hz);
    let (axis, _) = scene_torque_axis(model);
    let all_shares: Vec<decoupling::EnergyShares> = found
        .iter()
        .map(|m| decoupling::kinetic_energy_shares(linear, &m.2))
        .collect();
    let shares: Vec<[f64; 6]> = all_shares.iter().map(|s| s.engine).collect();
    let tra: Vec<f64> = found
        .iter()
        .map(|m| decoupling::tra_roll_share(linear, &m.2, &axis))
        .collect();
    let Some(of) = assign(&shares) else {
        return Err(format!(
            "only {} modes below placement.modes_below_hz {} Hz; the engine has six",
            found.len(),
            problem.modes_below_hz
        ));
    };
    let modes = (0..6)
        .map(|k| NamedMode {
            name: MODE_NAMES[k].to_string(),
            frequency_hz: found[of[k]].0,
            share: shares[of[k]][k],
            tra_roll_share: tra[of[k]],
        })
        .collect();
    let r = (0..found.len())
        .max_by(|&a, &b| tra[a].total_cmp(&tra[b]))
        .expect("at least six modes");
    let roll = RollMode {
        frequency_hz: found[r].0,
        tra_roll_share: tra[r],
        roll_energy_share: shares[r][3],
        receiver_energy_share: all_shares[r].receiver_total(),
    };
    let q = reference.static_equilibrium().map_err(|e| e.to_string())?;
    let (mut deflection, mut strain, mut diameter) = (0.0f64, 0.0f64, 0.0f64);
    for (maps, mount) in reference.mounts.iter().zip(&model.mounts) {
        let top: f64 = (0..6).map(|i| maps.engine_axial[i] * q[i]).sum();
        let bottom: f64 = maps
            .receiver_axial
            .map_or(0.0, |r| (0..6).map(|i| r[i] * q[6 + i]).sum());
        let d = (top - bottom).abs();
        deflection = deflection.max(d);
        let force_n = mount.mount.static_stiffness_n_m() * d;
        for s in mount.mount.segments() {
            strain = strain.max(force_n / (s.material.youngs_modulus_pa * s.area_m2()));
            diameter = diameter.max(s.diameter_m);
        }
    }
    Ok(PlacementProperties {
        modes,
        roll,
        lateral_elastic_centre_m: lateral_elastic_centre_m(linear),
        static_deflection_m: deflection,
        max_static_strain: strain,
        max_diameter_m: diameter,
    })
}

impl PlacementProperties {
    /// Each static constraint's name, this placement's value and the limit, if any.
    pub fn static_limits(&self, c: &PlacementConstraints) -> [(&'static str, f64, Option<f64>); 3] {
        [
            (
                "max_static_deflection_m",
                self.static_deflection_m,
                c.max_static_deflection_m,
            ),
            (
                "max_static_strain",
                self.max_static_strain,
                c.max_static_strain,
            ),
            ("max_diameter_m", self.max_diameter_m, c.max_diameter_m),
        ]
    }
}

/// The targets and constraints `p` misses, each with its relative excess.
pub fn violations(problem: &PlacementProblem, p: &PlacementProperties) -> Vec<Violation> {
    let mut out = Vec::new();
    let t = &problem.targets;
    if let Some(min) = t.min_roll_tra_share {
        let s = p.roll.tra_roll_share;
        if s < min {
            out.push(Violation {
                constraint: "targets.min_roll_tra_share".into(),
                value: s,
                limit: min,
                excess: (min - s) / min,
            });
        }
    }
    for &(m, (lo, hi)) in &t.bands_hz {
        let f = p.modes[m].frequency_hz;
        let field = format!("targets.frequency_bands_hz.{}", MODE_NAMES[m]);
        if f < lo {
            out.push(Violation {
                constraint: field,
                value: f,
                limit: lo,
                excess: (lo - f) / lo,
            });
        } else if f > hi {
            out.push(Violation {
                constraint: field,
                value: f,
                limit: hi,
                excess: (f - hi) / hi,
            });
        }
    }
    for (f_x, margin, field) in &t.away_from {
        for m in &p.modes {
            let off = (m.frequency_hz / f_x - 1.0).abs();
            if off < *margin {
                out.push(Violation {
                    constraint: format!("{field} ({} mode)", m.name),
                    value: m.frequency_hz,
                    limit: *f_x,
                    excess: (margin - off) / margin,
                });
            }
        }
    }
    for (name, value, limit) in p.static_limits(&problem.constraints) {
        out.extend(Violation::above(name, value, limit));
    }
    out
}

/// The value minimised: `1 - s` of the roll mode, or `|ln(f / target)|` of a mode.
pub fn objective_value(objective: &PlacementObjective, p: &PlacementProperties) -> f64 {
    match objective {
        PlacementObjective::RollDecoupling => (1.0 - p.roll.tra_roll_share).max(0.0),
        PlacementObjective::ModeFrequency { mode, frequency_hz } => {
            (p.modes[*mode].frequency_hz / frequency_hz).ln().abs()
        }
    }
}

/// Evaluates the placement at unit coordinates `x` (or `placement` directly for the
/// scene's own, with `x` empty).
pub fn evaluate(
    problem: &PlacementProblem,
    origin: String,
    x: Vec<f64>,
    placement: Vec<MountPlacement>,
) -> PlacementEvaluation {
    let mut e = PlacementEvaluation {
        origin,
        x,
        placement,
        properties: None,
        objective: None,
        violations: Vec::new(),
        error: None,
    };
    match placed_model(problem, &e.placement)
        .map_err(|err| err.to_string())
        .and_then(|(model, reference, linear)| properties(problem, &model, &reference, &linear))
    {
        Ok(p) => {
            e.objective = Some(objective_value(&problem.objective, &p));
            e.violations = violations(problem, &p);
            e.properties = Some(p);
        }
        Err(reason) => e.error = Some(reason),
    }
    e
}

/// Evaluates unit coordinates.
pub fn evaluate_point(
    problem: &PlacementProblem,
    origin: String,
    x: Vec<f64>,
) -> PlacementEvaluation {
    let placement = decode(problem, &x);
    evaluate(problem, origin, x, placement)
}
