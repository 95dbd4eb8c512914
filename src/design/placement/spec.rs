//! The placement spec: which mounts move together and within which bounds, the targets on
//! the engine's rigid-body modes, the static constraints, the objective and the search, as
//! written ([`PlacementSpecFile`]) and checked ([`PlacementProblem`]).
//!
//! ```json
//! {
//!   "scene": "standard-plain-runup.json",
//!   "placement": {
//!     "groups": [
//!       { "mounts": ["front_left", "front_right", "rear_left", "rear_right"],
//!         "offset_m": { "y": [0.0, 0.1] }, "lateral_tilt_deg": [0, 40],
//!         "rate_scale": [0.5, 2.0] }
//!     ]
//!   },
//!   "targets": { "min_roll_tra_share": 0.9, "frequency_bands_hz": { "all": [4, 20] },
//!                "away_from": [ { "rpm": 800, "order": 2, "relative_margin": 0.2 } ] },
//!   "constraints": { "max_static_deflection_m": 0.01 },
//!   "objective": "roll_decoupling",
//!   "search": { "samples": 64, "seed": 1 }
//! }
//! ```
//!
//! Paths are relative to the spec's folder.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::design::spec::SpecChecks;
use crate::error::{Error, Result};
use crate::scene::{read_json, read_mount, MountFile, ReceiverSpec, SceneFile};

/// The names of the engine's rigid-body modes: each is named by the engine coordinate that
/// holds the largest share of its kinetic energy (docs/physics.md, section 9).
pub const MODE_NAMES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// A placement spec as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSpecFile {
    /// What the study is for.
    #[serde(default)]
    pub description: String,
    /// The scene whose mounts are placed (their cells stay as they are).
    pub scene: String,
    /// The design variables.
    pub placement: PlacementVariablesSpec,
    /// The targets on the engine's rigid-body modes.
    #[serde(default)]
    pub targets: TargetsSpec,
    /// The static constraints.
    #[serde(default)]
    pub constraints: PlacementConstraintsSpec,
    /// What to minimise.
    #[serde(default)]
    pub objective: PlacementObjectiveSpec,
    /// How to search.
    #[serde(default)]
    pub search: PlacementSearchSpec,
}

/// The design variables as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementVariablesSpec {
    /// Groups of mounts that share their variables (a single mount, a symmetric pair, all
    /// four); a mount in no group stays where it is.
    pub groups: Vec<GroupSpec>,
    /// The modes are sought below this frequency, Hz. Default 60.
    #[serde(default = "default_modes_below_hz")]
    pub modes_below_hz: f64,
}

fn default_modes_below_hz() -> f64 {
    60.0
}

/// One group's variables; each is `[min, max]` and absent ones stay as the scene has them.
/// Lateral quantities are signed by the mount's side of the centre of mass, so that a
/// symmetric layout stays symmetric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    /// The mounts, by name.
    pub mounts: Vec<String>,
    /// The engine attachment's offset, m: `x` and `y` outward (away from the centre of
    /// mass's planes), `z` along world z. The receiver attachment follows.
    #[serde(default)]
    pub offset_m: OffsetSpec,
    /// The axis turned about world x, degrees, positive with the engine end towards the
    /// centre of mass's x-z plane (a V seen along the crank).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_tilt_deg: Option<[f64; 2]>,
    /// The axis turned about world y, degrees, positive with the engine end towards the
    /// centre of mass's y-z plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub longitudinal_tilt_deg: Option<[f64; 2]>,
    /// The mount's rates (axial and lateral) scaled by this factor: every segment's area
    /// and the lateral stiffness times it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_scale: Option<[f64; 2]>,
}

/// Offset bounds per axis, m.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OffsetSpec {
    /// Outward along x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 2]>,
    /// Outward along y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; 2]>,
    /// Along world z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 2]>,
}

/// The targets as written; absent ones do not apply.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetsSpec {
    /// The least share of the roll mode's kinetic energy that is pure roll about the torque
    /// roll axis (0..1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_roll_tra_share: Option<f64>,
    /// Frequency bands `[min, max]` Hz by mode name (`x`, `y`, `z`, `roll`, `pitch`,
    /// `yaw`, or `all` for the six).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub frequency_bands_hz: BTreeMap<String, [f64; 2]>,
    /// Excitations every one of the six modes keeps clear of.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub away_from: Vec<AwayFromSpec>,
}

/// An excitation frequency, `order * rpm / 60`, to keep the modes clear of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AwayFromSpec {
    /// The speed, rpm (for example idle).
    pub rpm: f64,
    /// The order (2 for the firing order of an inline-4).
    pub order: f64,
    /// Each mode stays outside `f (1 -+ relative_margin)`.
    pub relative_margin: f64,
}

/// The static constraints as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementConstraintsSpec {
    /// The largest static axial deflection of a mount under the engine's weight, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_static_deflection_m: Option<f64>,
    /// The largest static compressive strain of any segment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_static_strain: Option<f64>,
    /// The largest diameter of any segment after the rate scale, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_diameter_m: Option<f64>,
}

/// The objective as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum PlacementObjectiveSpec {
    /// Minimise the part of the roll mode's kinetic energy that is not pure TRA roll.
    #[default]
    RollDecoupling,
    /// Put one mode at a frequency: minimise `|ln(f / frequency_hz)|`.
    ModeFrequency {
        /// The mode's name.
        mode: String,
        /// The target, Hz.
        frequency_hz: f64,
    },
}

/// Search settings as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlacementSearchSpec {
    /// Latin-hypercube start samples.
    pub samples: usize,
    /// Seed of the sampling.
    pub seed: u64,
    /// How many of the best feasible starts are refined by Nelder-Mead.
    pub refine: usize,
    /// Nelder-Mead iterations per refinement.
    pub iterations: u64,
}

impl Default for PlacementSearchSpec {
    fn default() -> Self {
        PlacementSearchSpec {
            samples: 64,
            seed: 1,
            refine: 4,
            iterations: 200,
        }
    }
}

/// A checked variable: its field in the spec and its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// What it sets.
    pub kind: VariableKind,
    /// Its field in the spec, for reports.
    pub field: String,
    /// `(min, max)`.
    pub bounds: (f64, f64),
}

/// What a variable sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableKind {
    /// Offset along axis 0, 1, 2 (x, y outward; z).
    Offset(usize),
    /// Turn about world x.
    LateralTilt,
    /// Turn about world y.
    LongitudinalTilt,
    /// Rate scale.
    RateScale,
}

/// A checked group.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Indices into the scene's mounts.
    pub mounts: Vec<usize>,
    /// Its variables, in hypercube order.
    pub variables: Vec<Variable>,
}

/// A mode a target names: one of the six, by index into [`MODE_NAMES`].
pub type ModeIndex = usize;

/// The checked targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Targets {
    /// Least TRA share of the roll mode.
    pub min_roll_tra_share: Option<f64>,
    /// `(mode, (min, max) Hz)`, one per mode at most (a named band overrides `all`).
    pub bands_hz: Vec<(ModeIndex, (f64, f64))>,
    /// `(f Hz, relative margin, field)` to keep clear of.
    pub away_from: Vec<(f64, f64, String)>,
}

/// The checked objective.
#[derive(Debug, Clone, PartialEq)]
pub enum PlacementObjective {
    /// `1 - s` of the roll mode.
    RollDecoupling,
    /// `|ln(f / target)|` of a mode.
    ModeFrequency {
        /// The mode.
        mode: ModeIndex,
        /// The target, Hz.
        frequency_hz: f64,
    },
}

/// The checked constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementConstraints {
    /// Largest static deflection, m.
    pub max_static_deflection_m: Option<f64>,
    /// Largest static strain.
    pub max_static_strain: Option<f64>,
    /// Largest diameter, m.
    pub max_diameter_m: Option<f64>,
}

/// A checked placement problem.
#[derive(Debug, Clone)]
pub struct PlacementProblem {
    /// The spec file.
    pub spec_path: PathBuf,
    /// The spec as written (shards carry it).
    pub spec: PlacementSpecFile,
    /// The scene file.
    pub scene_path: PathBuf,
    /// The scene as written.
    pub scene: SceneFile,
    /// Each scene mount's own mount file (read from `mount_file` or inline).
    pub mount_files: Vec<MountFile>,
    /// The groups.
    pub groups: Vec<Group>,
    /// The modes are sought below this, Hz.
    pub modes_below_hz: f64,
    /// The targets.
    pub targets: Targets,
    /// The constraints.
    pub constraints: PlacementConstraints,
    /// The objective.
    pub objective: PlacementObjective,
    /// The search settings.
    pub search: PlacementSearchSpec,
}

impl PlacementProblem {
    /// The number of unit-hypercube coordinates.
    pub fn dimensions(&self) -> usize {
        self.groups.iter().map(|g| g.variables.len()).sum()
    }

    /// Every variable, in hypercube order, with its group.
    pub fn variables(&self) -> impl Iterator<Item = (usize, &Variable)> {
        self.groups
            .iter()
            .enumerate()
            .flat_map(|(g, group)| group.variables.iter().map(move |v| (g, v)))
    }
}

/// Whether a spec's text is a placement spec (an object with a `placement` key).
pub fn is_placement_spec(path: &Path) -> Result<bool> {
    let value: serde_json::Value = read_json(path)?;
    Ok(value.get("placement").is_some())
}

/// Reads and checks a placement spec. Every error names the spec file and the field.
pub fn read_placement_spec(path: &Path) -> Result<PlacementProblem> {
    let spec: PlacementSpecFile = read_json(path)?;
    PlacementProblem::from_spec(path, spec)
}

fn mode_index(name: &str) -> Option<ModeIndex> {
    MODE_NAMES.iter().position(|m| *m == name)
}

impl PlacementProblem {
    /// Checks a parsed spec read from `path`.
    pub fn from_spec(path: &Path, spec: PlacementSpecFile) -> Result<PlacementProblem> {
        let checks = SpecChecks::new(path);
        let err = |field: &str, reason: String| checks.error(field, reason);
        let finite = |field: &str, v: f64| -> Result<f64> {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(field, format!("must be finite (got {v})")))
            }
        };
        let positive = |field: &str, v: f64| checks.positive(field, v);
        let bounds = |field: &str, b: [f64; 2]| -> Result<(f64, f64)> {
            finite(&format!("{field}[0]"), b[0])?;
            finite(&format!("{field}[1]"), b[1])?;
            if b[0] > b[1] {
                return Err(err(
                    field,
                    format!("the lower bound {} is above the upper {}", b[0], b[1]),
                ));
            }
            Ok((b[0], b[1]))
        };

        let (scene_path, _, scene) = checks.scene(&spec.scene)?;
        let mut mount_files = Vec::new();
        for (i, m) in scene.mounts.iter().enumerate() {
            let file = match (&m.mount, &m.mount_file) {
                (Some(inline), _) => inline.clone(),
                (None, Some(f)) => {
                    let p = crate::scene::resolve_beside(&scene_path, f);
                    read_mount(&p).map_err(|e| e.read_as("scene", path))?;
                    read_json(&p).map_err(|e| e.read_as("scene", path))?
                }
                (None, None) => {
                    return Err(err(
                        "scene",
                        format!("{}: mounts[{i}] has no mount", scene_path.display()),
                    ))
                }
            };
            mount_files.push(file);
        }

        let v = &spec.placement;
        if v.groups.is_empty() {
            return Err(err("placement.groups", "lists no group".into()));
        }
        let names: Vec<&str> = scene.mounts.iter().map(|m| m.name.as_str()).collect();
        let mut placed = vec![None::<usize>; names.len()];
        let mut groups = Vec::new();
        for (g, group) in v.groups.iter().enumerate() {
            let field = |f: &str| format!("placement.groups[{g}].{f}");
            if group.mounts.is_empty() {
                return Err(err(&field("mounts"), "lists no mount".into()));
            }
            let mut mounts = Vec::new();
            for (j, name) in group.mounts.iter().enumerate() {
                let f = field(&format!("mounts[{j}]"));
                let i = names.iter().position(|n| n == name).ok_or_else(|| {
                    err(
                        &f,
                        format!(
                            "the scene {} has no mount \"{name}\" (its mounts: {})",
                            scene_path.display(),
                            names.join(", ")
                        ),
                    )
                })?;
                if let Some(other) = placed[i] {
                    return Err(err(
                        &f,
                        format!("\"{name}\" is already in placement.groups[{other}]"),
                    ));
                }
                placed[i] = Some(g);
                mounts.push(i);
            }
            let mut variables = Vec::new();
            for (axis, b) in [group.offset_m.x, group.offset_m.y, group.offset_m.z]
                .into_iter()
                .enumerate()
            {
                if let Some(b) = b {
                    let f = field(&format!("offset_m.{}", ["x", "y", "z"][axis]));
                    let (lo, hi) = bounds(&f, b)?;
                    if lo.abs().max(hi.abs()) > 1.0 {
                        return Err(err(
                            &f,
                            format!("offsets beyond 1 m ({lo}, {hi}) move a mount off any engine"),
                        ));
                    }
                    variables.push(Variable {
                        kind: VariableKind::Offset(axis),
                        field: f,
                        bounds: (lo, hi),
                    });
                }
            }
            for (kind, name, b) in [
                (
                    VariableKind::LateralTilt,
                    "lateral_tilt_deg",
                    group.lateral_tilt_deg,
                ),
                (
                    VariableKind::LongitudinalTilt,
                    "longitudinal_tilt_deg",
                    group.longitudinal_tilt_deg,
                ),
            ] {
                if let Some(b) = b {
                    let f = field(name);
                    let (lo, hi) = bounds(&f, b)?;
                    if lo < -80.0 || hi > 80.0 {
                        return Err(err(
                            &f,
                            format!("a tilt must lie within [-80, 80] degrees (got [{lo}, {hi}])"),
                        ));
                    }
                    variables.push(Variable {
                        kind,
                        field: f,
                        bounds: (lo, hi),
                    });
                }
            }
            if let Some(b) = group.rate_scale {
                let f = field("rate_scale");
                positive(&format!("{f}[0]"), b[0])?;
                let (lo, hi) = bounds(&f, b)?;
                if hi > 100.0 {
                    return Err(err(&f, format!("at most 100 (got {hi})")));
                }
                variables.push(Variable {
                    kind: VariableKind::RateScale,
                    field: f,
                    bounds: (lo, hi),
                });
            }
            if variables.is_empty() {
                return Err(err(
                    &format!("placement.groups[{g}]"),
                    "has no variable (give offset_m, lateral_tilt_deg, longitudinal_tilt_deg or rate_scale)".into(),
                ));
            }
            groups.push(Group { mounts, variables });
        }
        check_own_points(path, &scene_path, &scene, &placed)?;
        let modes_below_hz = positive("placement.modes_below_hz", v.modes_below_hz)?;

        let t = &spec.targets;
        let min_roll_tra_share = match t.min_roll_tra_share {
            None => None,
            Some(s) if s.is_finite() && s > 0.0 && s < 1.0 => Some(s),
            Some(s) => {
                return Err(err(
                    "targets.min_roll_tra_share",
                    format!("must lie in (0, 1) (got {s})"),
                ))
            }
        };
        let mut bands_hz: Vec<(ModeIndex, (f64, f64))> = Vec::new();
        let band_of = |name: &str, b: [f64; 2]| -> Result<(f64, f64)> {
            let f = format!("targets.frequency_bands_hz.{name}");
            positive(&format!("{f}[0]"), b[0])?;
            positive(&format!("{f}[1]"), b[1])?;
            if b[0] >= b[1] {
                return Err(err(
                    &f,
                    format!(
                        "the band is empty: its lower end {} Hz is not below its upper end {} Hz",
                        b[0], b[1]
                    ),
                ));
            }
            if b[1] > modes_below_hz {
                return Err(err(
                    &f,
                    format!("reaches {} Hz, above placement.modes_below_hz {modes_below_hz} Hz where the modes are sought", b[1]),
                ));
            }
            Ok((b[0], b[1]))
        };
        let mut all = None;
        for (name, b) in &t.frequency_bands_hz {
            let band = band_of(name, *b)?;
            if name == "all" {
                all = Some(band);
            } else if let Some(m) = mode_index(name) {
                bands_hz.push((m, band));
            } else {
                return Err(err(
                    &format!("targets.frequency_bands_hz.{name}"),
                    format!(
                        "unknown mode \"{name}\" (the engine's rigid-body modes: {}, or all)",
                        MODE_NAMES.join(", ")
                    ),
                ));
            }
        }
        if let Some(band) = all {
            for m in 0..6 {
                if !bands_hz.iter().any(|(k, _)| *k == m) {
                    bands_hz.push((m, band));
                }
            }
        }
        bands_hz.sort_by_key(|(m, _)| *m);
        let mut away_from = Vec::new();
        for (j, a) in t.away_from.iter().enumerate() {
            let f = |s: &str| format!("targets.away_from[{j}].{s}");
            let rpm = positive(&f("rpm"), a.rpm)?;
            let order = positive(&f("order"), a.order)?;
            if !(a.relative_margin.is_finite()
                && a.relative_margin > 0.0
                && a.relative_margin < 1.0)
            {
                return Err(err(
                    &f("relative_margin"),
                    format!("must lie in (0, 1) (got {})", a.relative_margin),
                ));
            }
            away_from.push((
                order * rpm / 60.0,
                a.relative_margin,
                format!("targets.away_from[{j}]"),
            ));
        }

        let c = &spec.constraints;
        let optional = |name: &str, v: Option<f64>| checks.optional_limit(name, v);
        let constraints = PlacementConstraints {
            max_static_deflection_m: optional(
                "max_static_deflection_m",
                c.max_static_deflection_m,
            )?,
            max_static_strain: optional("max_static_strain", c.max_static_strain)?,
            max_diameter_m: optional("max_diameter_m", c.max_diameter_m)?,
        };

        let objective = match &spec.objective {
            PlacementObjectiveSpec::RollDecoupling => PlacementObjective::RollDecoupling,
            PlacementObjectiveSpec::ModeFrequency { mode, frequency_hz } => {
                let m = mode_index(mode).ok_or_else(|| {
                    err(
                        "objective.mode_frequency.mode",
                        format!(
                            "unknown mode \"{mode}\" (the engine's rigid-body modes: {})",
                            MODE_NAMES.join(", ")
                        ),
                    )
                })?;
                let f = positive("objective.mode_frequency.frequency_hz", *frequency_hz)?;
                if f >= modes_below_hz {
                    return Err(err(
                        "objective.mode_frequency.frequency_hz",
                        format!("{f} Hz is not below placement.modes_below_hz {modes_below_hz} Hz where the modes are sought"),
                    ));
                }
                PlacementObjective::ModeFrequency {
                    mode: m,
                    frequency_hz: f,
                }
            }
        };

        let s = &spec.search;
        checks.search_counts(s.samples, s.iterations, s.refine)?;

        Ok(PlacementProblem {
            spec_path: path.to_path_buf(),
            scene_path,
            scene,
            mount_files,
            groups,
            modes_below_hz,
            targets: Targets {
                min_roll_tra_share,
                bands_hz,
                away_from,
            },
            constraints,
            objective,
            search: spec.search.clone(),
            spec,
        })
    }
}

/// A placed mount moves its own attachment points: no point it uses may be shared with
/// another mount.
fn check_own_points(
    spec_path: &Path,
    scene_path: &Path,
    scene: &SceneFile,
    placed: &[Option<usize>],
) -> Result<()> {
    let receiver_fixed = matches!(scene.receiver, ReceiverSpec::Fixed { .. });
    for (i, m) in scene.mounts.iter().enumerate() {
        let Some(g) = placed[i] else { continue };
        for (j, other) in scene.mounts.iter().enumerate() {
            if i == j {
                continue;
            }
            let shared = if other.engine_point == m.engine_point {
                Some(format!("engine point \"{}\"", m.engine_point))
            } else if other.receiver_point == m.receiver_point {
                Some(format!(
                    "{} point \"{}\"",
                    if receiver_fixed { "ground" } else { "receiver" },
                    m.receiver_point
                ))
            } else {
                None
            };
            if let Some(what) = shared {
                return Err(Error::field(
                    spec_path,
                    format!("placement.groups[{g}]"),
                    format!(
                        "{}: mounts \"{}\" and \"{}\" share the {what}; a placed mount needs attachment points of its own",
                        scene_path.display(),
                        m.name,
                        other.name
                    ),
                ));
            }
        }
    }
    Ok(())
}
