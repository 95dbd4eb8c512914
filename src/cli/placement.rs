//! `mountsim design` on a placement spec: the arguments mapped to one
//! [`crate::design::placement::PlacementStudy`], its scene written and its report printed,
//! through the steps the cell design's command shares.

use std::time::Instant;

use super::design::{
    apply_samples, check_outputs, conclude, prepare, print_report, write_scene, DesignArgs,
};
use crate::design::placement::read_placement_spec;
use crate::design::Shard;
use crate::error::{Error, Result};

/// Runs a placement study.
pub fn run(args: &DesignArgs, shard: Option<Shard>) -> Result<()> {
    for (flag, given) in [
        ("--out", args.out.is_some()),
        ("--plot", args.plot.is_some()),
    ] {
        if given {
            return Err(Error::argument(
                flag,
                "a placement study writes no mount file and no rpm plot: its result is the scene of --scene-out",
            ));
        }
    }
    let mut problem = read_placement_spec(&args.spec)?;
    apply_samples(args, &mut problem)?;
    let candidates_file = prepare(&args.candidates_out, args.force)?;
    let scene_file = prepare(&args.scene_out, args.force)?;
    check_outputs(&[
        ("--candidates-out", &args.candidates_out),
        ("--scene-out", &args.scene_out),
    ])?;

    let started = Instant::now();
    let Some(study) = conclude(&problem, args, shard, candidates_file)? else {
        return Ok(());
    };
    if let (Some(file), Some(target)) = (scene_file, &args.scene_out) {
        write_scene(file, &study.scene(&problem)?, target)?;
    }
    print_report(args, started, &study, |out, wall_s| {
        study.write_text(args.top, wall_s, out)
    })
}
