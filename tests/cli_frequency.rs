//! The `bands` and `frf` commands through the real binary, on the shipped mounts.

mod common;

use common::mountsim;

fn json(args: &[&str]) -> serde_json::Value {
    let out = mountsim(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

#[test]
fn bands_json_has_points_and_edges_of_the_library() {
    let v = json(&[
        "bands",
        "scenes/mounts/fig10-material.json",
        "--f-max",
        "3000",
        "--points",
        "301",
        "--json",
        "--lumped",
        "2000",
    ]);
    let points = v["points"].as_array().expect("points");
    assert_eq!(points.len(), 301);
    for key in ["frequency_hz", "alpha", "beta"] {
        assert!(points[10][key].is_f64(), "{key}");
    }
    let bands = v["stop_bands"].as_array().expect("stop_bands");
    // The same edges as the library finds directly.
    let mount =
        mountsim::scene::read_mount(std::path::Path::new("scenes/mounts/fig10-material.json"))
            .expect("shipped");
    let lib = mountsim::tmm::stop_bands(
        &mount.continuum_cell(mountsim::tmm::Damping::Hysteretic),
        10.0,
        3000.0,
    );
    assert_eq!(bands.len(), lib.len());
    for (b, l) in bands.iter().zip(&lib) {
        assert_eq!(b["lower_hz"].as_f64(), Some(l.lower_hz));
        assert_eq!(b["upper_hz"].as_f64(), Some(l.upper_hz));
        assert!(b["max_alpha"].as_f64().expect("max_alpha") > 0.0);
    }
    let lumped = &v["lumped"];
    // The counts the library's rule gives for 2 kHz (the aluminium in elements there: its
    // rigid-mass error exceeds the rule's budget; tests/lumped_chain.rs).
    let rule = mountsim::mount::MountLumping::automatic(
        &mount,
        &mountsim::mount::LumpingRule::for_f_max(2000.0),
    );
    let counts: Vec<String> = rule.cell.iter().map(|l| l.to_string()).collect();
    assert_eq!(
        lumped["element_counts"],
        serde_json::to_value(&counts).expect("JSON")
    );
    assert_eq!(lumped["points"].as_array().map(Vec::len), Some(301));
    assert!(!lumped["stop_bands"]
        .as_array()
        .expect("lumped bands")
        .is_empty());
}

#[test]
fn frf_overlays_mounts_and_writes_a_plot() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plot = dir.path().join("frf.svg");
    let plot_arg = plot.to_str().expect("utf-8");
    let v = json(&[
        "frf",
        "scenes/mounts/plain-rubber.json",
        "scenes/mounts/fig10-material.json",
        "--f-max",
        "2000",
        "--points",
        "200",
        "--json",
        "--plot",
        plot_arg,
        "--lumped",
        "3000",
    ]);
    let curves = v["curves"].as_array().expect("curves");
    assert_eq!(curves.len(), 4, "two mounts, each continuum and lumped");
    let svg = std::fs::read_to_string(&plot).expect("plot written");
    assert!(svg.contains("<svg") && svg.contains("fig10-material"));
    // No temporary file is left beside the plot.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1);
    // A second run refuses to overwrite without --force.
    let out = mountsim(&["frf", "scenes/mounts/plain-rubber.json", "--plot", plot_arg]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("use --force"));
}

#[test]
fn bad_arguments_are_named() {
    let cases: [(&[&str], &str); 5] = [
        (
            &[
                "bands",
                "scenes/mounts/fig10-material.json",
                "--f-min",
                "500",
                "--f-max",
                "100",
            ],
            "--f-max: must be finite and above --f-min (got 100 Hz, --f-min 500 Hz)",
        ),
        (
            &[
                "bands",
                "scenes/mounts/fig10-material.json",
                "--points",
                "1",
            ],
            "--points: needs at least 2 points (got 1)",
        ),
        (
            &["bands", "scenes/mounts/fig10-material.json", "--lumped=-5"],
            "--lumped: the lumping frequency must be positive and finite (got -5)",
        ),
        (
            &["frf", "scenes/mounts/fig10-material.json", "--cells", "0"],
            "--cells: a mount needs at least one cell (got 0)",
        ),
        (
            &["bands", "scenes/mounts/no-such-mount.json"],
            "scenes/mounts/no-such-mount.json: cannot read: No such file or directory",
        ),
    ];
    for (args, message) in cases {
        let out = mountsim(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: got {stderr}");
    }
    // Free-text values that clap parses through our parsers.
    let out = mountsim(&[
        "frf",
        "scenes/mounts/fig10-material.json",
        "--end",
        "mass:-1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must be positive and finite (got -1)"));
}

/// A reader that goes away (`mountsim frf ... | head -1`) stops the binary quietly: exit 0,
/// no panic on stderr. The CSV of 100,000 points is far more than a pipe buffers, so the
/// binary is still writing when the pipe closes.
#[test]
fn a_closed_pipe_stops_the_output_quietly() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = common::bin()
        .args([
            "frf",
            "scenes/mounts/fig10-material.json",
            "--csv",
            "--points",
            "100000",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let mut stdout = child.stdout.take().expect("a pipe");
    let mut first = [0u8; 64];
    stdout.read_exact(&mut first).expect("the header arrives");
    drop(stdout);
    let out = child.wait_with_output().expect("the binary ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
    assert!(first.starts_with(b"frequency_hz,"));
}
