//! Replays the committed fuzz corpus (tests/fuzz/corpus/<target>/) through the entry points
//! of `mountsim::fuzz_entry`, so every test run checks that none of those inputs panics,
//! without cargo fuzz. Each target must find at least its minimum number of files, so a
//! corpus that went missing fails here instead of passing on nothing.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mountsim::fuzz_entry;

/// The corpus files of one target, sorted by name.
fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz/corpus")
        .join(target);
    let entries = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: cannot list the corpus: {e}", dir.display()));
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Runs every corpus file of `target` through `entry`, from the repository root (scenes
/// name their mount files relative to scenes/), and fails listing each file that panicked.
fn replay(target: &str, minimum_files: usize, entry: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    assert_eq!(
        std::env::current_dir().ok().as_deref(),
        Some(root),
        "integration tests run from the package root"
    );
    let files = corpus(target);
    assert!(
        files.len() >= minimum_files,
        "tests/fuzz/corpus/{target}: {} files, expected at least {minimum_files}",
        files.len()
    );
    let mut panicked = Vec::new();
    let mut slowest = (Duration::ZERO, PathBuf::new());
    for path in &files {
        let bytes =
            std::fs::read(path).unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()));
        let start = Instant::now();
        if catch_unwind(AssertUnwindSafe(|| entry(&bytes))).is_err() {
            panicked.push(path.display().to_string());
        }
        let elapsed = start.elapsed();
        if elapsed > slowest.0 {
            slowest = (elapsed, path.clone());
        }
    }
    eprintln!(
        "{target}: {} files replayed; slowest {:.1} ms ({})",
        files.len(),
        slowest.0.as_secs_f64() * 1e3,
        slowest.1.display()
    );
    assert!(
        panicked.is_empty(),
        "{target}: {} corpus file(s) panicked:\n{}",
        panicked.len(),
        panicked.join("\n")
    );
}

#[test]
fn mount_file_corpus_does_not_panic() {
    replay("mount_file", 50, fuzz_entry::mount_file);
}

#[test]
fn scene_file_corpus_does_not_panic() {
    replay("scene_file", 50, fuzz_entry::scene_file);
}

#[test]
fn cli_free_text_corpus_does_not_panic() {
    replay("cli_free_text", 20, fuzz_entry::cli_free_text);
}
