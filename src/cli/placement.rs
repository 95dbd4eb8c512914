//! `mountsim design` on a placement spec: the arguments mapped to one
//! [`PlacementStudy`], its scene written and its report printed.

use super::design::{samples_arg, DesignArgs};
use super::output::{outln, print_json, OutputFile};
use super::progress::{self, StageBars};
use crate::design::placement::{
    evaluate_placement_starts, read_placement_candidates, read_placement_spec, PlacementEvaluation,
    PlacementStudy,
};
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
    if let Some(n) = samples_arg(args)? {
        problem.search.samples = n;
        problem.spec.search.samples = n;
    }
    let prepare = |p: &Option<std::path::PathBuf>| {
        p.as_ref()
            .map(|p| OutputFile::prepare(p, args.force))
            .transpose()
    };
    let candidates_file = prepare(&args.candidates_out)?;
    let scene_file = prepare(&args.scene_out)?;
    let outputs: Vec<(&str, &std::path::Path)> = [
        ("--candidates-out", &args.candidates_out),
        ("--scene-out", &args.scene_out),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    super::output::check_distinct(&outputs)?;

    let started = std::time::Instant::now();
    let show = progress::shown(args.quiet || args.json);
    let candidates = match &args.candidates {
        Some(path) => read_placement_candidates(path, &problem)?,
        None => {
            let shard = shard.unwrap_or(Shard::WHOLE);
            let owned = (0..problem.search.samples)
                .filter(|&i| shard.owns(i))
                .count();
            let bar = progress::bar(
                show,
                owned as u64,
                "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}",
            );
            bar.set_message("starts");
            let c = evaluate_placement_starts(&problem, shard, &|| bar.inc(1))?;
            bar.finish_and_clear();
            c
        }
    };
    if let Some(file) = candidates_file {
        file.write_json(&candidates)?;
        let path = file.commit()?;
        eprintln!(
            "wrote {} ({} starts, shard(s) {:?} of {})",
            path.display(),
            candidates.starts.len(),
            candidates.shards,
            candidates.shard_count
        );
    }
    if shard.is_some() {
        return Ok(());
    }
    let study = PlacementStudy::conclude(&problem, &candidates, &StageBars::new(show))?;
    if let Some(file) = scene_file {
        let scene = study.scene(&problem)?;
        let check_path = file.partial_path().to_path_buf();
        file.write_json(&scene)?;
        crate::load(&check_path).map_err(|e| Error::Write {
            path: args.scene_out.clone().unwrap_or_default(),
            reason: format!("the scene written does not load: {e}"),
        })?;
        let written = file.commit()?;
        eprintln!("wrote {}", written.display());
    }
    if args.json {
        return print_json(&study);
    }
    print_report(&study, args.top, started.elapsed().as_secs_f64())
}

fn row(e: &PlacementEvaluation) -> Result<()> {
    let status = if let Some(err) = &e.error {
        format!("error: {err}")
    } else if e.violations.is_empty() {
        "feasible".into()
    } else {
        let names: Vec<&str> = e.violations.iter().map(|v| v.constraint.as_str()).collect();
        format!("misses {}", names.join(", "))
    };
    let p = e.properties.as_ref();
    let modes = p.map_or("-".into(), |p| {
        p.modes
            .iter()
            .map(|m| format!("{:5.2}", m.frequency_hz))
            .collect::<Vec<_>>()
            .join(" ")
    });
    outln!(
        "{:<24} {:>8} {:>9}  {:<35} {:>12}  {status}",
        e.origin,
        p.map_or("-".into(), |p| format!(
            "{:.2}",
            100.0 * p.roll.tra_roll_share
        )),
        p.map_or("-".into(), |p| format!("{:.2}", p.roll.frequency_hz)),
        modes,
        e.objective.map_or("-".into(), |v| format!("{v:.4e}"))
    );
    Ok(())
}

fn print_report(study: &PlacementStudy, top: usize, wall_s: f64) -> Result<()> {
    outln!(
        "placement study {} on {}: {} starts ({} feasible) and {} refinements in {:.1} s",
        study.spec,
        study.scene,
        study.starts,
        study.feasible_starts,
        study.refinements(),
        wall_s
    );
    outln!("objective: {}", study.objective);
    outln!();
    outln!(
        "{:<24} {:>8} {:>9}  {:<35} {:>12}  status",
        "origin",
        "TRA %",
        "roll Hz",
        "modes x y z roll pitch yaw (Hz)",
        "objective"
    );
    for e in study.candidates.iter().take(top) {
        row(e)?;
    }
    row(&study.before)?;
    outln!();
    for line in &study.explanation {
        outln!("{line}");
    }
    Ok(())
}
