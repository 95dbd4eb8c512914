#!/usr/bin/env bash
# A Rerun viewer killed in the middle of a streamed run (part of the fault catalogue,
# tests/faults.rs): the run completes with exit 0, its MCAP file is complete and valid,
# and a warning says what the viewer did not receive. The stand-in viewer is the gRPC
# server of the Rerun CLI from the test venv (`rerun --serve-grpc`), killed with SIGKILL.
#
# Usage: tests/faults/viewer.sh VENV BINARY
set -euo pipefail
venv=$1
binary=$2
tmp=$(mktemp -d)
server_pid=""
run_pid=""
cleanup() {
  for pid in "$run_pid" "$server_pid"; do
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill -9 "$pid" 2>/dev/null || true
    fi
  done
  if [ -n "${port:-}" ]; then
    pkill -9 -f -- "--serve-grpc --port $port" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT

port=$("$venv/bin/python" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$venv/bin/rerun" --serve-grpc --port "$port" >"$tmp/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 1 100); do
  if "$venv/bin/python" -c "import socket,sys; socket.create_connection(('127.0.0.1', $port), 0.2)" 2>/dev/null; then
    break
  fi
  sleep 0.1
done

SECONDS=0
"$binary" run scenes/standard-periodic-3000rpm.json --duration 10 --quiet \
  --mcap "$tmp/x.mcap" --rerun "connect=127.0.0.1:$port" >"$tmp/out" 2>"$tmp/err" &
run_pid=$!
sleep 1.5
if ! kill -0 "$run_pid" 2>/dev/null; then
  echo "FAIL: the run ended before the viewer was killed"; cat "$tmp/err"; exit 1
fi
# The venv's `rerun` is a Python launcher of the real binary: kill both.
pkill -9 -f -- "--serve-grpc --port $port" || true
wait "$server_pid" 2>/dev/null || true
server_pid=""

# The run must end by itself well within its own time plus the bounded waits.
for _ in $(seq 1 600); do
  kill -0 "$run_pid" 2>/dev/null || break
  sleep 0.1
done
if kill -0 "$run_pid" 2>/dev/null; then
  echo "FAIL: the run hangs 60 s after the viewer died"; exit 1
fi
rc=0
wait "$run_pid" || rc=$?
run_pid=""
elapsed=$SECONDS
if [ "$rc" != 0 ]; then
  echo "FAIL: exit $rc"; cat "$tmp/err"; exit 1
fi
grep -q "warning: <rerun rerun+http://127.0.0.1:$port/proxy>: the viewer did not take everything" "$tmp/err" || {
  echo "FAIL: no warning about the lost viewer"; cat "$tmp/err"; exit 1
}
grep -q "^wrote $tmp/x.mcap" "$tmp/err" || { echo "FAIL: the MCAP was not kept"; cat "$tmp/err"; exit 1; }
"$venv/bin/python" tests/python/check_mcap.py "$tmp/x.mcap" --expect-mounts 4 >/dev/null
echo "viewer killed during a run: exit 0 after ${elapsed} s, MCAP valid, warning given"
