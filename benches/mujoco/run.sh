#!/usr/bin/env bash
# mountsim against MuJoCo on the standard periodic scene: agreement and cost per step.
# Not part of CI. Installs MuJoCo's Python bindings (pinned) into a venv under target/,
# builds the release binary if it is missing, and runs compare.py with the arguments given
# (see `compare.py --help`; `--criterion` also runs mountsim's criterion bench of the scene).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/mujoco-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check mujoco==4.0.0 numpy==2.4.6 mcap==1.6.0
if [ ! -x target/release/mountsim ]; then
  cargo build --release --features fuzzing
fi
# No bytecode beside the scripts in the work tree.
export PYTHONDONTWRITEBYTECODE=1
exec "$venv/bin/python" benches/mujoco/compare.py "$@"
