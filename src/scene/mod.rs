//! The file formats: plain serde structs of what a user writes (`deny_unknown_fields`), and
//! one conversion each into the checked types the rest of the code trusts.

mod json;
mod mount_file;
mod scene_file;

pub use json::{parse_json, read_json};
pub use mount_file::{
    read_mount, ConstantLossFactorSpec, LawSource, MaterialSpec, MountFile, ResolvedMaterial,
    SegmentSpec, TableRow, TableSpec, ViscoelasticSpec,
};
pub use scene_file::{
    BodySpec, GroundSpec, InertiaSpec, LoadStepSpec, LumpEntry, LumpingSpec, MeanTorqueSpec,
    MountPlacementSpec, ReceiverSpec, RotorSpec, SceneFile, SnubberSpec, SpeedSpec, StepShapeSpec,
    TimeSpec, TorqueActiveSpec, TorqueOrderSpec, TorqueSpec,
};

/// A path named in a file, resolved against that file's folder (absolute paths are kept).
pub fn resolve_beside(file: &std::path::Path, named: &str) -> std::path::PathBuf {
    let p = std::path::Path::new(named);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        file.parent().unwrap_or(std::path::Path::new(".")).join(p)
    }
}
