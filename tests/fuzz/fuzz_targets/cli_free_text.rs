//! Free text through the command line's argument parsers (--rpm-range, --damping, --end,
//! --rerun).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: {
        // Scenes name their mount files relative to scenes/, and libFuzzer's corpus and
        // artifact paths are relative to where cargo fuzz was started: run from the
        // repository root (`cargo fuzz run TARGET --fuzz-dir tests/fuzz`).
        if !std::path::Path::new("scenes/mounts").is_dir() {
            eprintln!("warning: no scenes/mounts here: run from the repository root");
        }
    },
    |data: &[u8]| mountsim::fuzz_entry::cli_free_text(data)
);
