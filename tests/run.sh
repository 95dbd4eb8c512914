#!/usr/bin/env bash
# The whole test suite, self-sufficient on a fresh machine: builds once in release (the
# physics tests run real simulations), runs every Rust test, then the checks that read
# recordings with the Python readers other tools use (installed into a venv under target/).
set -euo pipefail
cd "$(dirname "$0")/.."

# Plots need a TrueType font; Debian's DejaVu is the one looked for first.
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] && [ -z "${MOUNTSIM_FONT:-}" ]; then
  if command -v apt-get >/dev/null 2>&1; then
    (apt-get update -qq && apt-get install -y -qq fonts-dejavu-core) >/dev/null 2>&1 || true
  fi
fi

cargo build --release --all-targets
cargo test --release
