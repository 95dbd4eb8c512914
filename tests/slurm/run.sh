#!/usr/bin/env bash
# Runs the Slurm recipe of docs/scaling.md -- the files in docs/slurm/, not copies of them -- on
# a real single-node Slurm that it starts for the run, and checks the result:
#   - the copies of docs/slurm/ and docs/kubernetes/ in docs/scaling.md are the files;
#   - submit.sh runs a 4-task array of a small study derived from scenes/design-standard.json,
#     then the merge and the finish; task 3 is cancelled while it runs, which leaves no
#     shard-3.json and keeps the finish from starting (DependencyNeverSatisfied);
#   - after the finish is cancelled, rerun.sh re-runs task 3 and then the merge and the finish;
#   - the re-run shard is byte-identical to a direct `design --shard 3/4` run; the merged file
#     has the spec, sample count and starts of the unsharded run's candidates (it differs only
#     in naming the shards it was merged from); the designed mount (designed.json) and the
#     report's best design equal those of the unsharded run.
# Needs root (munged runs as the munge user, the Slurm daemons as root) and Debian's slurm-wlm,
# which tests/system-packages.sh installs (the package install makes the munge user and
# /etc/munge/munge.key; the test leaves them alone, and installs nothing itself). Everything the test writes is under one temporary folder: its own
# munge key and socket, slurm.conf (passed as SLURM_CONF; no /etc/slurm), state, spool, logs.
# It stops every daemon it started, by PID, on every exit. Where Slurm is missing or
# its daemons cannot start, it prints `SKIP: <reason>` and exits 0.
#
# Environment: MOUNTSIM_BIN (the binary; default target/release/mountsim),
# MOUNTSIM_SKIP_SLURM=1 (skip), MOUNTSIM_SLURM_TIMEOUT (seconds before one wait gives up, counted
# from the start of that wait; 240),
# MOUNTSIM_SLURM_KEEP=1 (keep the temporary folder and print its path).
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
started=$SECONDS
bin=${MOUNTSIM_BIN:-$repo/target/release/mountsim}
limit=${MOUNTSIM_SLURM_TIMEOUT:-240}
# The study: small enough to take seconds, large enough that a shard runs for a few seconds on
# one CPU, so that task 3 can be cancelled while it runs.
samples=256
shards=4
refine=2
iterations=12

say() { printf 'slurm: %s\n' "$*"; }
skip() {
    printf 'SKIP: Slurm recipe test: %s\n' "$*"
    exit 0
}
fail() {
    printf 'FAIL: Slurm recipe test: %s\n' "$*" >&2
    exit 1
}

# The documentation check needs no Slurm: it runs (and can fail) wherever the rest is skipped.
python3 "$repo/tests/slurm/check_docs.py"

if [ "${MOUNTSIM_SKIP_SLURM:-0}" = 1 ]; then
    skip "MOUNTSIM_SKIP_SLURM=1"
fi
[ -x "$bin" ] || fail "no mountsim binary at $bin (build it, or set MOUNTSIM_BIN)"
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
if [ "$(id -u)" != 0 ]; then
    skip "needs root (munged runs as the munge user and slurmd as root)"
fi
for tool in setpriv hostname; do
    command -v "$tool" >/dev/null || skip "no $tool on this machine"
done

for tool in munged munge unmunge slurmctld slurmd sbatch squeue scontrol scancel; do
    command -v "$tool" >/dev/null ||
        skip "no $tool: slurm-wlm is not installed (tests/system-packages.sh installs it, as root)"
done
id munge >/dev/null 2>&1 || skip "no munge user (the munge package makes it)"

tmp=$(mktemp -d /tmp/mountsim-slurm.XXXXXX)
chmod 755 "$tmp" # munged, as the munge user, reaches its folders below
daemons=()       # the PIDs of the daemons started here, in order
daemon_names=()
jobs=()          # the Slurm jobs submitted here

alive() { # PID: running (an exited child that is not yet reaped is not)
    local stat
    stat=$(cat "/proc/$1/stat" 2>/dev/null) || return 1
    stat=${stat##*) }
    [ "${stat%% *}" != Z ]
}

stop_pid() { # PID NAME: SIGTERM, up to 10 s, then SIGKILL
    local pid=$1 name=$2 i
    if ! alive "$pid"; then
        wait "$pid" 2>/dev/null || true
        return 0
    fi
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < 40; i++)); do
        alive "$pid" || break
        sleep 0.25
    done
    if alive "$pid"; then
        say "$name ($pid) did not stop on SIGTERM; SIGKILL"
        kill -KILL "$pid" 2>/dev/null || true
    fi
    wait "$pid" 2>/dev/null || true
}

cleanup() {
    local rc=$? i p
    set +e
    trap - EXIT INT TERM
    # Jobs first: slurmd leaves running jobs alone when it stops.
    if [ "${#jobs[@]}" -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
        scancel "${jobs[@]}" 2>/dev/null
        for ((i = 0; i < 60; i++)); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.25
        done
    fi
    for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do
        stop_pid "${daemons[i]}" "${daemon_names[i]}"
    done
    # Anything still running with this run's SLURM_CONF (a job step slurmd left behind) is ours.
    if [ -n "${SLURM_CONF:-}" ]; then
        for p in /proc/[0-9]*; do
            p=${p#/proc/}
            [ "$p" = $$ ] && continue
            if grep -qzx "SLURM_CONF=$SLURM_CONF" "/proc/$p/environ" 2>/dev/null; then
                say "stopping leftover process $p: $(tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null)"
                kill -KILL "$p" 2>/dev/null
            fi
        done
    fi
    if [ "${MOUNTSIM_SLURM_KEEP:-0}" = 1 ]; then
        say "kept $tmp"
    else
        rm -rf "$tmp"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

logs_tail() {
    local f
    for f in "$tmp"/log/* "$study"/logs/*; do
        [ -f "$f" ] || continue
        printf -- '--- %s (last lines)\n' "${f#"$tmp"/}"
        tail -n 8 "$f"
    done
}

# Waits until "$@" succeeds; fails with WHAT after `limit` seconds. Each wait has its own limit,
# so that a busy machine's slow reference runs or earlier tasks do not use up a later wait's.
wait_until() {
    local what=$1
    local deadline=$((SECONDS + limit))
    shift
    until "$@"; do
        if [ "$SECONDS" -ge "$deadline" ]; then
            squeue 2>&1 || true
            logs_tail
            fail "timed out ($limit s) waiting for $what"
        fi
        sleep 0.25
    done
}

mkdir -p "$tmp/log" "$tmp/slurm/state" "$tmp/slurm/spool" "$tmp/slurm/run"
study=$tmp/study
mkdir -p "$study" "$tmp/ref"

# --- munge, with its own key, socket, pid, log and seed files here.
install -d -o munge -g munge -m 700 "$tmp/munge"
install -d -o munge -g munge -m 755 "$tmp/munge-run"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chown munge:munge "$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
socket=$tmp/munge-run/munge.socket
setpriv --reuid=munge --regid=munge --init-groups \
    munged --foreground --key-file="$tmp/munge/munge.key" --socket="$socket" \
    --pid-file="$tmp/munge-run/munged.pid" \
    --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.out" 2>&1 &
daemons+=($!)
daemon_names+=(munged)
munge_works() { munge -n -S "$socket" 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1; }
for ((i = 0; i < 40; i++)); do
    munge_works && break
    alive "${daemons[0]}" || break
    sleep 0.25
done
if ! munge_works; then
    logs_tail
    skip "munged did not start"
fi

# --- slurm.conf: one node, this machine, on two free loopback ports.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s:
    x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
node=$(hostname -s)
cpus=$(nproc)
mem_mb=$(($(awk '/^MemTotal:/ { print $2 }' /proc/meminfo) * 9 / 10 / 1024))
export SLURM_CONF=$tmp/slurm/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=mountsim-test
SlurmctldHost=${node}(127.0.0.1)
SlurmctldPort=${ctld_port}
SlurmdPort=${slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${socket}
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
StateSaveLocation=$tmp/slurm/state
SlurmdSpoolDir=$tmp/slurm/spool
SlurmctldPidFile=$tmp/slurm/run/slurmctld.pid
SlurmdPidFile=$tmp/slurm/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
MailProg=/bin/true
KillWait=5
NodeName=${node} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem_mb} State=UNKNOWN
PartitionName=test Nodes=${node} Default=YES MaxTime=INFINITE State=UP
EOF

# --- the daemons, in the foreground of their own processes, so that $! is each one's PID.
slurmctld -D >"$tmp/log/slurmctld.out" 2>&1 &
daemons+=($!)
daemon_names+=(slurmctld)
slurmd -D >"$tmp/log/slurmd.out" 2>&1 &
daemons+=($!)
daemon_names+=(slurmd)
node_idle() { [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ]; }
up=0
for ((i = 0; i < 120; i++)); do
    if ! alive "${daemons[1]}"; then
        why="slurmctld exited"
        break
    elif ! alive "${daemons[2]}"; then
        why="slurmd exited"
        break
    elif node_idle; then
        up=1
        break
    fi
    why="the node is not idle after 30 s"
    sleep 0.25
done
if [ "$up" = 0 ]; then
    logs_tail
    skip "the Slurm daemons did not start: $why (logs above)"
fi
say "single-node Slurm $(sinfo -V | awk '{ print $2 }') up on $node ($cpus CPUs) in $((SECONDS - started)) s"

# --- the study: design-standard.json with few starts and short refinements, its paths absolute.
python3 - "$repo/scenes/design-standard.json" "$study/spec.json" "$samples" "$refine" \
    "$iterations" <<'EOF'
import json, os, sys
src, dst, samples, refine, iterations = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:])
spec = json.load(open(src))
here = os.path.dirname(os.path.abspath(src))
absolute = lambda p: os.path.normpath(os.path.join(here, p))
spec["scene"] = absolute(spec["scene"])
spec["baselines"] = {k: absolute(v) for k, v in spec["baselines"].items()}
stiffness = spec["constraints"]["static_stiffness"]
stiffness["of_mount"] = absolute(stiffness["of_mount"])
spec["search"].update(samples=samples, refine=refine, iterations=iterations)
json.dump(spec, open(dst, "w"), indent=2)
EOF

# --- the references, run directly: the unsharded study and shard 3 of 4. In the study's folder
# and with the spec named as the jobs name it, since the designed mount's description names it.
t=$SECONDS
cd "$study"
"$bin" design spec.json --samples "$samples" --quiet \
    --candidates-out "$tmp/ref/candidates.json" --out "$tmp/ref/designed.json" \
    --json >"$tmp/ref/report.json" 2>"$tmp/log/ref-unsharded.err" ||
    fail "the unsharded reference run failed: $(cat "$tmp/log/ref-unsharded.err")"
RAYON_NUM_THREADS=1 "$bin" design spec.json --samples "$samples" --quiet \
    --shard "3/$shards" --candidates-out "$tmp/ref/shard-3.json" 2>"$tmp/log/ref-shard.err" ||
    fail "the direct shard 3/$shards run failed: $(cat "$tmp/log/ref-shard.err")"
say "reference runs (unsharded, and shard 3/$shards) took $((SECONDS - t)) s"

# --- Slurm helpers.
# (No `scontrol | grep -q` pipelines: with pipefail, grep -q's early exit fails scontrol.)
show_job() { scontrol -o show job "$1" 2>/dev/null || true; }
field() { # JOB FIELD: one field of `scontrol show job` (the first record)
    local words w
    read -ra words <<<"$(show_job "$1")"
    for w in "${words[@]}"; do
        if [[ $w == "$2="* ]]; then
            printf '%s\n' "${w#*=}"
            return 0
        fi
    done
}
active() { # JOB: whether any record of the job (an array: any task) is not yet finished
    [[ $(show_job "$1") =~ JobState=(PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|RESIZING) ]]
}
finished() { ! active "$1"; }
state_in() { # JOB STATE...: whether the job's state is one of these
    local s
    s=$(field "$1" JobState)
    shift
    [[ " $* " == *" $s "* ]]
}
expect_state() { # JOB STATE WHAT
    local s
    s=$(field "$1" JobState)
    if [ "$s" != "$2" ]; then
        logs_tail
        fail "$3: job $1 is $s, expected $2"
    fi
}
job_ids() { # the two job ids of submit.sh's or rerun.sh's line "array job A, finish job F"
    sed -n 's/^array job \([0-9]*\), finish job \([0-9]*\)$/\1 \2/p'
}
export MOUNTSIM=$bin MOUNTSIM_SPEC=spec.json MOUNTSIM_SAMPLES=$samples MOUNTSIM_SHARDS=$shards
sbatch_args=(--cpus-per-task=1 --time=00:05:00)

# --- the recipe: submit.sh, as a user runs it, in the study's folder.
t=$SECONDS
out=$("$repo/docs/slurm/submit.sh" "${sbatch_args[@]}")
read -r array finish < <(job_ids <<<"$out") || fail "submit.sh printed: $out"
jobs+=("$array" "$finish")
say "submit.sh: $out"

# Cancel task 3 while it runs.
wait_until "task ${array}_3 to start" state_in "${array}_3" RUNNING COMPLETED FAILED CANCELLED
state_in "${array}_3" RUNNING ||
    fail "task ${array}_3 was $(field "${array}_3" JobState) before it could be cancelled" \
        "(the shards are too quick: raise samples in $0)"
scancel "${array}_3"
say "cancelled task ${array}_3 while it ran"
wait_until "array job $array to end" finished "$array"
for i in 1 2 4; do
    expect_state "${array}_$i" COMPLETED "array task $i"
done
expect_state "${array}_3" CANCELLED "the cancelled array task"
[ ! -e shards/shard-3.json ] || fail "the cancelled task left shards/shard-3.json"
leftover=$(find shards -name '.shard-3.partial-*' | wc -l)
dependency_failed() { [ "$(field "$finish" Reason)" = DependencyNeverSatisfied ]; }
wait_until "the finish job $finish to be held by the failed dependency" dependency_failed
expect_state "$finish" PENDING "the finish after a failed task"
say "array: tasks 1, 2, 4 COMPLETED, 3 CANCELLED, no shard-3.json ($leftover partial file(s));" \
    "finish $finish PENDING (DependencyNeverSatisfied)"

# --- the re-run, as docs/scaling.md says: cancel the finish, rerun.sh the task.
scancel "$finish"
wait_until "the finish job $finish to be cancelled" finished "$finish"
out=$("$repo/docs/slurm/rerun.sh" 3 "${sbatch_args[@]}")
read -r rerun finish2 < <(job_ids <<<"$out") || fail "rerun.sh printed: $out"
jobs+=("$rerun" "$finish2")
say "rerun.sh 3: $out"
wait_until "the re-run of task 3 ($rerun) to end" finished "$rerun"
expect_state "$rerun" COMPLETED "the re-run of task 3"
wait_until "the re-run finish job $finish2 to end" finished "$finish2"
expect_state "$finish2" COMPLETED "the merge and finish after the re-run"
say "re-run task and finish COMPLETED; Slurm part took $((SECONDS - t)) s"

# --- the results.
cmp shards/shard-3.json "$tmp/ref/shard-3.json" ||
    fail "the re-run shards/shard-3.json differs from a direct --shard 3/$shards run"
# The merged file records the shards it was merged from; the rest is the unsharded run's.
python3 - shards/merged.json "$tmp/ref/candidates.json" "$shards" <<'EOF' ||
import json, sys
merged, whole, n = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), int(sys.argv[3])
for key in ["spec", "samples", "starts"]:
    if merged[key] != whole[key]:
        sys.exit(f"{key} differs")
if (merged["shards"], merged["shard_count"]) != (list(range(1, n + 1)), n):
    sys.exit(f"shards {merged['shards']} of {merged['shard_count']}, not 1..{n} of {n}")
EOF
    fail "shards/merged.json is not the unsharded run's candidates (spec, samples, starts)"
for f in designed.json report.json designed.png logs/finish.log; do
    [ -s "$f" ] || fail "the finish did not write $f"
done
python3 - designed.json "$tmp/ref/designed.json" report.json "$tmp/ref/report.json" <<'EOF' ||
import json, sys
designed, ref_designed, report, ref_report = (json.load(open(f)) for f in sys.argv[1:])
if designed != ref_designed:
    sys.exit(f"designed.json differs from the unsharded run's:\n{json.dumps(designed, indent=1)}\n"
             f"unsharded:\n{json.dumps(ref_designed, indent=1)}")
if "best" not in ref_report or report.get("best") != ref_report["best"]:
    sys.exit("the report's best design differs from the unsharded run's")
EOF
    fail "the merged study's best design is not the unsharded run's"
say "shard-3.json (re-run) == direct --shard 3/$shards run, byte for byte"
say "merged.json: spec, samples and all $samples starts == the unsharded run's; shards 1..$shards"
say "designed.json and the report's best design == the unsharded run's"
say "PASS: the Slurm recipe of docs/scaling.md, end to end, in $((SECONDS - started)) s"
