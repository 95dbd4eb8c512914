//! Entry points for fuzzing and for replaying the fuzz corpus in ordinary tests (built with
//! the `fuzzing` feature only).
//!
//! This module sits above [`crate::cli`]: besides the files, it feeds arbitrary text to the
//! command line's own parsers of free-text flags.
//!
//! Each entry point takes arbitrary bytes, returns nothing and must never panic: text that
//! is not UTF-8, not JSON or not a valid mount or scene is simply rejected by the library's
//! own checks, and whatever passes them is run through the physics that follows. The fuzz
//! targets in `tests/fuzz/` call these, and `tests/fuzz_replay.rs` replays the committed
//! corpus through them on every test run.
//!
//! Inputs that pass the checks but would make one evaluation slow (many cells, chains of
//! thousands of nodes, band searches over millions of grid points) are skipped here before
//! the expensive call, so that one input takes well under 10 ms and the fuzzer explores
//! instead of waiting. The bounds are the `MAX_*` constants below; they only limit what is
//! fuzzed, not what the library accepts.

use std::hint::black_box;
use std::path::{Component, Path};
use std::str::FromStr;

use crate::cli::{DampingArg, EndArg, RerunTarget};
use crate::linear::LinearModel;
use crate::model::Model;
use crate::mount::{LumpedChain, LumpingRule, Mount, MountLumping, SegmentLumping};
use crate::scene::{parse_json, LumpEntry, MountFile, MountPlacementSpec, SceneFile};
use crate::tmm::{
    band_structure_into, omega_rad_s, propagation_constant, stop_bands, transmissibility, Damping,
    EndCondition, PeriodicCell, TransmissibilityKind,
};

/// Most cells in a mount that is analysed (more are skipped). Default 50.
pub const MAX_CELLS: usize = 50;

/// Most segments of a mount with its cells expanded. Default 1000.
pub const MAX_SEGMENTS: usize = 1000;

/// Most nodes in the chain of a fuzzed mount file. Default 400: a fuzzing budget (a chain
/// this size takes about a millisecond to build and probe), far below the
/// 4000 chain nodes a scene may hold (the model's `MAX_CHAIN_NODES`).
pub const MAX_FUZZED_CHAIN_NODES: usize = 400;

/// Most chain nodes over all mounts of a scene. Default 200 (the repository's scenes have
/// at most 164): the static equilibrium factors a dense matrix of that order.
pub const MAX_SCENE_CHAIN_NODES: usize = 200;

/// Most nodes in the chain of one mount of a scene. Default 100: the stable step of each
/// chain comes from a dense eigenproblem of its interior nodes (about 80 ms at 400 nodes).
pub const MAX_MOUNT_CHAIN_NODES: usize = 100;

/// Most nodes in a lumped cell whose stop bands are searched. Default 100.
pub const MAX_CELL_NODES_FOR_BANDS: usize = 100;

/// The lumping frequency of a fuzzed mount file, Hz.
const LUMPING_F_MAX_HZ: f64 = 2000.0;

/// Lower end of the stop band search, Hz.
const BANDS_F_MIN_HZ: f64 = 10.0;

/// Upper end of the stop band search, Hz, unless the cell is so slow that the grid would be
/// finer than [`BANDS_GRID_STEPS`] points.
const BANDS_F_MAX_HZ: f64 = 2000.0;

/// The bracketing grid of [`stop_bands`] has `128 f travel_time` steps over a width `f`,
/// and never fewer than 256. The search range is narrowed so that it stays at 256.
const BANDS_GRID_STEPS: f64 = 256.0;

/// The frequencies at which transfer matrices are evaluated, Hz.
const PROBE_FREQUENCIES_HZ: [f64; 6] = [0.0, 1.0, 50.0, 457.0, 1000.0, 2000.0];

/// The reference frequency of the viscous damping model used in the probes, Hz.
const VISCOUS_REFERENCE_HZ: f64 = 500.0;

/// Parses `bytes` as a mount file, converts it into a mount and, if it is one, lumps it for
/// 2000 Hz, evaluates transfer matrices, transmissibilities and propagation constants at a
/// few frequencies and searches the stop bands of its continuum and lumped cells over a
/// narrow range. Never panics.
pub fn mount_file(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let file = match parse_json::<MountFile>(Path::new("fuzz.json"), text) {
        Ok(file) => file,
        Err(e) => {
            black_box(e.to_string());
            return;
        }
    };
    let mount = match file.to_mount("fuzz") {
        Ok(mount) => mount,
        Err(e) => {
            black_box(e.to_string());
            return;
        }
    };
    if !small_enough(&mount) {
        return;
    }
    let lumping = MountLumping::automatic(&mount, &LumpingRule::for_f_max(LUMPING_F_MAX_HZ));
    if lumping.chain_nodes(&mount) > MAX_FUZZED_CHAIN_NODES {
        return;
    }
    black_box((
        mount.length_m(),
        mount.mass_kg(),
        mount.static_stiffness_n_m(),
    ));

    let dampings = [
        Damping::None,
        Damping::Hysteretic,
        Damping::Viscous {
            reference_omega_rad_s: omega_rad_s(VISCOUS_REFERENCE_HZ),
        },
    ];
    let ends = [EndCondition::Free, EndCondition::Mass { mass_kg: 30.0 }];
    let kinds = [
        TransmissibilityKind::Acceleration,
        TransmissibilityKind::Force,
    ];
    let chain = LumpedChain::of_mount(&mount, &lumping);
    let cell_chain = LumpedChain::of_cell(&mount, &lumping);
    for &frequency_hz in &PROBE_FREQUENCIES_HZ {
        let omega = omega_rad_s(frequency_hz);
        for &damping in &dampings {
            let mut matrices = vec![
                mount.transfer_matrix(omega, damping),
                mount.continuum_cell(damping).transfer_matrix(omega),
            ];
            if let Ok(chain) = &chain {
                matrices.push(chain.transfer_matrix(omega, damping));
            }
            if let Ok(cell) = &cell_chain {
                matrices.push(cell.transfer_matrix(omega, damping));
            }
            for t in &matrices {
                black_box(propagation_constant(t));
                for &kind in &kinds {
                    for &end in &ends {
                        black_box(transmissibility(t, kind, end, omega));
                    }
                }
            }
        }
    }

    let continuum = mount.continuum_cell(Damping::Hysteretic);
    let mut constants = Vec::new();
    band_structure_into(&continuum, &PROBE_FREQUENCIES_HZ, &mut constants);
    black_box(&constants);
    bands_over_narrow_range(&continuum);
    match (&chain, &cell_chain) {
        (Ok(chain), Ok(cell)) => {
            black_box((
                chain.mass_kg(),
                chain.static_stiffness_n_m(),
                chain.dashpots_n_s_m(omega_rad_s(VISCOUS_REFERENCE_HZ)),
            ));
            let lumped = cell.as_cell(Damping::Hysteretic);
            band_structure_into(&lumped, &PROBE_FREQUENCIES_HZ, &mut constants);
            black_box(&constants);
            if cell.node_masses_kg().len() <= MAX_CELL_NODES_FOR_BANDS {
                bands_over_narrow_range(&lumped);
            }
        }
        (Err(e), _) | (_, Err(e)) => {
            black_box(e.to_string());
        }
    }
}

/// Parses `bytes` as a scene file, converts it into the checked model (mount files resolved
/// relative to `scenes/`, so run it from the repository root) and, if that succeeds and the
/// chains are small, assembles the linear model and computes the static equilibrium and the
/// stable time steps. Never panics.
///
/// Before the conversion, which builds every mount's chain, the mounts are screened: a scene
/// with a mount of more than [`MAX_CELLS`] cells or [`MAX_MOUNT_CHAIN_NODES`] chain nodes,
/// more than [`MAX_SCENE_CHAIN_NODES`] chain nodes in all, or a mount file outside
/// `scenes/`, is skipped.
pub fn scene_file(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let scene_path = Path::new("scenes/fuzz.json");
    let file = match parse_json::<SceneFile>(scene_path, text) {
        Ok(file) => file,
        Err(e) => {
            black_box(e.to_string());
            return;
        }
    };
    let mut nodes = 0usize;
    for spec in &file.mounts {
        match screen_mount(spec, scene_path) {
            Screen::Nodes(n) if n <= MAX_MOUNT_CHAIN_NODES => nodes = nodes.saturating_add(n),
            Screen::Nodes(_) => return,
            // The conversion rejects this mount before it builds its chain, and every mount
            // before it has been screened.
            Screen::Rejected => break,
            Screen::Skip => return,
        }
        if nodes > MAX_SCENE_CHAIN_NODES {
            return;
        }
    }
    let model = match Model::from_scene(&file, scene_path) {
        Ok(model) => model,
        Err(e) => {
            black_box(e.to_string());
            return;
        }
    };
    black_box((model.max_excitation_hz(), model.orders()));
    let linear = LinearModel::assemble(&model);
    match linear.static_equilibrium() {
        Ok(q) => {
            black_box(q);
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
    let _ = black_box(linear.stable_steps().map_err(|e| e.to_string()));
}

/// Feeds `bytes`, as text, to every free-text argument parser of the command line:
/// `--rpm-range`, `--damping`, `--end`, `--rerun` and `--shard`. Never panics.
pub fn cli_free_text(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    match text.parse::<crate::study::RpmRange>() {
        Ok(range) => {
            black_box(range.speeds_rpm());
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
    match DampingArg::from_str(text) {
        Ok(damping) => {
            black_box(damping.describe());
        }
        Err(e) => {
            black_box(e);
        }
    }
    match EndArg::from_str(text) {
        Ok(end) => {
            black_box(end.0.mass_kg());
        }
        Err(e) => {
            black_box(e);
        }
    }
    match RerunTarget::parse(text) {
        Ok(target) => {
            black_box(target);
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
    match crate::design::Shard::parse(text) {
        Ok(shard) => {
            black_box((0..4).filter(|&i| shard.owns(i)).count());
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
}

/// Whether a mount is small enough to analyse: at most [`MAX_CELLS`] cells and
/// [`MAX_SEGMENTS`] segments with the cells expanded.
fn small_enough(mount: &Mount) -> bool {
    mount.cells() <= MAX_CELLS && mount.segment_count() <= MAX_SEGMENTS
}

/// The stop bands of `cell` from [`BANDS_F_MIN_HZ`] up to [`BANDS_F_MAX_HZ`], or less if the
/// cell's travel time would make the bracketing grid finer than [`BANDS_GRID_STEPS`].
fn bands_over_narrow_range(cell: &impl PeriodicCell) {
    let travel_time_s = cell.travel_time_s();
    // 128 steps per unit of `width * travel_time` (a phase step of pi / 64).
    let width_hz = BANDS_GRID_STEPS / (128.0 * travel_time_s);
    let f_max_hz = if width_hz.is_finite() && width_hz > 0.0 {
        BANDS_F_MAX_HZ.min(BANDS_F_MIN_HZ + width_hz)
    } else {
        BANDS_F_MAX_HZ
    };
    if f_max_hz > BANDS_F_MIN_HZ {
        black_box(stop_bands(cell, BANDS_F_MIN_HZ, f_max_hz));
    }
}

/// What screening one mount of a scene found.
enum Screen {
    /// The mount's chain will have this many nodes.
    Nodes(usize),
    /// The conversion will reject this mount before building its chain.
    Rejected,
    /// Too large, or a mount file outside `scenes/`: do not convert the scene.
    Skip,
}

/// Screens one mount of a scene the way [`Model::from_scene`] reads and lumps it.
fn screen_mount(spec: &MountPlacementSpec, scene_path: &Path) -> Screen {
    let file = match (&spec.mount_file, &spec.mount) {
        (Some(name), None) => {
            let relative = Path::new(name);
            // Only files inside scenes/: no absolute paths, no `..`, so that a fuzzed name
            // never reads a device or a large file elsewhere.
            if !relative
                .components()
                .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
            {
                return Screen::Skip;
            }
            let path = scene_path.parent().unwrap_or(Path::new(".")).join(relative);
            match crate::scene::read_json::<MountFile>(&path) {
                Ok(file) => file,
                Err(_) => return Screen::Rejected,
            }
        }
        (None, Some(inline)) => inline.clone(),
        _ => return Screen::Rejected,
    };
    let Ok(mount) = file.to_mount(&spec.name) else {
        return Screen::Rejected;
    };
    if !small_enough(&mount) {
        return Screen::Skip;
    }
    let lumping = match (spec.lumping.f_max_hz, &spec.lumping.cell) {
        (Some(f_max_hz), None) => {
            if !(f_max_hz.is_finite() && f_max_hz > 0.0) {
                return Screen::Rejected;
            }
            MountLumping::automatic(&mount, &LumpingRule::for_f_max(f_max_hz))
        }
        (None, Some(cell)) => {
            let entries = |list: &[LumpEntry]| -> Option<Vec<SegmentLumping>> {
                list.iter()
                    .map(|e| match e {
                        LumpEntry::Count(n) => Some(SegmentLumping::Elements(*n)),
                        LumpEntry::Word(w) if w == "rigid" => Some(SegmentLumping::Rigid),
                        LumpEntry::Word(_) => None,
                    })
                    .collect()
            };
            match (
                entries(&spec.lumping.engine_end),
                entries(cell),
                entries(&spec.lumping.receiver_end),
            ) {
                (Some(engine_end), Some(cell), Some(receiver_end)) => MountLumping {
                    engine_end,
                    cell,
                    receiver_end,
                },
                _ => return Screen::Rejected,
            }
        }
        // Anything else is rejected by the conversion, but count it conservatively in case
        // the conversion's rules change: as the automatic lumping of the mount at 2000 Hz.
        _ => MountLumping::automatic(&mount, &LumpingRule::for_f_max(LUMPING_F_MAX_HZ)),
    };
    if lumping.check(&mount).is_err() {
        return Screen::Rejected;
    }
    Screen::Nodes(lumping.chain_nodes(&mount))
}
