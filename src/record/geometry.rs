//! What the recorders draw: the scene's bodies, mounts and rotors as geometry, and the
//! scales that make micrometre motions and kilonewton forces visible.
//!
//! # Bodies
//!
//! A body is drawn as a box about its centre of mass. Its half sizes come from its inertia
//! tensor as the uniform box of the same mass and principal moments would have them:
//! with `I_x = m (b^2 + c^2) / 12` and its cyclic versions, `a^2 = 6 (I_y + I_z - I_x) / m`
//! and so on (the diagonal of the body-frame tensor; a scene that declares
//! `uniform_box` gets its own box back, up to the mass of the chain end nodes bolted on).
//! Its attachment points are the mounts' points in the body frame.
//!
//! # Mounts
//!
//! A mount is a line from its engine attachment point to its receiver attachment point,
//! both moving with their bodies. Its chain nodes sit along that line at their rest
//! positions (a rigid segment's node at the segment's middle, an element's node at its end),
//! each coloured by the material of its segment, and move along the mount's axis by their
//! displacement from rest.
//!
//! # Scales
//!
//! - **Display gain.** Displacements are multiplied by a gain in the 3D views only (the time
//!   series are never scaled). The default, [`SceneGeometry::suggested_display_gain_for`],
//!   makes the engine's peak displacement, estimated from the steady solve over the scene's
//!   speed range, about 5 % of the engine box's largest edge, rounded down to 1, 2 or 5
//!   times a power of ten.
//! - **Force arrows** are drawn at `N` newtons per metre of arrow, chosen so that the largest
//!   rotor force over the speed range is an arrow of about half the engine's largest edge,
//!   rounded up to 1, 2 or 5 times a power of ten.

use nalgebra::Vector3;
use serde::Serialize;

use crate::model::{Body, Model, Receiver};
use crate::mount::SegmentLumping;

/// A rigid body as drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyGeometry {
    /// `engine` or `receiver`.
    pub name: String,
    /// Half sizes of the box along the body frame's x, y, z, m.
    pub half_sizes_m: [f64; 3],
    /// Centre of mass (the box's centre) in the body frame, m.
    pub center_of_mass_m: [f64; 3],
    /// World position of the body frame's origin in the reference state, m.
    pub origin_m: [f64; 3],
    /// The mount attachment points in the body frame, m, with the mount's name.
    pub points_m: Vec<(String, [f64; 3])>,
}

/// A mount as drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountGeometry {
    /// The mount's name.
    pub name: String,
    /// The engine attachment point in the engine frame, m.
    pub engine_point_m: [f64; 3],
    /// The receiver attachment point in the receiver frame (the world, for a fixed
    /// receiver), m.
    pub receiver_point_m: [f64; 3],
    /// Unit vector of the mount's axis, from the engine side to the receiver side, world.
    pub direction: [f64; 3],
    /// Each chain node's rest position as a fraction of the mount's length from the engine
    /// side (0 to 1).
    pub node_fractions: Vec<f64>,
    /// The material of each node's segment.
    pub node_materials: Vec<String>,
    /// The mount's length, m.
    pub length_m: f64,
}

/// A rotor as drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RotorGeometry {
    /// The rotor's name.
    pub name: String,
    /// Its point of action in the engine frame, m.
    pub point_m: [f64; 3],
}

/// Everything the recorders draw of a scene, and the scales they draw it at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneGeometry {
    /// The engine block.
    pub engine: BodyGeometry,
    /// The receiver, unless it is fixed.
    pub receiver: Option<BodyGeometry>,
    /// The mounts, in the scene's order.
    pub mounts: Vec<MountGeometry>,
    /// The rotors, in the scene's order.
    pub rotors: Vec<RotorGeometry>,
    /// Display gain of displacements in the 3D views.
    pub display_gain: f64,
    /// Force arrows' scale, N per m of arrow.
    pub force_n_per_m: f64,
}

fn array(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The half sizes of the uniform box with `body`'s mass and the diagonal of its inertia.
fn box_half_sizes(body: &Body) -> [f64; 3] {
    let i = &body.inertia_kg_m2;
    let (ix, iy, iz) = (i[(0, 0)], i[(1, 1)], i[(2, 2)]);
    let m = body.mass_kg.max(f64::MIN_POSITIVE);
    // A tensor that no box has (a thin rod, say) gives a negative square: draw it thin.
    let edge = |a: f64, b: f64, c: f64| (6.0 * (b + c - a) / m).max(0.0).sqrt();
    let sizes = [edge(ix, iy, iz), edge(iy, iz, ix), edge(iz, ix, iy)];
    let largest = sizes.iter().copied().fold(0.0, f64::max);
    sizes.map(|s| 0.5 * s.max(0.02 * largest))
}

/// 1, 2 or 5 times a power of ten, at or below `x > 0`.
pub fn round_down_125(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    p * if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    }
}

/// 1, 2 or 5 times a power of ten, at or above `x > 0`.
pub fn round_up_125(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    let m = x / p;
    p * if m <= 1.0 + 1e-12 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    }
}

impl SceneGeometry {
    /// The geometry of `model`, with a display gain and a force scale for it
    /// ([`SceneGeometry::suggested_display_gain_for`], [`SceneGeometry::force_scale_for`]).
    pub fn of(model: &Model) -> Self {
        let engine = BodyGeometry {
            name: "engine".into(),
            half_sizes_m: box_half_sizes(&model.engine),
            center_of_mass_m: array(&model.engine.center_of_mass_m),
            origin_m: array(&model.engine.position_m),
            points_m: model
                .mounts
                .iter()
                .map(|m| (m.name.clone(), array(&m.engine_point_m)))
                .collect(),
        };
        let receiver = match &model.receiver {
            Receiver::Fixed => None,
            Receiver::Body { body, .. } => Some(BodyGeometry {
                name: "receiver".into(),
                half_sizes_m: box_half_sizes(body),
                center_of_mass_m: array(&body.center_of_mass_m),
                origin_m: array(&body.position_m),
                points_m: model
                    .mounts
                    .iter()
                    .map(|m| (m.name.clone(), array(&m.receiver_point_m)))
                    .collect(),
            }),
        };
        let mounts = model
            .mounts
            .iter()
            .map(|m| {
                let (fractions, materials) = node_layout(m);
                MountGeometry {
                    name: m.name.clone(),
                    engine_point_m: array(&m.engine_point_m),
                    receiver_point_m: array(&m.receiver_point_m),
                    direction: array(&m.direction),
                    node_fractions: fractions,
                    node_materials: materials,
                    length_m: m.mount.length_m(),
                }
            })
            .collect();
        let rotors = model
            .rotors
            .iter()
            .map(|r| RotorGeometry {
                name: r.name.clone(),
                point_m: array(&r.point_m),
            })
            .collect();
        SceneGeometry {
            display_gain: Self::suggested_display_gain_for(model, &engine),
            force_n_per_m: Self::force_scale_for(model, &engine),
            engine,
            receiver,
            mounts,
            rotors,
        }
    }

    /// The engine box's largest edge, m.
    pub fn engine_size_m(&self) -> f64 {
        largest_edge(&self.engine)
    }

    /// The display gain that makes the engine's peak displacement about 5 % of its largest
    /// edge (module documentation); 1 if the engine does not move.
    pub fn suggested_display_gain_for(model: &Model, engine: &BodyGeometry) -> f64 {
        let peak = peak_engine_displacement_m(model);
        if !(peak.is_finite() && peak > 0.0) {
            return 1.0;
        }
        round_down_125(0.05 * largest_edge(engine) / peak).max(1.0)
    }

    /// N per m of arrow such that the largest rotor force is about half the engine's
    /// largest edge long (module documentation); 1 if there is no force.
    pub fn force_scale_for(model: &Model, engine: &BodyGeometry) -> f64 {
        let peak = speeds_rpm(model)
            .into_iter()
            .flat_map(|rpm| {
                let omega = rpm * std::f64::consts::TAU / 60.0;
                model
                    .rotors
                    .iter()
                    .map(move |r| r.force_phasor(omega, 0.0).map(|c| c.norm()).norm())
            })
            .fold(0.0, f64::max);
        if !(peak.is_finite() && peak > 0.0) {
            return 1.0;
        }
        round_up_125(peak / (0.5 * largest_edge(engine)))
    }
}

fn largest_edge(body: &BodyGeometry) -> f64 {
    2.0 * body.half_sizes_m.iter().copied().fold(0.0, f64::max)
}

/// Speeds of the scene's profile at 41 instants over its duration, rpm.
fn speeds_rpm(model: &Model) -> Vec<f64> {
    let d = model.time.duration_s;
    (0..=40)
        .map(|i| model.speed.state(d * i as f64 / 40.0).1 * 60.0 / std::f64::consts::TAU)
        .collect()
}

/// The engine centre of mass's largest displacement over the scene's speeds, from the
/// steady solve: the sum over orders of `|a_n| / omega_n^2` (an upper bound of the peak).
fn peak_engine_displacement_m(model: &Model) -> f64 {
    let linear = crate::linear::LinearModel::assemble(model);
    speeds_rpm(model)
        .into_iter()
        .filter(|rpm| *rpm > 0.0)
        .map(|rpm| {
            linear
                .steady(model, rpm)
                .orders
                .iter()
                .map(|o| {
                    let w = std::f64::consts::TAU * o.frequency_hz;
                    o.engine_acceleration_m_s2.map(|c| c.norm()).norm() / (w * w)
                })
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// Each chain node's rest position along the mount (fraction of its length) and material.
fn node_layout(m: &crate::model::MountModel) -> (Vec<f64>, Vec<String>) {
    let nodes = m.chain.node_masses_kg().len();
    let mount = &m.mount;
    let mut lumps: Vec<SegmentLumping> = m.lumping.engine_end.clone();
    for _ in 0..mount.cells() {
        lumps.extend(m.lumping.cell.iter().copied());
    }
    lumps.extend(m.lumping.receiver_end.iter().copied());
    let segments: Vec<_> = mount.segments().collect();
    let length = mount.length_m();
    let mut positions = vec![0.0];
    let mut materials = vec![String::new()];
    let mut has_rigid = vec![false];
    let mut at = 0.0;
    for (segment, lump) in segments.iter().zip(&lumps) {
        let name = segment.material.name.clone();
        match lump {
            SegmentLumping::Rigid => {
                let last = positions.len() - 1;
                positions[last] = at + 0.5 * segment.length_m;
                materials[last] = name;
                has_rigid[last] = true;
                at += segment.length_m;
            }
            SegmentLumping::Elements(n) => {
                let last = materials.len() - 1;
                if !has_rigid[last] {
                    materials[last] = name.clone();
                }
                let h = segment.length_m / *n as f64;
                for _ in 0..*n {
                    at += h;
                    positions.push(at);
                    materials.push(name.clone());
                    has_rigid.push(false);
                }
            }
        }
    }
    if positions.len() != nodes || segments.len() != lumps.len() || length <= 0.0 {
        // Not the chain this layout expects: spread the nodes evenly.
        let n = nodes.max(2);
        return (
            (0..nodes).map(|i| i as f64 / (n - 1) as f64).collect(),
            vec![String::new(); nodes],
        );
    }
    (positions.iter().map(|p| p / length).collect(), materials)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_to_one_two_five() {
        assert_eq!(round_down_125(0.0374), 0.02);
        assert_eq!(round_down_125(730.0), 500.0);
        assert_eq!(round_down_125(1.0), 1.0);
        assert_eq!(round_up_125(0.0374), 0.05);
        assert_eq!(round_up_125(730.0), 1000.0);
        assert_eq!(round_up_125(200.0), 200.0);
    }
}
