//! Design studies: the shipped design against the time domain, the rpm grid's resolution of
//! resonances, the constraints, and sharded studies merged.

use std::path::{Path, PathBuf};

use mountsim::design::candidate::{first_surge_hz, linear_about_rest, model_with_mount};
use mountsim::design::objective::{adaptive_rpm_grid, grid_reach_hz, resonances};
use mountsim::design::search::evaluate_mount;
use mountsim::design::{read_design_spec, uniform_rpm_grid, Design, Objective, RpmCurve};
use mountsim::linear::LinearModel;
use mountsim::scene::{read_json, read_mount, MountFile};

mod common;

use common::{mountsim, root};

fn at_root(p: &str) -> PathBuf {
    root().join(p)
}

fn orders_of(objective: &Objective) -> Vec<f64> {
    match objective {
        Objective::TransmittedRms { orders, .. } => orders.clone(),
        Objective::StopBandCoverage { .. } => panic!("the shipped spec minimises the RMS"),
    }
}

/// The shipped design in its shipped scene, run up in the time domain from 1000 to 6000 rpm
/// in 5 s, transmits what the steady solve predicts over the metric window's speeds
/// (2000 to 6000 rpm from t = 1 s): the run-up is slow enough to be quasi-steady, so the
/// time-averaged square of a linear run-up is the rpm-average of the steady square. The
/// tolerance is 3 %.
#[test]
fn the_designed_scene_in_the_time_domain_confirms_the_steady_prediction() {
    let scene = at_root("scenes/standard-designed-runup.json");
    // The linear model about the rest state, where the run starts.
    let mountsim::CheckedScene { model, linear, .. } =
        mountsim::load(&scene).expect("the designed scene loads");
    let (t0, t1) = (model.time.metrics_from_s, model.time.duration_s);
    let rpm = |t: f64| model.speed.state(t).1 * 60.0 / std::f64::consts::TAU;
    let (rpm0, rpm1) = (rpm(t0), rpm(t1));
    assert!(
        (rpm0 - 2000.0).abs() < 1e-6 && (rpm1 - 6000.0).abs() < 1e-6,
        "{rpm0} {rpm1}"
    );
    let predicted = RpmCurve::new(
        &linear,
        &model,
        uniform_rpm_grid(rpm0, rpm1, 0.5),
        &model.orders(),
    )
    .overall_rms_m_s2();
    let run = mountsim::study::run_scene(&scene, false).expect("the run");
    let measured = run.metrics.summary().transmitted_rms_m_s2;
    let relative = (measured / predicted - 1.0).abs();
    eprintln!(
        "time domain {measured:.6e}, steady {predicted:.6e}, {:.3} %",
        100.0 * relative
    );
    assert!(relative < 0.03, "{measured} against {predicted}");
}

/// The shipped design meets the spec: the plain mount's static stiffness within 5 %, the
/// strain cap, and a lower objective than both baselines (on the fine confirmation grid).
/// The stiffness is checked against the closed form `1 / sum L / (E A)` of the file's own
/// numbers, not the library's.
#[test]
fn the_shipped_design_beats_both_baselines_within_its_constraints() {
    let problem = read_design_spec(&at_root("scenes/design-standard.json")).expect("the spec");
    let designed: MountFile =
        read_json(&at_root("scenes/mounts/designed-standard.json")).expect("the design");
    let plain = read_mount(&at_root("scenes/mounts/plain-rubber.json")).expect("plain");
    let modulus = |name: &str| match name {
        "aluminium" => 69.0e9,
        "steel" => 207.0e9,
        "rubber" => 2.45e6,
        other => panic!("unexpected material {other}"),
    };
    let compliance: f64 = designed.cells as f64
        * designed
            .cell
            .iter()
            .map(|s| {
                s.length_m
                    / (modulus(&s.material) * std::f64::consts::PI * s.diameter_m.powi(2) / 4.0)
            })
            .sum::<f64>();
    let k = 1.0 / compliance;
    let k_plain = plain.static_stiffness_n_m();
    assert!((k / k_plain - 1.0).abs() <= 0.05, "{k} against {k_plain}");

    let design = Design {
        cells: designed.cells,
        cell: designed.cell.clone(),
    };
    let e = evaluate_mount(
        &problem,
        "shipped".into(),
        Vec::new(),
        design,
        Vec::new(),
        true,
    );
    assert!(e.is_feasible(), "{:?}", e.violations);
    let p = e.properties.expect("properties");
    assert!(
        p.max_static_strain <= 0.10 + 1e-12,
        "{}",
        p.max_static_strain
    );
    let orders = orders_of(&problem.objective);
    let fine = |mount: &MountFile| {
        let (_, model) = model_with_mount(&problem, mount).expect("a model");
        let linear = linear_about_rest(&model, &LinearModel::assemble(&model)).expect("rest");
        RpmCurve::new(
            &linear,
            &model,
            uniform_rpm_grid(1000.0, 6000.0, 0.5),
            &orders,
        )
        .overall_rms_m_s2()
    };
    let ours = fine(&designed);
    for b in &problem.baselines {
        let theirs = fine(&b.mount);
        eprintln!("{}: {theirs:.5e}, design {ours:.5e}", b.label);
        assert!(
            ours < theirs,
            "{}: {theirs} is not beaten by {ours}",
            b.label
        );
    }
}

/// The resolution a design study needs: on the Fig. 10 mount, whose lightly damped surge
/// modes (zeta about 0.013 at 132 Hz, a half-power half-width of about 50 rpm where order 2
/// crosses them near 4000 rpm) are the narrowest peaks, the adaptive grid (a 100 rpm base
/// here) agrees with a 0.25 rpm uniform grid (the reference: some 200 points per half-width)
/// within 0.1 %, while the 100 rpm base grid alone, which steps over the peaks, is off by
/// far more.
#[test]
fn the_adaptive_rpm_grid_resolves_the_resonance_crossings() {
    let problem = read_design_spec(&at_root("scenes/design-standard.json")).expect("the spec");
    let fig10 = problem
        .baselines
        .iter()
        .find(|b| b.label.starts_with("fig10"))
        .expect("the fig10 baseline");
    let (_, model) = model_with_mount(&problem, &fig10.mount).expect("a model");
    let linear = linear_about_rest(&model, &LinearModel::assemble(&model)).expect("rest");
    let orders = orders_of(&problem.objective);
    let res = resonances(&linear, grid_reach_hz(6000.0, &orders));
    let narrowest = res
        .iter()
        .filter(|(f, _)| *f > 100.0 && *f < 600.0)
        .flat_map(|(f, z)| orders.iter().map(move |n| 60.0 * f * z / n))
        .filter(|w| *w > 0.0)
        .fold(f64::INFINITY, f64::min);
    assert!(narrowest > 20.0 * 0.25, "{narrowest} rpm");
    let curve = |grid: Vec<f64>| RpmCurve::new(&linear, &model, grid, &orders).overall_rms_m_s2();
    let reference = curve(uniform_rpm_grid(1000.0, 6000.0, 0.25));
    let adaptive = curve(adaptive_rpm_grid(1000.0, 6000.0, &orders, &res, 100.0, 4));
    let coarse = curve(uniform_rpm_grid(1000.0, 6000.0, 100.0));
    let err = |v: f64| (v / reference - 1.0).abs();
    eprintln!(
        "narrowest half-width {narrowest:.1} rpm; adaptive {:.4} %, 100 rpm uniform {:.4} %",
        100.0 * err(adaptive),
        100.0 * err(coarse)
    );
    assert!(err(adaptive) < 0.001, "{adaptive} against {reference}");
    assert!(
        err(coarse) > 10.0 * err(adaptive),
        "{coarse} {adaptive} {reference}"
    );
}

/// The resonances of a viscoelastic model (each mode at its own frequency, interpolated in
/// the stiffness parameter) against `modes`' own per-mode fixed-point iteration with an
/// eigen solve per step, on the viscoelastic standard scene: every mode below 700 Hz, its
/// frequency within 1e-6 and its damping ratio within 1e-4 relative (absolute below a
/// ratio of 1e-6).
#[test]
fn viscoelastic_resonances_are_the_modes_at_their_own_frequency() {
    let (model, _) = mountsim::load_scene(&at_root("scenes/standard-periodic-ve-3000rpm.json"))
        .expect("the scene loads");
    let linear = LinearModel::assemble(&model);
    assert!(mountsim::design::objective::single_law(&linear).is_some());
    let fast = resonances(&linear, 700.0);
    let exact: Vec<(f64, f64)> = linear
        .modes_below(700.0)
        .into_iter()
        .filter(|m| m.0 > 0.0)
        .map(|m| (m.0, m.1))
        .collect();
    assert_eq!(fast.len(), exact.len());
    assert!(exact.len() >= 20);
    let (mut worst_f, mut worst_zeta) = (0.0f64, 0.0f64);
    for ((f, z), (g, y)) in fast.iter().zip(&exact) {
        worst_f = worst_f.max((f / g - 1.0).abs());
        // Modes without damping (zeta at rounding level) are compared absolutely.
        let zeta_error = (z - y).abs() / y.max(1e-6);
        worst_zeta = worst_zeta.max(zeta_error);
        assert!((f / g - 1.0).abs() < 1e-6, "{f} Hz against {g} Hz");
        assert!(zeta_error < 1e-4, "{g} Hz: zeta {z} against {y}");
    }
    eprintln!(
        "{} modes below 700 Hz: frequencies within {worst_f:.1e}, damping ratios within {worst_zeta:.1e}",
        exact.len()
    );
}

/// A resonance peak of a sampled curve: its speed, value and half-power half-width (half the
/// distance between the speeds where the curve falls to `1 / sqrt 2` of the peak, walking
/// down from it on each side). Local maxima that do not fall that far on both sides before
/// rising again (shoulders, the ends of the range) are not resonance peaks.
fn half_power_peaks(rpm: &[f64], y: &[f64]) -> Vec<(f64, f64, f64)> {
    let mut peaks = Vec::new();
    for i in 1..y.len() - 1 {
        if !(y[i] > y[i - 1] && y[i] >= y[i + 1]) {
            continue;
        }
        let half = y[i] / std::f64::consts::SQRT_2;
        let mut lo = i;
        while lo > 0 && y[lo - 1] <= y[lo] && y[lo] >= half {
            lo -= 1;
        }
        let mut hi = i;
        while hi + 1 < y.len() && y[hi + 1] <= y[hi] && y[hi] >= half {
            hi += 1;
        }
        if y[lo] < half && y[hi] < half {
            peaks.push((rpm[i], y[i], 0.5 * (rpm[hi] - rpm[lo])));
        }
    }
    peaks
}

/// With viscoelastic rubber the response peaks where an order meets a mode at the mode's own
/// frequency: the storage stiffness there is above the relaxed one, so the relaxed model's
/// modes lie too low (the fig10 mount's first surge mode by 13 %, some ten half-power widths).
/// The adaptive grid of the viscoelastic design study, on a 500 rpm base so that only its
/// added points can resolve a peak, against the steady solve on a 2 rpm grid (the peaks'
/// half-power half-widths are 66 rpm and more, so it places them to 1 rpm): every
/// resonance peak of every order's transmitted RMS (1000 to 6000 rpm) has a grid point within
/// a quarter of its measured half-power half-width, and the largest grid value in the peak
/// within 2 % of it. The grid of the relaxed modes misses at least one.
#[test]
fn the_adaptive_rpm_grid_brackets_the_viscoelastic_peaks() {
    use rayon::prelude::*;
    let problem = read_design_spec(&at_root("scenes/design-standard-ve.json")).expect("the spec");
    let orders = orders_of(&problem.objective);
    let (rpm_min, rpm_max) = (1000.0, 6000.0);
    for baseline in &problem.baselines {
        let (_, model) = model_with_mount(&problem, &baseline.mount).expect("a model");
        let linear = LinearModel::assemble(&model);
        assert!(!linear.viscoelastic.is_empty(), "{}", baseline.label);
        let started = std::time::Instant::now();
        let res = resonances(&linear, grid_reach_hz(rpm_max, &orders));
        eprintln!(
            "{}: {} resonances below {} Hz in {:.2?} ({} coordinates)",
            baseline.label,
            res.len(),
            grid_reach_hz(rpm_max, &orders),
            started.elapsed(),
            linear.mass.nrows()
        );
        let relaxed: Vec<(f64, f64)> = linear
            .modes()
            .into_iter()
            .filter(|m| m.0 > 0.0)
            .map(|m| (m.0, m.1))
            .collect();
        let grid = adaptive_rpm_grid(rpm_min, rpm_max, &orders, &res, 500.0, 4);
        let relaxed_grid = adaptive_rpm_grid(rpm_min, rpm_max, &orders, &relaxed, 500.0, 4);

        let fine = uniform_rpm_grid(rpm_min, rpm_max, 2.0);
        let per_order = |rpm: &[f64]| -> Vec<Vec<f64>> {
            let points: Vec<_> = rpm.par_iter().map(|&r| linear.steady(&model, r)).collect();
            orders
                .iter()
                .map(|&n| {
                    points
                        .iter()
                        .map(|p| {
                            let o = p.orders.iter().find(|o| o.order == n).expect("order");
                            mountsim::metrics::rms_over_mounts(
                                o.transmitted_m_s2.iter().map(|a| 0.5 * a.norm_sqr()),
                            )
                        })
                        .collect()
                })
                .collect()
        };
        let reference = per_order(&fine);
        let on_grid = per_order(&grid);
        let on_relaxed = per_order(&relaxed_grid);
        let mut peaks = 0;
        let mut relaxed_misses = 0;
        for (k, n) in orders.iter().enumerate() {
            for (at, peak, width) in half_power_peaks(&fine, &reference[k]) {
                peaks += 1;
                let resolved = |g: &[f64], y: &[f64]| {
                    let nearest = g
                        .iter()
                        .map(|r| (r - at).abs())
                        .fold(f64::INFINITY, f64::min);
                    let best = g
                        .iter()
                        .zip(y)
                        .filter(|(r, _)| (*r - at).abs() <= width)
                        .map(|(_, v)| *v)
                        .fold(0.0, f64::max);
                    (nearest, best / peak)
                };
                let (nearest, ratio) = resolved(&grid, &on_grid[k]);
                let (relaxed_nearest, relaxed_ratio) = resolved(&relaxed_grid, &on_relaxed[k]);
                eprintln!(
                    "{}: order {n} peak at {at:.1} rpm (half-width {width:.1} rpm): nearest point \
                     {nearest:.2} rpm, {:.2} % of the peak; relaxed modes' grid {relaxed_nearest:.1} \
                     rpm, {:.1} %",
                    baseline.label,
                    100.0 * ratio,
                    100.0 * relaxed_ratio
                );
                assert!(
                    nearest <= 0.25 * width,
                    "{}: order {n} peak at {at} rpm: nearest point {nearest} rpm, half-width {width}",
                    baseline.label
                );
                assert!(
                    ratio > 0.98,
                    "{}: order {n} at {at} rpm: {ratio}",
                    baseline.label
                );
                if relaxed_nearest > 0.25 * width || relaxed_ratio <= 0.98 {
                    relaxed_misses += 1;
                }
            }
        }
        eprintln!(
            "{}: {peaks} peaks, the relaxed modes' grid misses {relaxed_misses}",
            baseline.label
        );
        if baseline.label.starts_with("fig10") {
            assert!(
                peaks >= 2 && relaxed_misses >= 1,
                "{peaks} {relaxed_misses}"
            );
        }
    }
}

/// The first surge frequency of a plain rod with both ends held is `c / (2 L)`.
#[test]
fn the_first_surge_of_a_plain_rod_is_c_over_2l() {
    let plain = read_mount(&at_root("scenes/mounts/plain-rubber.json")).expect("plain");
    let c = (2.45e6f64 / 1200.0).sqrt();
    let expected = c / (2.0 * 0.075);
    let f = first_surge_hz(&plain).expect("a surge mode");
    assert!((f / expected - 1.0).abs() < 1e-9, "{f} against {expected}");
}

/// A study run in 3 shards and merged holds the same spec and starts as the unsharded study, and a
/// design run from the merged starts finds the same best design as one that evaluates them
/// itself.
#[test]
fn a_study_in_three_shards_merges_into_the_unsharded_one() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let spec = "tests/design/small-spec.json";
    let out = |name: &str| dir.path().join(name).display().to_string();
    let whole = out("whole.json");
    let o = mountsim(&[
        "design",
        spec,
        "--shard",
        "1/1",
        "--candidates-out",
        &whole,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut parts = Vec::new();
    for i in 1..=3 {
        let part = out(&format!("part{i}.json"));
        let shard = format!("{i}/3");
        let o = mountsim(&[
            "design",
            spec,
            "--shard",
            &shard,
            "--candidates-out",
            &part,
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        parts.push(part);
    }
    // Shards in any order.
    let merged = out("merged.json");
    let o = mountsim(&["merge", &parts[2], &parts[0], &parts[1], "--out", &merged]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&whole).expect("whole")).expect("JSON");
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&merged).expect("merged")).expect("JSON");
    assert_eq!(a["starts"], b["starts"]);
    assert_eq!(a["spec"], b["spec"]);
    assert_eq!(a["starts"].as_array().expect("starts").len(), 12);

    // A missing shard is refused, and so is a shard given twice.
    let o = mountsim(&["merge", &parts[0], &parts[1], "--out", &out("bad.json")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 3/3 is missing"));
    let o = mountsim(&[
        "merge",
        &parts[0],
        &parts[0],
        &parts[1],
        &parts[2],
        "--out",
        &out("bad2.json"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/3 is also in"));

    let best = |extra: &[&str]| {
        let mut args = vec!["design", spec, "--json", "--quiet"];
        args.extend_from_slice(extra);
        let o = mountsim(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        v["best"]["design"].clone()
    };
    assert_eq!(best(&[]), best(&["--candidates", &merged]));
}

/// The small test spec with its paths made absolute, so that a changed copy can live in a
/// temporary folder.
fn small_spec() -> serde_json::Value {
    let text = std::fs::read_to_string(at_root("tests/design/small-spec.json")).expect("spec");
    let mut spec: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let absolute = |v: &serde_json::Value| -> serde_json::Value {
        let p = v.as_str().expect("a path").replace("../../", "");
        at_root(&p).display().to_string().into()
    };
    spec["scene"] = absolute(&spec["scene"]);
    for (_, v) in spec["baselines"]
        .as_object_mut()
        .expect("baselines")
        .iter_mut()
    {
        *v = absolute(v);
    }
    spec["constraints"]["static_stiffness"]["of_mount"] =
        absolute(&spec["constraints"]["static_stiffness"]["of_mount"]);
    spec
}

fn write_spec(dir: &Path, name: &str, spec: &serde_json::Value) -> String {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(spec).expect("JSON")).expect("write");
    path.display().to_string()
}

/// `refine: 0` refines nothing: the candidates are exactly the starts.
#[test]
fn refine_zero_refines_nothing() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let mut spec = small_spec();
    spec["search"]["refine"] = 0.into();
    let path = write_spec(dir.path(), "no-refine.json", &spec);
    let o = mountsim(&["design", &path, "--json", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let candidates = v["candidates"].as_array().expect("candidates");
    assert_eq!(candidates.len(), 12);
    assert!(candidates.iter().all(|c| c["origin"]
        .as_str()
        .is_some_and(|o| o.starts_with("start "))));
}

/// A baseline that defines its own material is evaluated with it: a rubber twice as stiff
/// (same file otherwise) has twice the static stiffness in the report. And `--scene-out`
/// writes a scene that loads, with the design as its mounts.
#[test]
fn baselines_keep_their_materials_and_the_written_scene_loads() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let stiff = serde_json::json!({
        "materials": { "rubber": { "based_on": "rubber", "youngs_modulus_pa": 4.9e6 } },
        "cell": [ { "material": "rubber", "diameter_m": 0.043, "length_m": 0.075 } ],
        "cells": 1
    });
    let stiff_path = dir.path().join("stiff-rubber.json");
    std::fs::write(&stiff_path, stiff.to_string()).expect("write");
    let mut spec = small_spec();
    spec["baselines"]["stiff rubber"] = stiff_path.display().to_string().into();
    let path = write_spec(dir.path(), "with-stiff.json", &spec);
    let mount_out = dir.path().join("best.json").display().to_string();
    let scene_out = dir.path().join("best-scene.json");
    let o = mountsim(&[
        "design",
        &path,
        "--json",
        "--quiet",
        "--out",
        &mount_out,
        "--scene-out",
        &scene_out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let k_of = |label: &str| {
        v["baselines"]
            .as_array()
            .expect("baselines")
            .iter()
            .find(|b| b["origin"] == label)
            .and_then(|b| b["properties"]["static_stiffness_n_m"].as_f64())
            .unwrap_or_else(|| panic!("no stiffness for {label}"))
    };
    let ratio = k_of("stiff rubber") / k_of("plain rubber");
    assert!((ratio - 2.0).abs() < 1e-9, "{ratio}");
    let (model, _) = mountsim::load_scene(&scene_out).expect("the written scene loads");
    let written: MountFile = read_json(Path::new(&mount_out)).expect("the design");
    assert!(model
        .mounts
        .iter()
        .all(|m| m.mount.cells() == written.cells && m.source == "best"));
}

/// A spec whose constraints no design can meet says so, and names the constraint that
/// binds.
#[test]
fn impossible_constraints_name_the_binding_one() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let mut spec = small_spec();
    // A strain cap of 1 % needs a rubber diameter of about 124 mm at this load; the bounds
    // allow 60.
    spec["constraints"]["max_static_strain"] = 0.01.into();
    let path = write_spec(dir.path(), "impossible.json", &spec);
    let o = mountsim(&["design", &path, "--quiet"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("constraints.max_static_strain"), "{stderr}");
    assert!(
        stderr.contains("no start of 12 meets the constraints"),
        "{stderr}"
    );
}

/// A spec may define its own (viscoelastic) rubber: the study runs in the library, without
/// the binary, and its winner's mount file carries the definition, so that it reloads with
/// the same law. The winner's static stiffness is the series sum of its segments at the
/// relaxed modulus, `1 / sum L / (E_inf A)`, within the spec's 5 % of the target (the
/// viscoelastic plain mount's, computed the same way).
#[test]
fn a_spec_with_its_own_viscoelastic_rubber_designs_with_it() {
    use mountsim::design::{evaluate_starts, Shard, Study};
    let mut problem = read_design_spec(&at_root("scenes/design-standard-ve.json")).expect("spec");
    problem.search.samples = 24;
    problem.spec.search.samples = 24;
    problem.search.refine = 1;
    let candidates = evaluate_starts(&problem, Shard::WHOLE, &|| {}).expect("starts");
    let study = Study::conclude(&problem, &candidates, &mountsim::progress::Silent).expect("study");

    let law = &study.best_mount.materials["rubber-ve"];
    assert_eq!(law, &problem.spec.materials["rubber-ve"]);
    let mount = study
        .best_mount
        .to_mount("best")
        .expect("the winner reloads");
    let static_stiffness = |m: &mountsim::mount::Mount| {
        1.0 / m
            .segments()
            .map(|s| s.length_m / (s.material.youngs_modulus_pa * s.area_m2()))
            .sum::<f64>()
    };
    let rubber = mount
        .cell()
        .iter()
        .find(|s| s.material.name == "rubber-ve")
        .expect("a rubber segment");
    assert!(rubber.material.is_viscoelastic());
    let plain = read_mount(&at_root("scenes/mounts/plain-rubber-ve.json")).expect("plain");
    let target = static_stiffness(&plain);
    let k = static_stiffness(&mount);
    assert!(
        (k / target - 1.0).abs() <= 0.05,
        "static stiffness {k} N/m against the target {target} N/m"
    );
    let reported = study
        .best
        .evaluation
        .properties
        .as_ref()
        .expect("properties");
    assert!((reported.static_stiffness_n_m / k - 1.0).abs() < 1e-9);
    // The rubber's relaxed modulus is the fitted E_inf, well below the 2.45 MPa that the
    // fit holds as the storage modulus at 141.4 Hz.
    assert!(rubber.material.youngs_modulus_pa < 0.8 * 2.45e6);
    // The winner is confirmed on the fine grid within 1 % of its adaptive-grid objective.
    let (a, c) = (
        study.best.evaluation.objective.expect("objective"),
        study.best.confirmed_objective.expect("confirmed"),
    );
    assert!((a / c - 1.0).abs() < 0.01, "adaptive {a}, confirmed {c}");
}

/// The fast paths of a candidate's evaluation against the dense solves of the same lumped
/// model, on the benchmarked 2-cell candidate of the shipped spec (chains lumped for 600 Hz,
/// 280 coordinates): the static solves with the chains condensed against a dense LU; the modes from the structured mass factor against the dense Cholesky
/// inverse and products ([`LinearModel::modes_with`]); the steady state with the chains
/// condensed (and shared between identical mounts) against the uncondensed dense solve
/// ([`LinearModel::steady_full`]); and the objective on the grid of either set of modes.
#[test]
fn the_fast_candidate_evaluation_equals_the_dense_solves() {
    let problem = read_design_spec(&at_root("scenes/design-standard.json")).expect("the spec");
    let x = vec![0.25, 0.2, 0.3, 0.1, 0.0, 0.3];
    let (design, _) = mountsim::design::candidate::decode(&problem, &x);
    let file = design.mount_file("", &problem.spec.materials);
    let (_, model) = model_with_mount(&problem, &file).expect("a model");
    let reference = LinearModel::assemble(&model);
    let linear = linear_about_rest(&model, &reference).expect("a rest state");
    assert!(linear.dofs.total > 200, "{} coordinates", linear.dofs.total);
    let dense = linear.modes_with(&linear.stiffness, &linear.damping);
    let fast = linear.modes_structured(&linear.stiffness, &linear.damping);
    assert_eq!(dense.len(), fast.len());
    // The eigen solver's backward error is rounding times the largest eigenvalue, so each
    // `f^2` may move by that much: relative to `f_max^2`, not to `f^2`.
    let f_max = dense.last().expect("modes").0;
    let (mut worst_f2, mut worst_zeta, mut worst_scaled) = (0.0f64, 0.0f64, 0.0f64);
    for (i, (d, f)) in dense.iter().zip(&fast).enumerate() {
        let f2_error = (d.0 * d.0 - f.0 * f.0).abs() / (f_max * f_max);
        // Undamped modes (zeta at rounding level, 1e-17) compare absolutely.
        let zeta_error = (d.1 - f.1).abs() / d.1.abs().max(1e-6);
        // A mode shape is fixed to rounding times `f_max^2` over the gap in `f^2` to its
        // nearest neighbour, and its damping ratio with it.
        let gap = [i.checked_sub(1), Some(i + 1)]
            .into_iter()
            .flatten()
            .filter_map(|j| dense.get(j))
            .map(|o| (o.0 * o.0 - d.0 * d.0).abs())
            .fold(f64::INFINITY, f64::min);
        let scaled = zeta_error / (f64::EPSILON * f_max * f_max / gap);
        worst_f2 = worst_f2.max(f2_error);
        worst_zeta = worst_zeta.max(zeta_error);
        worst_scaled = worst_scaled.max(scaled);
    }
    eprintln!(
        "{} modes up to {f_max:.0} Hz: f^2 within {worst_f2:.1e} of f_max^2, damping ratios within {worst_zeta:.1e} ({worst_scaled:.1} times rounding f_max^2 / gap)",
        dense.len()
    );
    assert!(worst_f2 < 1e-13, "f^2 off by {worst_f2:e} of f_max^2");
    assert!(
        worst_scaled < 1e2,
        "damping ratios off by {worst_scaled} times rounding"
    );
    // The static balance with the chains condensed against the dense LU, on the tangent
    // stiffness about the rest state and on the reference's equilibrium.
    let condensed = reference.static_equilibrium().expect("an equilibrium");
    let full = reference
        .solve_static_dense(&reference.stiffness, &reference.gravity_load)
        .expect("an equilibrium");
    let static_error = (&condensed - &full).amax() / full.amax();
    let load = &linear.gravity_load;
    let tangent = linear
        .solve_static(&linear.stiffness, load)
        .expect("a solve");
    let tangent_full = linear
        .solve_static_dense(&linear.stiffness, load)
        .expect("a solve");
    let tangent_error = (&tangent - &tangent_full).amax() / tangent_full.amax();
    eprintln!(
        "static solves, condensed against the dense LU: within {static_error:.1e} (reference), {tangent_error:.1e} (about the rest state)"
    );
    assert!(static_error < 1e-9 && tangent_error < 1e-9);
    let orders = model.orders();
    let mut worst_steady = 0.0f64;
    for rpm in [1000.0, 2300.0, 4100.0, 6000.0] {
        let condensed = linear.steady(&model, rpm);
        let full = linear.steady_full(&model, rpm);
        for (c, f) in condensed.orders.iter().zip(&full.orders) {
            for (a, b) in c.transmitted_m_s2.iter().zip(&f.transmitted_m_s2) {
                worst_steady = worst_steady.max((a - b).norm() / b.norm());
            }
        }
    }
    eprintln!("steady, condensed against the dense solve: within {worst_steady:.1e}");
    assert!(worst_steady < 1e-9, "steady off by {worst_steady:e}");
    let grid_of = |modes: &[(f64, f64, nalgebra::DVector<f64>)]| {
        let resonances: Vec<(f64, f64)> = modes
            .iter()
            .filter(|m| m.0 > 0.0)
            .map(|m| (m.0, m.1))
            .collect();
        adaptive_rpm_grid(
            1000.0,
            6000.0,
            &orders,
            &resonances,
            problem.search.base_step_rpm,
            problem.search.points_per_half_width,
        )
    };
    let on_dense = RpmCurve::new(&linear, &model, grid_of(&dense), &orders).overall_rms_m_s2();
    let on_fast = RpmCurve::new(&linear, &model, grid_of(&fast), &orders).overall_rms_m_s2();
    let objective = mountsim::design::search::evaluate_point(&problem, String::new(), x, true)
        .objective
        .expect("an objective");
    eprintln!(
        "objective {objective:.15e} m/s^2; on the dense modes' grid {on_dense:.15e}, relative {:.1e}",
        (objective / on_dense - 1.0).abs()
    );
    assert!((on_fast / on_dense - 1.0).abs() < 1e-9);
    assert!((objective / on_fast - 1.0).abs() < 1e-12);
}
