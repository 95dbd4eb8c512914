#!/usr/bin/env bash
# A short fuzz run of every target, for CI: FUZZ_SECONDS (default 60) each, seeded from the
# committed corpus; new inputs go to a scratch corpus under target/. A crash, a panic or an
# input that takes more than 10 s (a hang; the 10-minute runs of README.md use 2 s) fails
# the run and leaves the input in tests/fuzz/artifacts/TARGET/.
#
# cargo-fuzz needs -Z flags; RUSTC_BOOTSTRAP=1 allows them on the machine's one stable
# toolchain. cargo-fuzz itself is installed if missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${FUZZ_SECONDS:-60}
if ! cargo fuzz --version >/dev/null 2>&1; then
  cargo install cargo-fuzz --locked --quiet
fi
export RUSTC_BOOTSTRAP=1
cargo fuzz build --fuzz-dir tests/fuzz
for target in mount_file scene_file cli_free_text; do
  scratch=target/fuzz-corpus/$target
  mkdir -p "$scratch"
  echo "fuzzing $target for $seconds s"
  cargo fuzz run "$target" --fuzz-dir tests/fuzz "$scratch" "tests/fuzz/corpus/$target" -- \
    -max_total_time="$seconds" -timeout=10 -print_final_stats=1 2>&1 | tail -n 12
  test "${PIPESTATUS[0]}" -eq 0
done
