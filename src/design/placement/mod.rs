//! Placement studies: where the mounts sit, how their axes lean and how stiff they are, so
//! that the roll mode turns the engine about its torque roll axis and nothing else, and the
//! engine's rigid-body modes keep to their frequency targets (docs/physics.md, section 9).
//!
//! A design spec with a `placement` block ([`spec`]) places the scene's mounts instead of
//! designing their cells. Groups of mounts share their variables (a single mount, a
//! symmetric pair, all four): the engine attachment's offset (outward in x and y, so that a
//! symmetric layout stays symmetric), the axis's tilts about world x and y (the engine end
//! towards the centre of mass for a positive tilt) and a rate scale. Each candidate
//! ([`layout`]) is the scene with its mounts so placed, linearised about its rest state as
//! `modes` does; its six engine modes are named by the engine coordinate of their kinetic
//! energy (the permutation of largest summed share), and its roll mode is the mode of
//! largest pure-TRA-roll share, as `modes` reports it.
//!
//! The targets (a least TRA share of the roll mode, frequency bands per mode, excitations
//! to keep clear of) and the static constraints are met or missed with a relative excess;
//! the objective is the roll mode's impurity `1 - s`, or one mode's `|ln(f / target)|`. The
//! search ([`study`]) is the cell design's: a Latin-hypercube start over the variables,
//! shardable (the shared [`super::workflow`]), then Nelder-Mead (argmin) from the best feasible starts on
//! `ln(objective) + 50 x (relative excess)`.

pub mod layout;
pub mod spec;
pub mod study;

pub use layout::{
    lateral_elastic_centre_m, scene_with_placement, MountPlacement, NamedMode, PlacementEvaluation,
    PlacementProperties, RollMode,
};
pub use spec::{is_placement_spec, read_placement_spec, PlacementProblem, PlacementSpecFile};
pub use study::PlacementStudy;
