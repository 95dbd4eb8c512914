//! Every file in tests/bad_inputs/ through the real binary: a non-zero exit, no panic, and
//! exactly the message in its `.expected` file.

use std::path::Path;
use std::process::Command;

fn command_for(name: &str) -> Option<Vec<&'static str>> {
    if name.starts_with("mount-") {
        Some(vec!["bands"])
    } else {
        None
    }
}

#[test]
fn every_bad_input_gets_its_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let mut checked = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/bad_inputs exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    entries.sort();
    for path in entries {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .expect("utf-8 name")
            .to_string();
        let args =
            command_for(&name).unwrap_or_else(|| panic!("{name}: no command for this prefix"));
        let expected = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|_| panic!("{name}: missing .expected file"));
        let out = Command::new(env!("CARGO_BIN_EXE_mountsim"))
            .args(&args)
            .arg(&name)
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
        checked += 1;
    }
    assert!(checked >= 11, "only {checked} bad inputs found");
}
