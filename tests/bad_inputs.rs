//! Every file in tests/bad_inputs/ through the real binary: exit code 1, no panic, nothing
//! on stdout, and exactly the message in its `.expected` file. The prefix of a file's name
//! picks the command (see tests/bad_inputs/README.md).

use std::path::Path;

mod common;

/// The catalogue holds at least this many distinct broken files.
const AT_LEAST: usize = 25;

/// The command line for a bad input: its arguments, with `FILE` where the file goes.
fn command_for(name: &str) -> Option<Vec<&'static str>> {
    let args: &[&str] = if name.starts_with("mount-") {
        &["bands", "FILE"]
    } else if name.starts_with("scene-") {
        &["run", "--quiet", "FILE"]
    } else if name.starts_with("baseline-") {
        &[
            "check",
            "--baseline",
            "FILE",
            "../../scenes/standard-plain-3000rpm.json",
        ]
    } else if name.starts_with("compare-") {
        &["compare", "--test-duration", "FILE"]
    } else if name.starts_with("design-") {
        &["design", "FILE"]
    } else {
        return None;
    };
    Some(args.to_vec())
}

fn files_with_extension(dir: &Path, extension: &str) -> Vec<std::path::PathBuf> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("tests/bad_inputs exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == extension))
        .collect();
    entries.sort();
    entries
}

#[test]
fn every_bad_input_gets_its_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let mut checked = 0;
    for path in files_with_extension(&dir, "json") {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .expect("utf-8 name")
            .to_string();
        let args =
            command_for(&name).unwrap_or_else(|| panic!("{name}: no command for this prefix"));
        let expected = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{name}: missing .expected file"));
        // Each message names a file and gives a reason after it.
        assert!(
            expected.starts_with("error: ") && expected.contains(".json"),
            "{name}: the expected message names no file: {expected}"
        );
        let out = common::bin()
            .args(
                args.iter()
                    .map(|a| if *a == "FILE" { name.as_str() } else { a }),
            )
            .current_dir(&dir)
            .output()
            .expect("the binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: exit code 0");
        assert_eq!(
            out.status.code(),
            Some(1),
            "{name}: killed or panicked: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: panic: {stderr}");
        assert_eq!(stderr.trim_end(), expected.trim_end(), "{name}: message");
        assert!(
            out.stdout.is_empty(),
            "{name}: printed on stdout: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        checked += 1;
    }
    assert!(checked >= AT_LEAST, "only {checked} bad inputs found");
}

#[test]
fn every_expected_message_has_its_input() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    for path in files_with_extension(&dir, "expected") {
        assert!(
            path.with_extension("json").is_file(),
            "{}: no input next to it",
            path.display()
        );
    }
}
