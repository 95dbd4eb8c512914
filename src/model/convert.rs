//! `SceneFile` to `Model`: every check that needs only the file, with the field path.

use std::path::Path;

use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};

use super::{
    in_plane_pair, Body, GroundSpring, Model, MountModel, Receiver, Rotor, RotorKind, SpeedProfile,
    TimeSettings,
};
use crate::error::{Error, Result};
use crate::mount::{LumpedChain, LumpingRule, MountLumping, SegmentLumping, Snubber};
use crate::scene::{
    read_json, BodySpec, InertiaSpec, LumpEntry, LumpingSpec, MountFile, ReceiverSpec, SceneFile,
    SnubberSpec, SpeedSpec,
};

/// Relative tolerance of the attachment geometry (alignment and length).
const GEOMETRY_TOLERANCE: f64 = 1e-6;

/// Most chain nodes over all mounts of a scene. The linear model is dense (`n^2` entries per
/// matrix), so a chain of millions of nodes would exhaust memory rather than run; 4000
/// nodes keep each matrix near 128 MB, far above any mount lumped for a realistic `f_max`
/// (the standard scenes have 164).
pub const MAX_CHAIN_NODES: usize = 4000;

/// Most segments of one mount in a scene, cells expanded (`cells` times the cell's segments,
/// plus the ends). The chain is built, and the length summed, segment by segment, so a
/// mount of 10^12 cells would never finish converting.
pub const MAX_SEGMENTS: usize = 4000;

/// Most chain sub-steps per body step (`dt_s / chain_substep_max_s`, rounded up).
pub const MAX_CHAIN_SUBSTEPS: usize = 1_000_000;

/// `value <= bound`, false if either is NaN: a check written with it fails on a NaN.
fn at_most(value: f64, bound: f64) -> bool {
    value <= bound
}

/// A number for messages, to 7 significant digits without trailing zeros: close enough to
/// the exact value that a recording rate quoted this way passes its check (which allows
/// 1e-6 relative), short enough to read (`50000`, not `49999.99999999999`).
fn fmt_sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if !(-4.0..=15.0).contains(&magnitude) {
        let s = format!("{x:.6e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let decimals = (6.0 - magnitude).max(0.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A vector in metres for messages: `(x, y, z)` to the micrometre.
fn fmt_m(v: &Vector3<f64>) -> String {
    format!("({:.6}, {:.6}, {:.6}) m", v.x, v.y, v.z)
}

/// The names of `points` for messages: `a, b, c`, or `none`.
fn point_names(points: &std::collections::BTreeMap<String, [f64; 3]>) -> String {
    if points.is_empty() {
        "none".to_string()
    } else {
        points.keys().cloned().collect::<Vec<_>>().join(", ")
    }
}

struct Ctx<'a> {
    path: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::field(self.path, field, reason)
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be positive and finite (got {v})")))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be finite and not negative (got {v})")))
        }
    }

    fn finite3(&self, field: &str, v: [f64; 3]) -> Result<Vector3<f64>> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::from(v))
        } else {
            Err(self.err(field, format!("must be finite (got {v:?})")))
        }
    }

    fn unit(&self, field: &str, v: [f64; 3]) -> Result<Unit<Vector3<f64>>> {
        let v = self.finite3(field, v)?;
        if v.norm() == 0.0 {
            return Err(self.err(field, "must be a non-zero vector"));
        }
        Ok(Unit::new_normalize(v))
    }
}

impl Model {
    /// Converts a scene read from `path` into the checked model. Mount files are resolved
    /// relative to the scene's folder. The checks run in the order of the parts: gravity,
    /// the rotors and speed ([`rotors_and_speed`]), the bodies as given ([`body`]), the mounts
    /// ([`mounts`]), the bodies with the chain end masses bolted on ([`loaded_bodies`]), and
    /// the time settings ([`time_settings`]).
    pub fn from_scene(scene: &SceneFile, path: &Path) -> Result<Model> {
        let ctx = Ctx { path };
        let mut warnings = Vec::new();
        let gravity = ctx.finite3("gravity_m_s2", scene.gravity_m_s2)?;
        let (rotors, speed) = rotors_and_speed(&ctx, scene, &mut warnings)?;
        let torques = super::torque::torques_of(path, &scene.torques, &speed)?;
        let max_excitation_hz = super::max_excitation_hz(&rotors, &torques, &speed);
        let engine_raw = body(&ctx, "engine", &scene.engine)?;
        let receiver_raw = match &scene.receiver {
            ReceiverSpec::Fixed { .. } => None,
            ReceiverSpec::Body(b) => Some(body(&ctx, "receiver.body", b)?),
        };
        let mounts = mounts(
            &ctx,
            scene,
            (&engine_raw, receiver_raw.as_ref()),
            max_excitation_hz,
            &mut warnings,
        )?;
        let (engine, receiver) = loaded_bodies(&ctx, scene, engine_raw, receiver_raw, &mounts)?;
        let time = time_settings(&ctx, scene, max_excitation_hz)?;
        Ok(Model {
            description: scene.description.clone(),
            engine,
            rotors,
            torques,
            speed,
            mounts,
            receiver,
            gravity_m_s2: gravity,
            time,
            warnings,
        })
    }
}

/// The rotors and the crank speed profile, with a warning for a speed that drives nothing.
fn rotors_and_speed(
    ctx: &Ctx,
    scene: &SceneFile,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Rotor>, SpeedProfile)> {
    let rotors = scene
        .rotors
        .iter()
        .enumerate()
        .map(|(i, r)| rotor(ctx, i, r))
        .collect::<Result<Vec<_>>>()?;
    let speed = speed_profile(ctx, &scene.speed, scene.initial_crank_angle_deg)?;
    if rotors.is_empty() && scene.torques.is_empty() && speed.max_omega_rad_s() > 0.0 {
        warnings.push(format!(
            "{}: rotors: the list is empty, so the speed profile drives nothing",
            ctx.path.display()
        ));
    }
    Ok((rotors, speed))
}

/// The engine and the receiver with each mount's chain end nodes added as point masses at
/// their attachment points, and the receiver's ground springs.
fn loaded_bodies(
    ctx: &Ctx,
    scene: &SceneFile,
    engine_raw: Body,
    receiver_raw: Option<Body>,
    mounts: &[MountModel],
) -> Result<(Body, Receiver)> {
    let engine_masses: Vec<(f64, Vector3<f64>)> = mounts
        .iter()
        .map(|m| (m.chain.node_masses_kg()[0], m.engine_point_m))
        .collect();
    let engine = engine_raw.with_point_masses(&engine_masses);
    check_body(ctx, "engine", &engine)?;
    let receiver = match (&scene.receiver, receiver_raw) {
        (ReceiverSpec::Body(spec), Some(raw)) => {
            let masses: Vec<(f64, Vector3<f64>)> = mounts
                .iter()
                .map(|m| {
                    let nodes = m.chain.node_masses_kg();
                    (nodes[nodes.len() - 1], m.receiver_point_m)
                })
                .collect();
            let ground = spec
                .ground
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let f = |s: &str| format!("receiver.body.ground[{i}].{s}");
                    for (j, k) in g.stiffness_n_m.iter().enumerate() {
                        ctx.non_negative(&format!("{}[{j}]", f("stiffness_n_m")), *k)?;
                    }
                    for (j, c) in g.damping_n_s_m.iter().enumerate() {
                        ctx.non_negative(&format!("{}[{j}]", f("damping_n_s_m")), *c)?;
                    }
                    Ok(GroundSpring {
                        point_m: ctx.finite3(&f("point_m"), g.point_m)?,
                        stiffness_n_m: Vector3::from(g.stiffness_n_m),
                        damping_n_s_m: Vector3::from(g.damping_n_s_m),
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            let body = raw.with_point_masses(&masses);
            check_body(ctx, "receiver.body", &body)?;
            Receiver::Body { body, ground }
        }
        _ => Receiver::Fixed,
    };
    Ok((engine, receiver))
}

/// Every mount of the scene, each read ([`mount_of`]), lumped ([`chain_of`]) and placed
/// between the bodies as given ([`placement`]).
fn mounts(
    ctx: &Ctx,
    scene: &SceneFile,
    bodies: (&Body, Option<&Body>),
    max_excitation_hz: f64,
    warnings: &mut Vec<String>,
) -> Result<Vec<MountModel>> {
    if scene.mounts.is_empty() {
        return Err(ctx.err("mounts", "a scene needs at least one mount"));
    }
    let mut mounts = Vec::new();
    let mut chain_nodes_in_scene = 0usize;
    for (i, spec) in scene.mounts.iter().enumerate() {
        let (mount, mount_path) = mount_of(ctx, i, spec)?;
        let (lumping, chain) = chain_of(
            ctx,
            i,
            spec,
            &mount,
            mount_path.is_some(),
            &mut chain_nodes_in_scene,
        )?;
        let field = |f: &str| format!("mounts[{i}].{f}");
        if let Some(f) = spec.lumping.f_max_hz {
            if f < max_excitation_hz {
                warnings.push(format!(
                    "{}: {}: {f} Hz is below the highest excitation frequency {max_excitation_hz:.1} Hz",
                    ctx.path.display(),
                    field("lumping.f_max_hz")
                ));
            }
        }
        let lateral =
            ctx.non_negative(&field("lateral_stiffness_n_m"), spec.lateral_stiffness_n_m)?;
        let f_ref = ctx.positive(&field("damping_reference_hz"), spec.damping_reference_hz)?;
        let omega_ref = std::f64::consts::TAU * f_ref;
        let dashpots_n_s_m = chain.dashpots_n_s_m(omega_ref);
        if let Some(j) = dashpots_n_s_m.iter().position(|c| !c.is_finite()) {
            return Err(ctx.err(
                field("damping_reference_hz"),
                format!(
                    "{f_ref} Hz makes the dashpot of chain spring {j} infinite (c = eta k / omega_ref)"
                ),
            ));
        }
        let at = placement(ctx, i, spec, scene, bodies, mount.length_m())?;
        let source = match &mount_path {
            Some(p) => p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "mount".into()),
            None => "inline".into(),
        };
        mounts.push(MountModel {
            name: spec.name.clone(),
            source,
            dashpots_n_s_m,
            mount,
            lumping,
            chain,
            engine_point_m: at.engine_point_m,
            receiver_point_m: at.receiver_point_m,
            direction: at.direction,
            lateral_stiffness_n_m: lateral,
            damping_reference_hz: f_ref,
            snubber: spec
                .snubber
                .as_ref()
                .map(|s| snubber(ctx, &field("snubber"), s))
                .transpose()?,
        });
    }
    Ok(mounts)
}

/// A snubber as written, checked: gaps not negative (at least one), a positive contact
/// stiffness, a damping not negative.
fn snubber(ctx: &Ctx, field: &str, spec: &SnubberSpec) -> Result<Snubber> {
    let gap = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        match v {
            None => Ok(None),
            Some(g) if g.is_finite() && g >= 0.0 => Ok(Some(g)),
            Some(g) => Err(ctx.err(
                format!("{field}.{name}"),
                format!("a gap is a free travel and must be finite and not negative (got {g} m)"),
            )),
        }
    };
    let compression_gap_m = gap("compression_gap_m", spec.compression_gap_m)?;
    let rebound_gap_m = gap("rebound_gap_m", spec.rebound_gap_m)?;
    if compression_gap_m.is_none() && rebound_gap_m.is_none() {
        return Err(ctx.err(
            field,
            "a snubber needs a compression_gap_m, a rebound_gap_m or both",
        ));
    }
    let contact_stiffness_n_m = ctx.positive(
        &format!("{field}.contact_stiffness_n_m"),
        spec.contact_stiffness_n_m,
    )?;
    let hunt_crossley_damping_s_m = ctx.non_negative(
        &format!("{field}.hunt_crossley_damping_s_m"),
        spec.hunt_crossley_damping_s_m,
    )?;
    Ok(Snubber {
        compression_gap_m,
        rebound_gap_m,
        contact_stiffness_n_m,
        hunt_crossley_damping_s_m,
    })
}

/// Mount `i`'s mount, from its file (resolved beside the scene) or inline, with the file's
/// path if it has one.
fn mount_of(
    ctx: &Ctx,
    i: usize,
    spec: &crate::scene::MountPlacementSpec,
) -> Result<(crate::mount::Mount, Option<std::path::PathBuf>)> {
    let path = ctx.path;
    let field = |f: &str| format!("mounts[{i}].{f}");
    let (file, mount_path) = match (&spec.mount_file, &spec.mount) {
        (Some(file), None) => {
            let mount_path = crate::scene::resolve_beside(path, file);
            if same_file(&mount_path, path) {
                return Err(ctx.err(
                    field("mount_file"),
                    "is the scene file itself (a cyclic include)",
                ));
            }
            if !mount_path.is_file() {
                return Err(ctx.err(
                    field("mount_file"),
                    format!("no mount file at {}", mount_path.display()),
                ));
            }
            let parsed: MountFile =
                read_json(&mount_path).map_err(|e| e.read_as(&field("mount_file"), path))?;
            (parsed, Some(mount_path))
        }
        (None, Some(inline)) => (inline.clone(), None),
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                format!("mounts[{i}]"),
                "gives both mount_file and mount: give exactly one",
            ))
        }
        (None, None) => {
            return Err(ctx.err(
                format!("mounts[{i}]"),
                "gives neither mount_file nor mount: give exactly one",
            ))
        }
    };
    let folder = match &mount_path {
        Some(p) => p.parent().map(Path::to_path_buf),
        None => path.parent().map(Path::to_path_buf),
    };
    let mount = file
        .to_mount_in(&spec.name, folder.as_deref())
        .map_err(|e| match &mount_path {
            Some(p) => Error::field(p, e.field, e.reason).read_as(&field("mount_file"), path),
            None => ctx.err(field(&format!("mount.{}", e.field)), e.reason),
        })?;
    Ok((mount, mount_path))
}

/// Mount `i`'s lumping and lumped chain, within the scene's bounds on segments and on chain
/// nodes (`chain_nodes_in_scene` counts the nodes of the mounts so far).
fn chain_of(
    ctx: &Ctx,
    i: usize,
    spec: &crate::scene::MountPlacementSpec,
    mount: &crate::mount::Mount,
    from_file: bool,
    chain_nodes_in_scene: &mut usize,
) -> Result<(MountLumping, LumpedChain)> {
    let field = |f: &str| format!("mounts[{i}].{f}");
    let segments = mount.segment_count();
    if segments > MAX_SEGMENTS {
        let blame = if from_file {
            field("mount_file")
        } else {
            field("mount.cells")
        };
        return Err(ctx.err(
            blame,
            format!(
                "{} cells of {} segments make {} segments; a mount in a scene has at most {MAX_SEGMENTS}",
                mount.cells(),
                mount.cell().len(),
                fmt_count(segments)
            ),
        ));
    }
    let lumping = lumping(ctx, i, &spec.lumping, mount)?;
    let nodes = lumping.chain_nodes(mount);
    *chain_nodes_in_scene = chain_nodes_in_scene.saturating_add(nodes);
    if *chain_nodes_in_scene > MAX_CHAIN_NODES {
        let blame = if spec.lumping.f_max_hz.is_some() {
            field("lumping.f_max_hz")
        } else {
            field("lumping")
        };
        return Err(ctx.err(
            blame,
            format!(
                "this mount's chain has {} nodes, {} with the mounts before it; a scene holds at most {MAX_CHAIN_NODES} (its linear model is dense): use fewer elements",
                fmt_count(nodes),
                fmt_count(*chain_nodes_in_scene)
            ),
        ));
    }
    let chain = LumpedChain::of_mount(mount, &lumping)
        .map_err(|e| ctx.err(field(&format!("lumping.{}", e.field)), e.reason))?;
    check_chain(ctx, &field("mount"), &chain)?;
    Ok((lumping, chain))
}

/// Where a mount sits: its engine point (engine frame), its receiver point (receiver frame,
/// or world if fixed) and its unit direction from the engine side to the receiver side.
struct Placement {
    engine_point_m: Vector3<f64>,
    receiver_point_m: Vector3<f64>,
    direction: Unit<Vector3<f64>>,
}

/// Where mount `i` sits, checked to lie on its axis and to be its `length_m` apart in the
/// unloaded state.
fn placement(
    ctx: &Ctx,
    i: usize,
    spec: &crate::scene::MountPlacementSpec,
    scene: &SceneFile,
    (engine_raw, receiver_raw): (&Body, Option<&Body>),
    length: f64,
) -> Result<Placement> {
    let field = |f: &str| format!("mounts[{i}].{f}");
    let receiver_points = match &scene.receiver {
        ReceiverSpec::Fixed { points_m } => points_m,
        ReceiverSpec::Body(b) => &b.points_m,
    };
    let engine_point = *scene
        .engine
        .points_m
        .get(&spec.engine_point)
        .ok_or_else(|| {
            ctx.err(
                field("engine_point"),
                format!(
                    "no point \"{}\" in engine.points_m (it has {})",
                    spec.engine_point,
                    point_names(&scene.engine.points_m)
                ),
            )
        })?;
    let receiver_point = *receiver_points.get(&spec.receiver_point).ok_or_else(|| {
        ctx.err(
            field("receiver_point"),
            format!(
                "no point \"{}\" among the receiver's points_m (it has {})",
                spec.receiver_point,
                point_names(receiver_points)
            ),
        )
    })?;
    let engine_point = ctx.finite3(&field("engine_point"), engine_point)?;
    let receiver_point = ctx.finite3(&field("receiver_point"), receiver_point)?;
    let axis = ctx.unit(&field("axis"), spec.axis)?;
    let top = engine_raw.world_point(&engine_point);
    let bottom = match receiver_raw {
        Some(b) => b.world_point(&receiver_point),
        None => receiver_point,
    };
    let span = bottom - top;
    if !(span.iter().all(|x| x.is_finite())) {
        return Err(ctx.err(
            field("receiver_point"),
            "the attachment points are too far apart to compute with",
        ));
    }
    let off_axis = span.cross(&axis).norm();
    if !at_most(off_axis, GEOMETRY_TOLERANCE * length) {
        return Err(ctx.err(
            field("axis"),
            format!(
                "the attachment points are not on the axis {}: the engine point is at {} and the receiver point at {} (world, unloaded), {:.6} m off the axis",
                fmt_axis(&axis),
                fmt_m(&top),
                fmt_m(&bottom),
                off_axis
            ),
        ));
    }
    if !at_most((span.norm() - length).abs(), GEOMETRY_TOLERANCE * length) {
        return Err(ctx.err(
            field("receiver_point"),
            format!(
                "the attachment points are {:.6} m apart but the mount is {:.6} m long",
                span.norm(),
                length
            ),
        ));
    }
    Ok(Placement {
        engine_point_m: engine_point,
        receiver_point_m: receiver_point,
        direction: Unit::new_normalize(span),
    })
}

/// A count for messages; `usize::MAX` (a saturated sum) reads as "more than" that.
fn fmt_count(n: usize) -> String {
    if n == usize::MAX {
        format!("more than {}", usize::MAX - 1)
    } else {
        n.to_string()
    }
}

/// A unit axis for messages: `[0, 0, 1]`, each component to 6 digits.
fn fmt_axis(axis: &Unit<Vector3<f64>>) -> String {
    let c: Vec<String> = axis
        .iter()
        .map(|x| {
            let s = format!("{x:.6}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" {
                "0".to_string()
            } else {
                s.to_string()
            }
        })
        .collect();
    format!("[{}]", c.join(", "))
}

/// Every node mass and spring stiffness of a chain is positive and finite. The mount's own
/// numbers are, but their products (density times volume, modulus times area over length)
/// can leave the range of `f64`.
fn check_chain(ctx: &Ctx, field: &str, chain: &LumpedChain) -> Result<()> {
    let good = |x: f64| x.is_finite() && x > 0.0;
    if let Some((j, m)) = chain
        .node_masses_kg()
        .iter()
        .enumerate()
        .find(|(_, m)| !good(**m))
    {
        return Err(ctx.err(
            field,
            format!("its lumped chain's node {j} has the mass {m:e} kg: the mount's densities and sizes are out of range"),
        ));
    }
    if let Some((j, k)) = chain
        .springs()
        .iter()
        .map(|s| s.stiffness_n_m)
        .enumerate()
        .find(|(_, k)| !good(*k))
    {
        return Err(ctx.err(
            field,
            format!("its lumped chain's spring {j} has the stiffness {k:e} N/m: the mount's moduli and sizes are out of range"),
        ));
    }
    Ok(())
}

/// The mass properties of a body, with the chain end nodes added, are finite (each input is,
/// but products of huge ones may not be).
fn check_body(ctx: &Ctx, field: &str, body: &Body) -> Result<()> {
    let finite = body.mass_kg.is_finite()
        && body.inertia_kg_m2.iter().all(|x| x.is_finite())
        && body.center_of_mass_m.iter().all(|x| x.is_finite());
    if finite {
        Ok(())
    } else {
        Err(ctx.err(
            field,
            "its mass properties (with the mount ends bolted to it) are not finite: its numbers are out of range",
        ))
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn body(ctx: &Ctx, field: &str, spec: &BodySpec) -> Result<Body> {
    let f = |s: &str| format!("{field}.{s}");
    let mass = ctx.positive(&f("mass_kg"), spec.mass_kg)?;
    let inertia = match &spec.inertia {
        InertiaSpec::UniformBox { size_m } => {
            for (i, s) in size_m.iter().enumerate() {
                ctx.positive(&format!("{}[{i}]", f("inertia.uniform_box.size_m")), *s)?;
            }
            let [a, b, c] = *size_m;
            let inertia = Matrix3::from_diagonal(&Vector3::new(
                mass * (b * b + c * c) / 12.0,
                mass * (a * a + c * c) / 12.0,
                mass * (a * a + b * b) / 12.0,
            ));
            if !inertia.iter().all(|x| x.is_finite()) {
                return Err(ctx.err(
                    f("inertia.uniform_box"),
                    "the inertia of this box is not finite: its mass and sizes are out of range",
                ));
            }
            inertia
        }
        InertiaSpec::Tensor { kg_m2 } => {
            let field = f("inertia.tensor.kg_m2");
            let m = Matrix3::from_fn(|i, j| kg_m2[i][j]);
            if m.iter().any(|x| !x.is_finite()) {
                return Err(ctx.err(&field, "every entry must be finite"));
            }
            let scale = m.abs().max();
            let asymmetry = m - m.transpose();
            if !at_most(asymmetry.abs().max(), 1e-9 * scale) {
                let (a, b) = asymmetry.abs().iamax_full();
                let (i, j) = (a.min(b), a.max(b));
                return Err(ctx.err(
                    &field,
                    format!(
                        "the tensor must be symmetric (kg_m2[{i}][{j}] = {} but kg_m2[{j}][{i}] = {})",
                        m[(i, j)],
                        m[(j, i)]
                    ),
                ));
            }
            // A bounded iteration: entries near the end of the f64 range could keep the
            // unbounded one from converging.
            let Some(eig) = SymmetricEigen::try_new(m, f64::EPSILON, 1000) else {
                return Err(ctx.err(
                    &field,
                    "its principal moments cannot be computed: the entries are out of range",
                ));
            };
            let mut p = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
            if !p.iter().all(|x| x.is_finite()) {
                return Err(ctx.err(
                    &field,
                    "its principal moments are not finite: the entries are out of range",
                ));
            }
            p.sort_by(f64::total_cmp);
            let moments = format!("{}, {} and {}", fmt_sig(p[0]), fmt_sig(p[1]), fmt_sig(p[2]));
            if p[0] <= 0.0 {
                return Err(ctx.err(
                    &field,
                    format!("principal moments must be positive (got {moments} kg m^2)"),
                ));
            }
            // Sorted, only the two smallest can fail to add up to the largest.
            if p[0] + p[1] < p[2] * (1.0 - 1e-12) {
                return Err(ctx.err(
                    &field,
                    format!(
                        "the principal moments {moments} kg m^2 break the triangle inequality ({} + {} < {}): no rigid body has them",
                        fmt_sig(p[0]), fmt_sig(p[1]), fmt_sig(p[2])
                    ),
                ));
            }
            m
        }
    };
    Ok(Body {
        mass_kg: mass,
        inertia_kg_m2: inertia,
        center_of_mass_m: ctx.finite3(&f("center_of_mass_m"), spec.center_of_mass_m)?,
        position_m: ctx.finite3(&f("position_m"), spec.position_m)?,
    })
}

fn rotor(ctx: &Ctx, i: usize, r: &crate::scene::RotorSpec) -> Result<Rotor> {
    let f = |s: &str| format!("rotors[{i}].{s}");
    let order = ctx.non_negative(&f("order"), r.order)?;
    if !r.phase_deg.is_finite() {
        return Err(ctx.err(f("phase_deg"), "must be finite"));
    }
    let unbalance = |needed: bool| -> Result<f64> {
        match (r.unbalance_kg_m, needed) {
            (Some(u), true) => ctx.non_negative(&f("unbalance_kg_m"), u),
            (None, true) => {
                Err(ctx.err(f("unbalance_kg_m"), format!("a {} rotor needs it", r.kind)))
            }
            (Some(_), false) => Err(ctx.err(
                f("unbalance_kg_m"),
                "a harmonic force has amplitude_n instead",
            )),
            (None, false) => Ok(0.0),
        }
    };
    let (kind, unbalance_kg_m) = match r.kind.as_str() {
        "rotating" => {
            if r.direction.is_some() {
                return Err(ctx.err(
                    f("direction"),
                    "a rotating rotor has an axis, not a direction",
                ));
            }
            let axis = ctx.unit(
                &f("axis"),
                r.axis
                    .ok_or_else(|| ctx.err(f("axis"), "a rotating rotor needs its axis"))?,
            )?;
            let (e1, e2) = in_plane_pair(&axis);
            (RotorKind::Rotating { axis, e1, e2 }, unbalance(true)?)
        }
        "reciprocating" | "harmonic" => {
            if r.axis.is_some() {
                return Err(ctx.err(
                    f("axis"),
                    format!("a {} force has a direction, not an axis", r.kind),
                ));
            }
            let direction = ctx.unit(
                &f("direction"),
                r.direction.ok_or_else(|| {
                    ctx.err(
                        f("direction"),
                        format!("a {} force needs its direction", r.kind),
                    )
                })?,
            )?;
            if r.kind == "reciprocating" {
                if r.amplitude_n.is_some() {
                    return Err(ctx.err(f("amplitude_n"), "only a harmonic force has an amplitude"));
                }
                (RotorKind::Reciprocating { direction }, unbalance(true)?)
            } else {
                let amplitude_n = ctx.non_negative(
                    &f("amplitude_n"),
                    r.amplitude_n.ok_or_else(|| {
                        ctx.err(f("amplitude_n"), "a harmonic force needs its amplitude")
                    })?,
                )?;
                unbalance(false)?;
                (
                    RotorKind::Harmonic {
                        direction,
                        amplitude_n,
                    },
                    0.0,
                )
            }
        }
        other => {
            return Err(ctx.err(
                f("type"),
                format!("unknown rotor type \"{other}\" (rotating, reciprocating or harmonic)"),
            ))
        }
    };
    Ok(Rotor {
        name: if r.name.is_empty() {
            format!("rotor{i}")
        } else {
            r.name.clone()
        },
        kind,
        unbalance_kg_m,
        order,
        phase_rad: r.phase_deg.to_radians(),
        point_m: ctx.finite3(&f("point_m"), r.point_m)?,
    })
}

fn speed_profile(ctx: &Ctx, spec: &SpeedSpec, theta0_deg: f64) -> Result<SpeedProfile> {
    if !theta0_deg.is_finite() {
        return Err(ctx.err("initial_crank_angle_deg", "must be finite"));
    }
    let knots: Vec<(f64, f64)> = match spec {
        SpeedSpec::ConstantRpm(rpm) => vec![(0.0, ctx.non_negative("speed.constant_rpm", *rpm)?)],
        SpeedSpec::RunUp {
            start_rpm,
            end_rpm,
            start_s,
            end_s,
        } => {
            let a = ctx.non_negative("speed.run_up.start_rpm", *start_rpm)?;
            let b = ctx.non_negative("speed.run_up.end_rpm", *end_rpm)?;
            let t0 = ctx.non_negative("speed.run_up.start_s", *start_s)?;
            let t1 = ctx.non_negative("speed.run_up.end_s", *end_s)?;
            if t1 <= t0 {
                return Err(ctx.err(
                    "speed.run_up.end_s",
                    format!("must be after start_s (got {t1} s, start_s {t0} s)"),
                ));
            }
            vec![(t0, a), (t1, b)]
        }
        SpeedSpec::Table(rows) => {
            if rows.is_empty() {
                return Err(ctx.err("speed.table", "needs at least one [time_s, rpm] row"));
            }
            let mut knots = Vec::with_capacity(rows.len());
            for (i, [t, rpm]) in rows.iter().enumerate() {
                let t = ctx.non_negative(&format!("speed.table[{i}][0]"), *t)?;
                let rpm = ctx.non_negative(&format!("speed.table[{i}][1]"), *rpm)?;
                if let Some(&(t_prev, _)) = knots.last() {
                    if t <= t_prev {
                        return Err(ctx.err(
                            format!("speed.table[{i}][0]"),
                            format!("times must increase (got {t} s after {t_prev} s)"),
                        ));
                    }
                }
                knots.push((t, rpm));
            }
            knots
        }
    };
    Ok(SpeedProfile::new(&knots, theta0_deg.to_radians()))
}

fn lumping(
    ctx: &Ctx,
    i: usize,
    spec: &LumpingSpec,
    mount: &crate::mount::Mount,
) -> Result<MountLumping> {
    let field = format!("mounts[{i}].lumping");
    match (spec.f_max_hz, &spec.cell) {
        (Some(f), None) => {
            if !spec.engine_end.is_empty() || !spec.receiver_end.is_empty() {
                return Err(ctx.err(&field, "give f_max_hz or explicit counts, not both"));
            }
            let f = ctx.positive(&format!("{field}.f_max_hz"), f)?;
            Ok(MountLumping::automatic(mount, &LumpingRule::for_f_max(f)))
        }
        (None, Some(cell)) => {
            for (group, list, segments) in [
                ("engine_end", &spec.engine_end, mount.engine_end()),
                ("cell", cell, mount.cell()),
                ("receiver_end", &spec.receiver_end, mount.receiver_end()),
            ] {
                if list.len() != segments.len() {
                    let whose = match group {
                        "cell" => "the cell",
                        "engine_end" => "the engine end",
                        _ => "the receiver end",
                    };
                    return Err(ctx.err(
                        format!("{field}.{group}"),
                        format!(
                            "{} {} for {whose}'s {} {}: give one per segment, an element count or \"rigid\"",
                            list.len(),
                            if list.len() == 1 { "entry" } else { "entries" },
                            segments.len(),
                            if segments.len() == 1 { "segment" } else { "segments" },
                        ),
                    ));
                }
            }
            let entries = |group: &str, list: &[LumpEntry]| -> Result<Vec<SegmentLumping>> {
                list.iter()
                    .enumerate()
                    .map(|(j, e)| match e {
                        LumpEntry::Count(0) => Err(ctx.err(
                            format!("{field}.{group}[{j}]"),
                            "an element count must be at least 1 (use \"rigid\" for a rigid mass)",
                        )),
                        LumpEntry::Count(n) => Ok(SegmentLumping::Elements(*n)),
                        LumpEntry::Word(w) if w == "rigid" => Ok(SegmentLumping::Rigid),
                        LumpEntry::Word(w) => Err(ctx.err(
                            format!("{field}.{group}[{j}]"),
                            format!("expected an element count or \"rigid\" (got \"{w}\")"),
                        )),
                    })
                    .collect()
            };
            let lumping = MountLumping {
                engine_end: entries("engine_end", &spec.engine_end)?,
                cell: entries("cell", cell)?,
                receiver_end: entries("receiver_end", &spec.receiver_end)?,
            };
            lumping
                .check(mount)
                .map_err(|e| ctx.err(format!("{field}.{}", e.field), e.reason))?;
            Ok(lumping)
        }
        (Some(_), Some(_)) => Err(ctx.err(&field, "give f_max_hz or explicit counts, not both")),
        (None, None) => Err(ctx.err(&field, "give f_max_hz or explicit counts (cell: [...])")),
    }
}

fn time_settings(ctx: &Ctx, scene: &SceneFile, max_excitation_hz: f64) -> Result<TimeSettings> {
    let t = &scene.time;
    let duration = ctx.positive("time.duration_s", t.duration_s)?;
    let dt = ctx.positive("time.dt_s", t.dt_s)?;
    let chain_max = ctx.positive("time.chain_substep_max_s", t.chain_substep_max_s)?;
    let rate = ctx.positive("time.record_rate_hz", t.record_rate_hz)?;
    let from = ctx.non_negative("time.metrics_from_s", t.metrics_from_s)?;
    if from >= duration {
        return Err(ctx.err(
            "time.metrics_from_s",
            format!("the metric window starts at {from} s, at or after the end of the run (time.duration_s = {duration} s): it must start before the end"),
        ));
    }
    excitation_within_step(ctx, scene, dt)?;
    if rate < 2.5 * max_excitation_hz {
        return Err(ctx.err(
            "time.record_rate_hz",
            {
                let lowest = 2.5 * max_excitation_hz;
                // The lowest rate that is also 1/dt_s over a whole number.
                let n = (1.0 / (lowest * dt)).floor();
                let usable = if n >= 1.0 {
                    format!(
                        "; the lowest usable with dt_s = {dt} s is {} Hz (1/dt_s / {n})",
                        fmt_sig(1.0 / (n * dt))
                    )
                } else {
                    format!("; even 1/dt_s = {} Hz is below it: lower dt_s", fmt_sig(1.0 / dt))
                };
                format!(
                    "{rate} Hz is below {} Hz, 2.5 times the highest excitation frequency ({} Hz){usable}",
                    fmt_sig(lowest),
                    fmt_sig(max_excitation_hz)
                )
            },
        ));
    }
    let steps_per_sample = 1.0 / (rate * dt);
    if steps_per_sample < 1.0 - 1e-6 {
        return Err(ctx.err(
            "time.record_rate_hz",
            format!(
                "{rate} Hz is above the step rate 1/dt_s = {} Hz (dt_s = {dt} s): the recording rate is 1/dt_s divided by a whole number",
                fmt_sig(1.0 / dt)
            ),
        ));
    }
    let every = steps_per_sample.round().max(1.0);
    if !at_most(((1.0 / (every * dt)) - rate).abs(), 1e-6 * rate) {
        let below = steps_per_sample.ceil();
        let above = steps_per_sample.floor().max(1.0);
        return Err(ctx.err(
            "time.record_rate_hz",
            format!(
                "{rate} Hz is not 1/dt_s = {} Hz divided by a whole number (dt_s = {dt} s): the nearest are {} Hz (/ {below}) and {} Hz (/ {above})",
                fmt_sig(1.0 / dt),
                fmt_sig(1.0 / (below * dt)),
                fmt_sig(1.0 / (above * dt))
            ),
        ));
    }
    let test_window_s = match (t.test_duration_s, t.test_metrics_from_s) {
        (None, None) => None,
        (Some(d), f) => {
            let d = ctx.positive("time.test_duration_s", d)?;
            let f = ctx.non_negative("time.test_metrics_from_s", f.unwrap_or(from.min(0.5 * d)))?;
            if f >= d {
                return Err(ctx.err(
                    "time.test_metrics_from_s",
                    format!("the test's metric window starts at {f} s, at or after the end of the test run (time.test_duration_s = {d} s): it must start before the end"),
                ));
            }
            Some((d, f))
        }
        (None, Some(_)) => return Err(ctx.err("time.test_metrics_from_s", "needs test_duration_s")),
    };
    let event_window_s = match t.event_window_s {
        None => None,
        Some([a, b]) => {
            let a = ctx.non_negative("time.event_window_s[0]", a)?;
            let b = ctx.positive("time.event_window_s[1]", b)?;
            if b <= a {
                return Err(ctx.err(
                    "time.event_window_s",
                    format!("the event window must end after it starts (got {a} s to {b} s)"),
                ));
            }
            if b > duration * (1.0 + 1e-12) {
                return Err(ctx.err(
                    "time.event_window_s[1]",
                    format!("the event window ends at {b} s, after the end of the run (time.duration_s = {duration} s)"),
                ));
            }
            Some((a, b))
        }
    };
    let substeps = (dt / chain_max).ceil().max(1.0);
    if !at_most(substeps, MAX_CHAIN_SUBSTEPS as f64) {
        return Err(ctx.err(
            "time.chain_substep_max_s",
            format!(
                "{} s would need {substeps} chain sub-steps per body step (dt_s = {dt} s); at most {MAX_CHAIN_SUBSTEPS} are supported",
                fmt_sig(chain_max)
            ),
        ));
    }
    Ok(TimeSettings {
        duration_s: duration,
        dt_s: dt,
        chain_substeps: substeps as usize,
        record_rate_hz: 1.0 / (every * dt),
        record_every: every as usize,
        metrics_from_s: from,
        test_window_s,
        event_window_s,
    })
}

/// The excitation limit of the body step: the rotors' and torques' forces are held over a
/// body step of `dt_s`, and symplectic Euler follows a motion of angular frequency `w` only
/// for `w dt_s < 2` (its stable step, docs/physics.md section 4), so no order may drive
/// above `1 / (pi dt_s)` Hz at any speed of the profile. A transient that starts (or
/// passes) above it is refused with the speed, the order and the largest step that would
/// carry it; the error names the speed row where the profile is fastest.
fn excitation_within_step(ctx: &Ctx, scene: &SceneFile, dt: f64) -> Result<()> {
    let max_order = scene
        .rotors
        .iter()
        .map(|r| r.order)
        .chain(
            scene
                .torques
                .iter()
                .flat_map(|t| t.orders.iter().map(|o| o.order)),
        )
        .filter(|o| o.is_finite())
        .fold(0.0, f64::max);
    let (field, rpm) = match &scene.speed {
        SpeedSpec::ConstantRpm(rpm) => ("speed.constant_rpm".to_string(), *rpm),
        SpeedSpec::RunUp {
            start_rpm, end_rpm, ..
        } => {
            if start_rpm >= end_rpm {
                ("speed.run_up.start_rpm".to_string(), *start_rpm)
            } else {
                ("speed.run_up.end_rpm".to_string(), *end_rpm)
            }
        }
        SpeedSpec::Table(rows) => match rows
            .iter()
            .enumerate()
            .max_by(|a, b| a.1[1].total_cmp(&b.1[1]))
        {
            Some((i, row)) => (format!("speed.table[{i}][1]"), row[1]),
            None => return Ok(()),
        },
    };
    let limit_hz = 1.0 / (std::f64::consts::PI * dt);
    let drive_hz = max_order * rpm / 60.0;
    if drive_hz > limit_hz {
        let largest = crate::round_down(1.0 / (std::f64::consts::PI * drive_hz), 5);
        return Err(ctx.err(
            field,
            format!(
                "{} rpm drives order {} at {} Hz, above the excitation limit of the body step, 1/(pi dt_s) = {} Hz (dt_s = {dt} s; a step follows a motion of angular frequency w only for w dt_s < 2): lower the speed, or dt_s to at most {largest:.4e} s",
                fmt_sig(rpm),
                fmt_sig(max_order),
                fmt_sig(drive_hz),
                fmt_sig(limit_hz)
            ),
        ));
    }
    Ok(())
}
