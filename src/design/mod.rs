//! Design studies: which cells put a stop band over the engine's orders, or otherwise
//! transmit least, under static-deflection, strain and packaging limits.
//!
//! A design spec ([`spec`]) names the scene, the variables (the number of cells, each
//! segment's material from a list, its diameter and its length, one length optionally solved
//! so that the static stiffness is held exactly), the constraints and the objective. Each
//! candidate ([`candidate`]) replaces every mount of the scene, lumped automatically; the
//! engine moves along the mounts' axis so that the attachments stay on the new length.
//!
//! # Objective
//!
//! The transmitted acceleration RMS over an rpm range, every order counted (or a chosen
//! set), is `sqrt(integral of rms(rpm)^2 d rpm / range)`, with `rms(rpm)` from the linear
//! model's steady solve: what a linear run-up over the range shows once its transients have
//! passed. The integrand has a narrow peak wherever an order crosses a lightly damped mode,
//! so a coarse rpm grid can score a design well that sits between two samples on a
//! resonance. The grid ([`objective::adaptive_rpm_grid`]) therefore adds, around each
//! crossing `rpm_r = 60 f / n` of each mode `(f, zeta)` and order `n`, points at a quarter
//! (by default) of the half-power half-width `zeta rpm_r` over `+- 4` half-widths; the
//! winner is confirmed on a fine uniform grid with the same resonance points added, so that a
//! crossing narrower than its step is still resolved. The alternative
//! objective is the fraction of a frequency band covered by the undamped cell's stop bands.
//!
//! # Search
//!
//! [`search`]: a Latin-hypercube start over the whole space (cells and materials are
//! stratified like the continuous variables), evaluated in parallel with rayon; then
//! Nelder-Mead (argmin) from the best feasible start of each distinct cell count and
//! material choice, over their diameters and lengths, minimising `ln(objective) + 50 x
//! (relative constraint excess)`. The start stage splits into shards (`--shard I/N`,
//! round-robin over the start index) whose outputs [`search::merge`] combines into exactly
//! what one unsharded run evaluates.
//!
//! # The study
//!
//! [`Study::conclude`] takes the evaluated starts to the verdict (refinement, ranking,
//! confirmation, explanation), and [`Study::scene`] writes the spec's scene around the
//! winner. The steps both kinds of study share (a shard's starts, the merged starts read
//! back and checked, the written scene's steps and reload) are [`workflow`]'s, through the
//! [`StudyProblem`] each problem implements; [`report`] renders either study as text.

pub mod candidate;
pub mod explain;
pub mod objective;
pub mod placement;
pub mod report;
pub mod search;
pub mod spec;
pub mod study;
pub mod workflow;

pub use candidate::{first_surge_hz, Design, Properties, Violation};
pub use objective::{adaptive_rpm_grid, stop_band_coverage, uniform_rpm_grid, RpmCurve};
pub use search::{
    evaluate_baselines, evaluate_starts, latin_hypercube, merge, rank, refine, refinement_starts,
    Candidates, Evaluation, MergeError, Shard, ShardError,
};
pub use spec::{read_design_spec, DesignProblem, DesignSpecFile, Objective};
pub use study::{Scored, Study};
pub use workflow::{
    check_written_scene, evaluate_shard, path_from_scene, read_whole_study, StudyProblem,
};
