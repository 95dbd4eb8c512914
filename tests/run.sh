#!/usr/bin/env bash
# The whole test suite, self-sufficient on a fresh machine: builds once in release (the
# physics tests run real simulations), runs every Rust test, then the checks that read
# recordings with the Python readers other tools use (installed into a venv under target/),
# then a short fuzz run of every cargo-fuzz target (MOUNTSIM_SKIP_FUZZ=1 skips it). It installs
# nothing outside the checkout: the Debian packages of the screenshot and the Slurm test come
# from tests/system-packages.sh, a step of its own (the README's test command runs it first).
set -euo pipefail
cd "$(dirname "$0")/.."

# Plots need a TrueType font. Unless MOUNTSIM_FONT names one, DejaVu Sans comes from the npm
# registry into target/ (as the Foxglove schemas below do), so that the suite draws with the
# same font on every machine and installs nothing outside the checkout.
if [ -z "${MOUNTSIM_FONT:-}" ]; then
  npm install --prefix target/fonts --no-audit --no-fund --silent dejavu-fonts-ttf@2.37.3
  export MOUNTSIM_FONT="$PWD/target/fonts/node_modules/dejavu-fonts-ttf/ttf/DejaVuSans.ttf"
fi
if [ ! -f "$MOUNTSIM_FONT" ]; then
  echo "tests/run.sh: MOUNTSIM_FONT ($MOUNTSIM_FONT) is not a file: the plots need a TrueType font" >&2
  exit 1
fi

# The `fuzzing` feature adds the fuzz targets' entry points, which tests/fuzz_replay.rs
# replays the corpus through; clippy in .ci/run builds with the same features.
cargo build --release --all-targets --features fuzzing
cargo test --release --features fuzzing

# The recordings the Rust tests left, read by the Python readers other tools are built on.
venv=target/pyenv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check mcap==1.6.0 rerun-sdk==0.36.3 pyyaml==6.0.3 \
  jsonschema==4.26.0
"$venv/bin/python" tests/python/check_mcap.py target/test-recordings/standard.mcap --expect-mounts 4

# The snubber key-off of tests/snubber.rs: its contact events as MCAP messages and Rerun text logs.
"$venv/bin/python" tests/python/check_mcap.py target/test-recordings/snubbers.mcap --expect-mounts 4 \
  --expect-topic /snubbers/contacts
if [ -f target/test-recordings/snubbers.rrd ]; then
  "$venv/bin/python" tests/python/check_rrd.py target/test-recordings/snubbers.rrd \
    --expect-entity mounts/front_left/transmitted --expect-entity mounts/front_left/contacts \
    --expect-series mounts/front_left/snubber_force --expect-series mounts/rear_right/snubber_force \
    --expect-view "TimeSeries=snubber force [N]"
fi
# The periodic key-off of tests/transients.rs: the run document's summary, transient metrics
# included, equals the run's --json.
if [ -f target/test-recordings/key-off.rrd ]; then
  "$venv/bin/python" tests/python/check_rrd.py target/test-recordings/key-off.rrd \
    --expect-summary target/test-recordings/key-off.json
fi

# The Foxglove 3D channels (/tf, /scene) of real runs, validated against Foxglove's own JSON
# Schemas (npm @foxglove/schemas, read with node from its jsonschema module).
npm install --prefix target/foxglove-schemas --no-audit --no-fund --silent @foxglove/schemas@2.1.0
for f in standard foxglove foxglove-nodes; do
  "$venv/bin/python" tests/python/check_mcap.py "target/test-recordings/$f.mcap" --expect-mounts 4
  "$venv/bin/python" tests/python/check_foxglove.py "target/test-recordings/$f.mcap" \
    target/foxglove-schemas --min-messages 200
done
if [ -f target/test-recordings/standard.rrd ]; then
  "$venv/bin/python" tests/python/check_rrd.py target/test-recordings/standard.rrd \
    --expect-entity mounts/front_left/transmitted --min-rows 2000 \
    --expect-view "3D=engine on its mounts" \
    --expect-view "TimeSeries=transmitted acceleration [m/s^2]" \
    --expect-view "TimeSeries=engine acceleration [m/s^2]" \
    --expect-view "TimeSeries=crank speed [rpm]" \
    --expect-view "TextDocument=run" --absent-view "TimeSeries=snubber force [N]"
fi

# run --csv/--parquet/--wav of a whole standard run-up, read back with pandas, pyarrow and
# Python's wave module and compared value by value with the MCAP of the same run; prints the
# sizes and read times of each format (pyarrow is also what rerun-sdk pulls; pinned here).
"$venv/bin/pip" install --quiet --disable-pip-version-check pandas==2.3.3 pyarrow==26.0.1
columnar=target/test-recordings/columnar
mkdir -p "$columnar"
target/release/mountsim run scenes/standard-periodic-runup.json --quiet --force \
  --mcap "$columnar/runup.mcap" --csv "$columnar/runup.csv" --parquet "$columnar/runup.parquet" \
  --wav "$columnar/runup.wav" >/dev/null
"$venv/bin/python" tests/python/check_columnar.py "$columnar/runup.mcap" --csv "$columnar/runup.csv" \
  --parquet "$columnar/runup.parquet" --wav "$columnar/runup.wav"

# UFF dataset 58 exports (frf, steady, run and orders --uff) read back with pyuff, a reader
# mountsim did not write, and compared with the same commands' --json output to 1e-9 relative.
"$venv/bin/pip" install --quiet --disable-pip-version-check pyuff==2.5.8
uff_dir=target/test-uff
rm -rf "$uff_dir" && mkdir -p "$uff_dir"
bin=target/release/mountsim
"$bin" frf scenes/mounts/plain-rubber.json scenes/mounts/fig10-material.json --lumped 3000 \
  --f-max 2000 --points 200 --uff "$uff_dir/frf.uff" --json > "$uff_dir/frf.json"
"$bin" frf scenes/mounts/fig10-material.json --kind force --end mass:30 --f-max 3000 \
  --points 301 --uff "$uff_dir/frf-force.uff" --json > "$uff_dir/frf-force.json"
"$bin" steady scenes/standard-periodic-runup.json --rpm-range 1000:6000:50 \
  --uff "$uff_dir/steady.uff" --json > "$uff_dir/steady.json"
"$bin" run scenes/standard-periodic-3000rpm.json --test-duration --quiet \
  --uff "$uff_dir/run.uff" --json > "$uff_dir/run.json"
"$bin" orders scenes/standard-plain-runup.json scenes/standard-periodic-runup.json \
  --uff "$uff_dir/orders.uff" --json > "$uff_dir/orders.json"
for kind in frf frf-force steady run orders; do
  "$venv/bin/python" tests/python/check_uff.py "${kind%-force}" "$uff_dir/$kind.uff" "$uff_dir/$kind.json"
done

# The recording as a person opens it: the Rerun web viewer in headless Chromium (Debian's
# package, which tests/system-packages.sh installs), its screenshot refused if the 3D view or the
# plots are empty (look at target/test-recordings/standard.png yourself: a pass is not a
# judgement).
if command -v chromium >/dev/null 2>&1; then
  "$venv/bin/pip" install --quiet --disable-pip-version-check playwright==1.66.0 pillow==13.0.0
  PATH="$PWD/$venv/bin:$PATH" "$venv/bin/python" tests/screenshot/rrd_screenshot.py \
    target/test-recordings/standard.rrd target/test-recordings/standard.png --check
else
  echo "SKIP: the Rerun screenshot: no chromium (tests/system-packages.sh installs it, as root)"
fi

# A Rerun viewer killed during a streamed run (the fault catalogue's part that needs a
# viewer: the gRPC server of the venv's Rerun CLI).
bash tests/faults/viewer.sh "$venv" target/release/mountsim

# The Kubernetes manifests of docs/kubernetes/, checked as batch/v1 Jobs.
"$venv/bin/python" tests/slurm/check_kubernetes.py

# The Slurm recipe of docs/scaling.md (the files in docs/slurm/) on a real single-node Slurm
# started for the run (slurm-wlm from tests/system-packages.sh); prints SKIP: where Slurm is
# missing or its daemons cannot start; MOUNTSIM_SKIP_SLURM=1 skips it. About 45 s.
bash tests/slurm/run.sh

# A minute of fuzzing per target (the fuzz project builds its own instrumented copy).
if [ "${MOUNTSIM_SKIP_FUZZ:-0}" != 1 ]; then
  bash tests/fuzz/short-run.sh
fi
