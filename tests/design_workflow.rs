//! The design workflow in the library, without the binary: shards merged into the unsharded
//! study for both kinds of study, the merged starts read back and checked, the report's text
//! against the report it renders, and the winner's scene (its steps and its reload).

use std::path::{Path, PathBuf};

use mountsim::design::placement::read_placement_spec;
use mountsim::design::workflow::{keep_steps_stable, sample_shard};
use mountsim::design::{
    check_written_scene, evaluate_shard, merge, path_from_scene, read_design_spec,
    read_whole_study, Candidates, Shard, StudyProblem,
};
use mountsim::linear::LinearModel;
use mountsim::progress::Silent;
use mountsim::Error;

fn at_root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The starts of `count` shards, each evaluated on its own, handed to the merge in reverse:
/// the same spec, samples and starts as `whole`, and every shard.
fn sharded<P: StudyProblem>(
    problem: &P,
    count: usize,
    whole: &Candidates<P::Evaluation>,
) -> Candidates<P::Evaluation>
where
    P::Evaluation: PartialEq + std::fmt::Debug,
{
    let parts: Vec<(String, Candidates<P::Evaluation>)> = (1..=count)
        .rev()
        .map(|index| {
            let shard = Shard { index, count };
            let part = sample_shard(problem, shard, &|| {}).expect("a shard");
            assert!(part.starts.iter().all(|(i, _)| shard.owns(*i)));
            (format!("part {index}"), part)
        })
        .collect();
    let merged = merge(parts).expect("the shards merge");
    assert_eq!(merged.spec, whole.spec);
    assert_eq!(merged.samples, whole.samples);
    assert_eq!(merged.starts, whole.starts);
    assert_eq!(merged.shards, (1..=count).collect::<Vec<_>>());
    assert_eq!(merged.shard_count, count);
    merged
}

fn write_json(dir: &Path, name: &str, value: &impl serde::Serialize) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string(value).expect("JSON")).expect("write");
    path
}

fn field_of(e: Error) -> String {
    match e {
        Error::Field { field, .. } => field,
        other => panic!("expected a field error, got {other}"),
    }
}

/// A cell design in two shards, merged, holds exactly the unsharded study's starts, and
/// concludes to the same ranking (every candidate's origin and objective, in order) and the
/// same winner; the merged file reads back as the whole study, a single shard does not.
#[test]
fn two_cell_design_shards_merge_into_the_unsharded_ranking() {
    let mut problem = read_design_spec(&at_root("tests/design/small-spec.json")).expect("spec");
    problem.search.refine = 0;
    let whole = evaluate_shard(&problem, Shard::WHOLE, &Silent).expect("the starts");
    assert_eq!(whole.starts.len(), problem.search.samples);
    let merged = sharded(&problem, 2, &whole);

    let dir = tempfile::tempdir().expect("a temp dir");
    let path = write_json(dir.path(), "merged.json", &merged);
    assert_eq!(read_whole_study(&path, &problem).expect("reads"), merged);
    let one = sample_shard(&problem, Shard { index: 1, count: 2 }, &|| {}).expect("shard");
    let part = write_json(dir.path(), "part.json", &one);
    let refused = read_whole_study(&part, &problem).expect_err("half a study");
    assert_eq!(field_of(refused), "shards");
    let mut fewer = problem.clone();
    fewer.set_samples(problem.search.samples - 1);
    let refused = read_whole_study(&path, &fewer).expect_err("another spec");
    assert_eq!(field_of(refused), "spec");

    let a = problem.conclude(&whole, &Silent).expect("study");
    let b = problem.conclude(&merged, &Silent).expect("study");
    let ranking = |s: &mountsim::design::Study| -> Vec<(String, Option<f64>)> {
        s.candidates
            .iter()
            .map(|e| (e.origin.clone(), e.objective))
            .collect()
    };
    assert_eq!(ranking(&a), ranking(&b));
    assert_eq!(a.best.evaluation, b.best.evaluation);
    // The ranking is best first: feasible by objective, then the rest.
    let keys: Vec<(u8, f64)> = a.candidates.iter().map(|e| e.rank_key()).collect();
    assert!(keys
        .windows(2)
        .all(|w| w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[0].1 <= w[1].1)));

    // The text renders this report: one row per candidate shown and per baseline, the
    // header's counts those of the report.
    let mut text = Vec::new();
    a.write_text(&problem, 3, 1.5, &mut text).expect("text");
    let text = String::from_utf8(text).expect("UTF-8");
    let feasible = whole.starts.iter().filter(|(_, e)| e.is_feasible()).count();
    assert!(text.starts_with(&format!(
        "design study {} on {}: {} starts ({feasible} feasible) and 0 refinements in 1.5 s\n",
        problem.spec_path.display(),
        problem.scene_path.display(),
        problem.search.samples
    )));
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("origin "))
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    let origins: Vec<&str> = a
        .candidates
        .iter()
        .take(3)
        .chain(a.baselines.iter().map(|b| &b.evaluation))
        .map(|e| e.origin.as_str())
        .collect();
    assert_eq!(table.len(), origins.len());
    for (row, origin) in table.iter().zip(origins) {
        assert!(row.starts_with(origin), "{row} is not {origin}'s row");
    }
    assert!(text.contains(&format!(
        "best: {} ({})",
        a.best.evaluation.design.summary(),
        a.best.evaluation.origin
    )));
}

/// A placement in three shards, merged, is the unsharded placement, and concludes to the same
/// winner; its text shows `top` rows and then the scene's own placement.
#[test]
fn three_placement_shards_merge_into_the_unsharded_study() {
    let problem =
        read_placement_spec(&at_root("tests/design/placement-bounce.json")).expect("spec");
    let whole = evaluate_shard(&problem, Shard::WHOLE, &Silent).expect("the starts");
    let merged = sharded(&problem, 3, &whole);
    let a = problem.conclude(&whole, &Silent).expect("study");
    let b = problem.conclude(&merged, &Silent).expect("study");
    assert_eq!(a.best, b.best);
    assert_eq!(a.candidates, b.candidates);

    let mut text = Vec::new();
    a.write_text(2, 0.0, &mut text).expect("text");
    let text = String::from_utf8(text).expect("UTF-8");
    let rows: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("origin "))
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    assert_eq!(rows.len(), 3, "{text}");
    assert!(rows[0].starts_with(&a.candidates[0].origin));
    assert!(rows[2].starts_with("scene "));
    assert!(text.ends_with(&format!("{}\n", a.explanation.last().expect("lines"))));
}

/// A scene whose steps are far too long for its model gets steps within 90 % of each stable
/// step, the body step a whole number of steps per recorded sample (computed here from the
/// model's own stable steps).
#[test]
fn the_written_scene_keeps_its_steps_stable() {
    let path = at_root("scenes/standard-plain-runup.json");
    let mountsim::CheckedScene { model, text, .. } = mountsim::load(&path).expect("the scene");
    let mut scene: mountsim::scene::SceneFile =
        mountsim::scene::parse_json(&path, &text).expect("parses");
    let (body_dt, chain_dt) = LinearModel::assemble(&model)
        .stable_steps()
        .expect("stable steps");
    scene.time.dt_s = 10.0 * body_dt;
    scene.time.chain_substep_max_s = 10.0 * chain_dt;
    keep_steps_stable(&mut scene, &model).expect("kept");
    assert!(scene.time.dt_s <= 0.9 * body_dt, "{}", scene.time.dt_s);
    let per_sample = 1.0 / (scene.time.record_rate_hz * scene.time.dt_s);
    assert!(
        (per_sample - per_sample.round()).abs() < 1e-9,
        "{per_sample}"
    );
    // The fewest steps per sample that keep the margin: one fewer would break it.
    let longer = 1.0 / (scene.time.record_rate_hz * (per_sample.round() - 1.0));
    assert!(longer > 0.9 * body_dt);
    let sub = scene.time.chain_substep_max_s;
    assert!(
        sub <= 0.9 * chain_dt && sub > 0.8 * chain_dt,
        "{sub} {chain_dt}"
    );

    // A step already short enough is left as it is.
    let mut short = scene.clone();
    short.time.dt_s = 0.5 * body_dt;
    keep_steps_stable(&mut short, &model).expect("kept");
    assert_eq!(short.time.dt_s, 0.5 * body_dt);
}

/// The written scene of a design loads, with its mount file named relative to its folder;
/// a scene that names a missing mount file is refused under the target's name.
#[test]
fn a_written_scene_must_load() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let mount = dir.path().join("mounts").join("best.json");
    let target = dir.path().join("scene.json");
    assert_eq!(path_from_scene(&mount, &target), "mounts/best.json");
    let elsewhere = Path::new("/elsewhere/best.json");
    assert_eq!(path_from_scene(elsewhere, &target), "/elsewhere/best.json");

    let source = at_root("scenes/standard-plain-3000rpm.json");
    let mountsim::CheckedScene { text, .. } = mountsim::load(&source).expect("the scene");
    let mut scene: mountsim::scene::SceneFile =
        mountsim::scene::parse_json(&source, &text).expect("parses");
    std::fs::create_dir_all(mount.parent().expect("a folder")).expect("mkdir");
    std::fs::copy(at_root("scenes/mounts/plain-rubber.json"), &mount).expect("copy");
    for m in &mut scene.mounts {
        m.mount = None;
        m.mount_file = Some(path_from_scene(&mount, &target));
    }
    let written = write_json(dir.path(), "scene.json.partial", &scene);
    check_written_scene(&written, &target).expect("the scene loads");
    std::fs::remove_file(&mount).expect("rm");
    match check_written_scene(&written, &target) {
        Err(Error::Write { path, reason }) => {
            assert_eq!(path, target);
            assert!(
                reason.starts_with("the scene written does not load: "),
                "{reason}"
            );
        }
        other => panic!("expected a write error, got {other:?}"),
    }
}
