//! The comparison and the baseline check as library calls, without the binary, against
//! answers computed apart from them: the insertion loss against `20 log10` of the two
//! scenes' own RMS (each scene run on its own and its RMS taken from the window's samples),
//! the reference's own insertion loss of exactly 0 dB, the table printing those numbers, the
//! transient figure's fast running RMS against the recorder's maximum, and the check's
//! verdicts on a baseline perturbed by a known amount.

use std::path::{Path, PathBuf};

use mountsim::study::{self, Baseline, Comparison, ComparisonFigure};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// The transmitted RMS over all mounts of a scene run on its own (its test window), from
/// the window's samples: `sqrt(mean_i mean_k a_ik^2)` (docs/physics.md, section 5).
fn own_rms_m_s2(path: &Path) -> f64 {
    let run = study::run_scene(path, true).expect("the run");
    let a = &run.metrics.transmitted_m_s2;
    let mean_squares: Vec<f64> = a
        .iter()
        .map(|m| m.iter().map(|x| x * x).sum::<f64>() / m.len() as f64)
        .collect();
    (mean_squares.iter().sum::<f64>() / mean_squares.len() as f64).sqrt()
}

#[test]
fn insertion_loss_is_20_log10_of_the_scenes_own_rms() {
    let (plain, periodic) = (
        scene("standard-plain-3000rpm.json"),
        scene("standard-periodic-3000rpm.json"),
    );
    let comparison = Comparison::from_paths(&plain, &[plain.clone(), periodic.clone()]);
    let report = comparison
        .run(comparison.load(true).expect("the scenes load"))
        .expect("the comparison runs");
    assert_eq!(report.scenes.len(), 2, "the reference is listed once");
    let (reference, other) = (&report.scenes[0], &report.scenes[1]);
    assert_eq!(reference.insertion_loss_db, 0.0);
    assert!(reference
        .order_insertion_loss_db
        .iter()
        .all(|&il| il == 0.0));

    let (rms_plain, rms_periodic) = (own_rms_m_s2(&plain), own_rms_m_s2(&periodic));
    let expected_db = 20.0 * (rms_plain / rms_periodic).log10();
    assert!(
        (other.insertion_loss_db - expected_db).abs() < 1e-9,
        "{} dB against {expected_db} dB",
        other.insertion_loss_db
    );

    // The table prints that number in the scene's row, and the reference's 0.00.
    let table = report.to_string();
    let row = |stem: &str| {
        table
            .lines()
            .find(|l| l.starts_with(stem))
            .unwrap_or_else(|| panic!("no row for {stem} in\n{table}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let il_column = 4;
    assert_eq!(
        row("standard-periodic-3000rpm")[il_column],
        format!("{expected_db:.2}")
    );
    assert_eq!(row("standard-plain-3000rpm")[il_column], "0.00");
    assert!(table.starts_with(&format!("reference: {}\n", plain.display())));
    assert!(table.contains("insertion loss in octave bands (dB):"));
}

/// A key-off: the figure's panels are the transient's, and the fast running RMS drawn in
/// its second panel reaches, inside the event window, the maximum the transient recorder
/// kept while the run went (the same weighting, computed twice apart).
#[test]
fn transient_figure_matches_the_recorded_maximum() {
    let comparison =
        Comparison::from_file(&scene("transients/compare-key-off.json")).expect("the file");
    let report = comparison
        .run(comparison.load(true).expect("the scenes load"))
        .expect("the comparison runs");
    let ComparisonFigure::Transient {
        panels,
        event_window_s: Some((from_s, to_s)),
    } = report.figure()
    else {
        panic!("a key-off comparison draws the transient panels");
    };
    assert_eq!(panels.len(), 4);
    for (s, curve) in report.scenes.iter().zip(&panels[1].series) {
        let recorded = s.analysis.transient.as_ref().expect("a transient");
        let drawn_max = curve
            .points
            .iter()
            .filter(|(t, _)| *t >= from_s - 1e-12 && *t <= to_s + 1e-12)
            .map(|p| p.1)
            .fold(0.0, f64::max);
        let expected = recorded.all_mounts.max_fast_rms_m_s2;
        assert!(
            (drawn_max - expected).abs() <= 1e-9 * expected,
            "{}: drawn {drawn_max} against recorded {expected}",
            curve.label
        );
    }
    // Transients leave the orders and rpm bands out, and say so in the table.
    let table = report.to_string();
    assert!(table.contains(study::TRANSIENT_LEFT_OUT), "{table}");
    assert!(table.contains("transient over the event window"), "{table}");
}

/// A baseline recorded from the scene's test window, one metric then scaled by `1 + e`:
/// the check finds the rest equal to the last bit, that metric off by exactly `e / (1 + e)`
/// (its relative difference), failing below that tolerance and passing above it.
#[test]
fn check_verdicts_on_a_baseline_perturbed_by_a_known_amount() {
    let path = scene("standard-plain-3000rpm.json");
    let mut baseline =
        Baseline::record(&path, true, None, "this test".into()).expect("the baseline");
    assert_eq!(baseline.rtol, study::DEFAULT_RTOL);
    let metric = "orders.2.transmitted_rms_m_s2";
    let e = 0.01;
    *baseline.metrics.get_mut(metric).expect("order 2") *= 1.0 + e;
    let dir = tempfile::tempdir().expect("temp");
    let file = dir.path().join("standard-plain-3000rpm.json");
    std::fs::write(
        &file,
        serde_json::to_string_pretty(&baseline).expect("json"),
    )
    .expect("write");

    let report = study::check(&path, &file, None).expect("the check");
    assert_eq!(report.rows.len(), baseline.metrics.len());
    assert_eq!(report.failed, 1);
    assert!(!report.passed());
    for row in &report.rows {
        if row.metric == metric {
            assert!(!row.pass);
            assert!(
                (row.relative - e / (1.0 + e)).abs() < 1e-12,
                "{}",
                row.relative
            );
        } else {
            assert_eq!(row.relative, 0.0, "{}", row.metric);
            assert!(row.pass);
        }
    }
    let table = report.to_string();
    let line = table.lines().find(|l| l.starts_with(metric)).expect("row");
    assert!(line.ends_with("FAIL"), "{line}");
    let n = report.rows.len();
    assert!(table.ends_with(&format!(
        "{}: {} of {n} metrics within rtol 1e-6\n",
        path.display(),
        n - 1
    )));

    // Just above the difference the same run passes; just below it fails.
    let relative = e / (1.0 + e);
    assert!(study::check(&path, &file, Some(relative * 1.001))
        .expect("check")
        .passed());
    assert_eq!(
        study::check(&path, &file, Some(relative * 0.999))
            .expect("check")
            .failed,
        1
    );
}
