//! A candidate design: its decoding from the unit hypercube, its mount, the scene it goes
//! into, its properties and its constraint violations.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::spec::{mount_spans, Constraints, DesignProblem};
use crate::error::{Error, Result};
use crate::linear::{LinearModel, RestState};
use crate::model::Model;
use crate::mount::Mount;
use crate::scene::{LumpingSpec, MaterialSpec, MountFile, SceneFile, SegmentSpec};
use crate::tmm::{Damping, Segment};

/// A concrete design: a cell of segments repeated `cells` times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// The number of cells.
    pub cells: usize,
    /// The cell's segments, engine side first.
    pub cell: Vec<SegmentSpec>,
}

impl Design {
    /// The design as a mount file, carrying the definitions of `materials` (a spec's own
    /// materials) that its segments use.
    pub fn mount_file(
        &self,
        description: impl Into<String>,
        materials: &BTreeMap<String, MaterialSpec>,
    ) -> MountFile {
        MountFile {
            description: description.into(),
            materials: materials
                .iter()
                .filter(|(name, _)| self.cell.iter().any(|s| &s.material == *name))
                .map(|(name, m)| (name.clone(), m.clone()))
                .collect(),
            engine_end: Vec::new(),
            cell: self.cell.clone(),
            cells: self.cells,
            receiver_end: Vec::new(),
        }
    }

    /// A one-line summary: `3 x [aluminium D 40.0 L 10.0 | rubber D 45.0 L 20.0] mm`.
    pub fn summary(&self) -> String {
        let segs: Vec<String> = self
            .cell
            .iter()
            .map(|s| {
                format!(
                    "{} D {:.1} L {:.1}",
                    s.material,
                    s.diameter_m * 1e3,
                    s.length_m * 1e3
                )
            })
            .collect();
        format!("{} x [{}] mm", self.cells, segs.join(" | "))
    }
}

/// The number of unit-hypercube coordinates of a problem: the cell count, then per segment
/// its material, its diameter and (unless solved from the stiffness) its length.
pub fn dimensions(problem: &DesignProblem) -> usize {
    1 + problem
        .cell
        .iter()
        .map(|s| 2 + usize::from(!s.length_from_static_stiffness))
        .sum::<usize>()
}

/// The indices of the continuous coordinates (diameters and lengths), which the local
/// refinement moves; the cell count and the materials stay as the start has them.
pub fn continuous_coordinates(problem: &DesignProblem) -> Vec<usize> {
    let mut out = Vec::new();
    let mut at = 1;
    for s in &problem.cell {
        out.push(at + 1);
        if !s.length_from_static_stiffness {
            out.push(at + 2);
        }
        at += 2 + usize::from(!s.length_from_static_stiffness);
    }
    out
}

fn pick(x: f64, count: usize) -> usize {
    ((x.clamp(0.0, 1.0) * count as f64) as usize).min(count - 1)
}

fn lerp(x: f64, (lo, hi): (f64, f64)) -> f64 {
    lo + x.clamp(0.0, 1.0) * (hi - lo)
}

/// A bound that a candidate breaks, with how far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// The constraint's field in the spec (for example `constraints.max_static_strain`).
    pub constraint: String,
    /// The candidate's value.
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// How far beyond, relative to the limit (> 0).
    pub excess: f64,
}

impl Violation {
    /// `constraints.NAME`, broken when `value` is above its `limit` (if it has one).
    pub fn above(name: &str, value: f64, limit: Option<f64>) -> Option<Violation> {
        let limit = limit?;
        (value > limit).then(|| Violation {
            constraint: format!("constraints.{name}"),
            value,
            limit,
            excess: value / limit - 1.0,
        })
    }
}

/// `constraints.NAME (value of limit)` when `value` lies within `slack` (relative) of its
/// upper `limit`, if it has one: a binding constraint.
pub fn near_limit(name: &str, value: f64, limit: Option<f64>, slack: f64) -> Option<String> {
    let limit = limit?;
    (value >= limit * (1.0 - slack))
        .then(|| format!("constraints.{name} ({value:.4} of {limit:.4})"))
}

/// Decodes unit coordinates `x` into a design. A length solved from the static stiffness
/// is clamped into its bounds; the returned violation says by how much it had to be.
pub fn decode(problem: &DesignProblem, x: &[f64]) -> (Design, Option<Violation>) {
    let (c_min, c_max) = problem.cells;
    let cells = c_min + pick(x[0], c_max - c_min + 1);
    let mut at = 1;
    let mut cell = Vec::new();
    let mut derived = None;
    for (i, s) in problem.cell.iter().enumerate() {
        let material = &s.materials[pick(x[at], s.materials.len())];
        let diameter_m = lerp(x[at + 1], s.diameter_m);
        let length_m = if s.length_from_static_stiffness {
            derived = Some(i);
            s.length_m.0
        } else {
            lerp(x[at + 2], s.length_m)
        };
        at += 2 + usize::from(!s.length_from_static_stiffness);
        cell.push(SegmentSpec {
            material: material.name.clone(),
            diameter_m,
            length_m,
        });
    }
    let mut violation = None;
    if let (Some(j), Some((k_target, _))) = (derived, problem.constraints.static_stiffness) {
        // The mount's compliance is cells * sum L_i / (E_i A_i); solve for L_j.
        let compliance = |s: &SegmentSpec, m: &crate::material::Material| {
            s.length_m / (m.youngs_modulus_pa * std::f64::consts::PI * s.diameter_m.powi(2) / 4.0)
        };
        let material_of = |i: usize, s: &SegmentSpec| {
            problem.cell[i]
                .materials
                .iter()
                .find(|m| m.name == s.material)
                .cloned()
                .expect("the material was picked from this list")
        };
        let others: f64 = cell
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != j)
            .map(|(i, s)| compliance(s, &material_of(i, s)))
            .sum();
        let m = material_of(j, &cell[j]);
        let ea = m.youngs_modulus_pa * std::f64::consts::PI * cell[j].diameter_m.powi(2) / 4.0;
        let wanted = (1.0 / (k_target * cells as f64) - others) * ea;
        let (lo, hi) = problem.cell[j].length_m;
        let field = format!("cell[{j}].length_m");
        if wanted < lo {
            violation = Some(Violation {
                constraint: field,
                value: wanted,
                limit: lo,
                excess: (lo - wanted) / lo,
            });
        } else if wanted > hi {
            violation = Some(Violation {
                constraint: field,
                value: wanted,
                limit: hi,
                excess: (wanted - hi) / hi,
            });
        }
        cell[j].length_m = wanted.clamp(lo, hi);
    }
    (Design { cells, cell }, violation)
}

/// What a design is, before any dynamics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Properties {
    /// Static axial stiffness, N/m.
    pub static_stiffness_n_m: f64,
    /// Mass of one mount, kg.
    pub mass_kg: f64,
    /// Length, m.
    pub length_m: f64,
    /// Largest segment diameter, m.
    pub max_diameter_m: f64,
    /// First natural frequency with both ends held (the first surge mode), Hz; None if
    /// above the search limit.
    pub first_surge_hz: Option<f64>,
    /// Largest static deflection of a mount in the scene's equilibrium, m.
    pub static_deflection_m: f64,
    /// Largest static strain of any segment, and the segment (index in the cell).
    pub max_static_strain: f64,
    /// The segment of the largest strain.
    pub max_strain_segment: usize,
}

/// The upper end of the first-surge search, Hz.
pub const SURGE_SEARCH_LIMIT_HZ: f64 = 50_000.0;

/// The first natural frequency of the mount with both ends held, from its undamped
/// continuum transfer matrix: the first root of `T_12(f)` (with `u_0 = u_N = 0`,
/// `u_N = T_12 F_0`). Bracketed on a grid of at most pi/16 of phase per step through the
/// whole mount, then bisected.
pub fn first_surge_hz(mount: &Mount) -> Option<f64> {
    let travel: f64 = mount.segments().map(Segment::travel_time_s).sum();
    let t12 = |f: f64| mount.transfer_matrix(crate::tmm::omega_rad_s(f), Damping::None)[(0, 1)].re;
    let step_hz = 1.0 / (32.0 * travel);
    let mut f0 = step_hz * 1e-3;
    let mut v0 = t12(f0);
    while f0 < SURGE_SEARCH_LIMIT_HZ {
        let f1 = f0 + step_hz;
        let v1 = t12(f1);
        if v0 == 0.0 {
            return Some(f0);
        }
        if v0.signum() != v1.signum() {
            let (mut a, mut b, mut va) = (f0, f1, v0);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                let vm = t12(m);
                if vm.signum() == va.signum() {
                    a = m;
                    va = vm;
                } else {
                    b = m;
                }
                if b - a <= 1e-12 * b {
                    break;
                }
            }
            return Some(0.5 * (a + b));
        }
        f0 = f1;
        v0 = v1;
    }
    None
}

/// The scene with every mount replaced by `mount` (lumped automatically for `f_max_hz`)
/// and the engine moved along the mounts' axis so that its attachments sit on the new
/// length.
pub fn scene_with_mount(problem: &DesignProblem, mount: &MountFile, length_m: f64) -> SceneFile {
    let mut scene = problem.scene.clone();
    let span = mount_spans(&scene)
        .first()
        .copied()
        .flatten()
        .expect("checked when the spec was read");
    let shift = span.normalize() * (length_m - span.norm());
    for (p, d) in scene.engine.position_m.iter_mut().zip(shift.iter()) {
        *p += d;
    }
    for m in &mut scene.mounts {
        m.mount_file = None;
        m.mount = Some(mount.clone());
        m.lumping = LumpingSpec {
            f_max_hz: Some(problem.lumping_f_max_hz),
            cell: None,
            engine_end: Vec::new(),
            receiver_end: Vec::new(),
        };
    }
    scene
}

/// The checked model of the scene with `mount` in it.
pub fn model_with_mount(problem: &DesignProblem, mount: &MountFile) -> Result<(Mount, Model)> {
    let checked = mount
        .to_mount_in("candidate", problem.spec_path.parent())
        .map_err(|e| {
            Error::field(
                &problem.spec_path,
                format!("candidate.{}", e.field),
                e.reason,
            )
        })?;
    let scene = scene_with_mount(problem, mount, checked.length_m());
    let model = Model::from_scene(&scene, &problem.scene_path)?;
    Ok((checked, model))
}

/// The linear model of a candidate's scene about its rest state, the static balance of the
/// full nonlinear model ([`RestState::solve`]), from the model about the unloaded reference
/// `reference`: the model `steady` and `modes` solve, so that a scene whose rest state turns
/// the engine is linearised alike.
pub fn linear_about_rest(model: &Model, reference: &LinearModel) -> Result<LinearModel> {
    RestState::solve(model, reference).map(|(_, linear)| linear)
}

/// The properties of a mount in the problem's scene, with its linear model about the
/// unloaded reference (the static deflection is measured from there).
pub fn properties(mount: &Mount, linear: &LinearModel) -> Result<Properties> {
    let q = linear.static_equilibrium()?;
    let mut deflection: f64 = 0.0;
    for maps in &linear.mounts {
        let top: f64 = (0..6).map(|i| maps.engine_axial[i] * q[i]).sum();
        let bottom: f64 = match &maps.receiver_axial {
            Some(r) => (0..6).map(|i| r[i] * q[6 + i]).sum(),
            None => 0.0,
        };
        deflection = deflection.max((top - bottom).abs());
    }
    let k = mount.static_stiffness_n_m();
    let force_n = k * deflection;
    let (mut strain, mut at) = (0.0, 0);
    for (i, s) in mount.cell().iter().enumerate() {
        let e = force_n / (s.material.youngs_modulus_pa * s.area_m2());
        if e > strain {
            strain = e;
            at = i;
        }
    }
    Ok(Properties {
        static_stiffness_n_m: k,
        mass_kg: mount.mass_kg(),
        length_m: mount.length_m(),
        max_diameter_m: mount.segments().map(|s| s.diameter_m).fold(0.0, f64::max),
        first_surge_hz: first_surge_hz(mount),
        static_deflection_m: deflection,
        max_static_strain: strain,
        max_strain_segment: at,
    })
}

/// The constraints a design with `p` breaks.
pub fn violations(c: &Constraints, p: &Properties) -> Vec<Violation> {
    let mut out = Vec::new();
    let mut above = |name: &str, value: f64, limit: Option<f64>| {
        out.extend(Violation::above(name, value, limit))
    };
    above(
        "max_static_deflection_m",
        p.static_deflection_m,
        c.max_static_deflection_m,
    );
    above(
        "max_static_strain",
        p.max_static_strain,
        Some(c.max_static_strain),
    );
    above("max_length_m", p.length_m, c.max_length_m);
    above("max_mass_kg", p.mass_kg, c.max_mass_kg);
    above("max_diameter_m", p.max_diameter_m, c.max_diameter_m);
    if let Some((target, rtol)) = c.static_stiffness {
        let off = (p.static_stiffness_n_m / target - 1.0).abs();
        // A solved length meets the target to rounding, summed in another order.
        if off > rtol + 1e-9 {
            out.push(Violation {
                constraint: "constraints.static_stiffness".into(),
                value: p.static_stiffness_n_m,
                limit: target,
                excess: off - rtol,
            });
        }
    }
    if let Some(min) = c.min_first_surge_hz {
        let f = p.first_surge_hz.unwrap_or(f64::INFINITY);
        if f < min {
            out.push(Violation {
                constraint: "constraints.min_first_surge_hz".into(),
                value: f,
                limit: min,
                excess: 1.0 - f / min,
            });
        }
    }
    out
}

/// The constraints within `slack` (relative) of their limits: the binding ones.
pub fn binding(c: &Constraints, p: &Properties, slack: f64) -> Vec<String> {
    let mut out = Vec::new();
    let mut near = |name: &str, value: f64, limit: Option<f64>| {
        out.extend(near_limit(name, value, limit, slack));
    };
    near(
        "max_static_deflection_m",
        p.static_deflection_m,
        c.max_static_deflection_m,
    );
    near(
        "max_static_strain",
        p.max_static_strain,
        Some(c.max_static_strain),
    );
    near("max_length_m", p.length_m, c.max_length_m);
    near("max_mass_kg", p.mass_kg, c.max_mass_kg);
    near("max_diameter_m", p.max_diameter_m, c.max_diameter_m);
    if let (Some(min), Some(f)) = (c.min_first_surge_hz, p.first_surge_hz) {
        if f <= min * (1.0 + slack) {
            out.push(format!(
                "constraints.min_first_surge_hz ({f:.1} of {min:.1} Hz)"
            ));
        }
    }
    out
}

/// Checks that a file path for the designed mount is usable by a scene (its stem names
/// the mount in reports).
pub fn mount_label(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "designed".into())
}

/// The name of each unit coordinate, as the spec calls the variable.
pub fn coordinate_names(problem: &DesignProblem) -> Vec<String> {
    let mut out = vec!["cells".to_string()];
    for (i, s) in problem.cell.iter().enumerate() {
        out.push(format!("cell[{i}].materials"));
        out.push(format!("cell[{i}].diameter_m"));
        if !s.length_from_static_stiffness {
            out.push(format!("cell[{i}].length_m"));
        }
    }
    out
}

/// The continuous variables of `x` at a bound of their range (within `tol` of it, in unit
/// coordinates): `cell[1].diameter_m at its lower bound`.
pub fn variables_at_bounds(problem: &DesignProblem, x: &[f64], tol: f64) -> Vec<String> {
    let names = coordinate_names(problem);
    continuous_coordinates(problem)
        .into_iter()
        .filter_map(|i| {
            let v = *x.get(i)?;
            if v <= tol {
                Some(format!("{} at its lower bound", names[i]))
            } else if v >= 1.0 - tol {
                Some(format!("{} at its upper bound", names[i]))
            } else {
                None
            }
        })
        .collect()
}
