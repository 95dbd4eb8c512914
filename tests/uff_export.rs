//! `--uff` through the real binary: the UFF dataset 58 layout (the values are read back with
//! pyuff in tests/run.sh, tests/python/check_uff.py) and the arguments it refuses.

mod common;

use common::mountsim;

/// Each dataset is delimited by `    -1`, numbered `    58`, has five 80-column ID lines and
/// records 6 to 11, then 4E20.12 lines of (real, imaginary) pairs: 2 x 200 values in 100
/// lines, the parts of the JSON's transmissibility to 13 significant digits.
#[test]
fn frf_uff_has_the_dataset_58_layout() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("frf.uff");
    let path = file.to_str().expect("utf-8");
    let args = [
        "frf",
        "scenes/mounts/plain-rubber.json",
        "--f-max",
        "2000",
        "--points",
        "200",
        "--uff",
        path,
        "--json",
    ];
    let out = mountsim(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let text = std::fs::read_to_string(&file).expect("written");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2 + 5 + 6 + 100 + 1);
    assert_eq!(
        (lines[0], lines[1], *lines.last().expect("end")),
        ("    -1", "    58", "    -1")
    );
    assert!(lines[2..7].iter().all(|l| l.len() == 80));
    assert!(
        lines[2].contains("acceleration transmissibility") && lines[3].contains("plain-rubber")
    );
    // Function type 5, response node 2, reference node 1; complex double, 200 points, even,
    // from 10 Hz in steps of 10 Hz; abscissa frequency (18) in Hz, acceleration (12) over
    // acceleration.
    assert_eq!(
        lines[7],
        "    5         1    0         0 plain-rubb         2   0 plain-rubb         1   0"
    );
    assert_eq!(
        lines[8],
        "         6       200         1  1.00000E+01  1.00000E+01  0.00000E+00"
    );
    assert!(lines[9].starts_with("        18    0    0    0 Frequency"));
    assert!(lines[10].starts_with("        12    1    0    0 Acceleration"));
    let first = &report["curves"][0]["points"][0];
    let re: f64 = lines[13][..20].trim().parse().expect("number");
    let im: f64 = lines[13][20..40].trim().parse().expect("number");
    let want_re = first["real"].as_f64().expect("real");
    let want_im = first["imaginary"].as_f64().expect("imaginary");
    assert!((re - want_re).abs() <= 5e-13 * want_re.abs());
    assert!((im - want_im).abs() <= 5e-13 * want_im.abs());

    // An existing file is kept without --force.
    let out = mountsim(&args);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("use --force"));
}

#[test]
fn uff_arguments_that_do_not_fit_are_refused() {
    let cases: [(&[&str], &str); 2] = [
        (
            &["frf", "scenes/mounts/plain-rubber.json", "--kind", "stiffness", "--uff", "x.uff"],
            "error: --uff: writes transmissibilities (--kind acceleration or force), not the dynamic stiffness",
        ),
        (
            &["steady", "scenes/standard-plain-3000rpm.json", "--rpm", "3000", "--uff", "x.uff"],
            "error: --uff: an order function needs at least two speeds (give --rpm-range FROM:TO:STEP)",
        ),
    ];
    for (args, message) in cases {
        let out = mountsim(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        assert_eq!(String::from_utf8_lossy(&out.stderr).trim(), message);
        assert!(!std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("x.uff")
            .exists());
    }
}
