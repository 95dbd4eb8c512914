#!/usr/bin/env python3
"""Validates the Kubernetes manifests of docs/kubernetes/ (shown in docs/scaling.md).

No cluster runs them here, so this checks what can be checked without one:
- each file is YAML holding batch/v1 Jobs that use only the fields in the allow-list below,
  each with the type the batch/v1 and core/v1 schemas give it (an unknown or misspelt field,
  a number where a string belongs, such as an environment value, is an error);
- the rules of a Job that the API server enforces on these fields: restartPolicy Never or
  OnFailure, completions given with completionMode Indexed, backoffLimitPerIndex only with
  Indexed, names that are DNS labels, unique container, volume and variable names, every
  mounted volume defined, resource quantities well formed;
- the study: the shell command of the Indexed Job, run by /bin/sh for every completion index
  with a stand-in `mountsim` that records its arguments, runs `design --shard k+1/N
  --candidates-out .../shard-(k+1).json` for pod k, N being completions; the finish Job's
  command merges exactly those N files and finishes with the same spec and --samples.

Usage: check_kubernetes.py [FILE...]   (default: every docs/kubernetes/*.yaml); needs PyYAML.
"""

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
DNS_LABEL = re.compile(r"^[a-z0-9]([-a-z0-9]{0,61}[a-z0-9])?$")
DNS_SUBDOMAIN = re.compile(r"^[a-z0-9]([-a-z0-9.]{0,251}[a-z0-9])?$")
ENV_NAME = re.compile(r"^[-._a-zA-Z][-._a-zA-Z0-9]*$")
QUANTITY = re.compile(r"^[0-9]+(\.[0-9]+)?(m|k|M|G|T|P|E|Ki|Mi|Gi|Ti|Pi|Ei)?$")


# Types of the schema: each is a function (value, where) -> list of errors.
def scalar(kind, pattern=None, choices=None, minimum=None):
    def check(v, where):
        # bool is an int in Python; YAML's true/false must not pass as a number.
        if type(v) is not kind:
            return [f"{where}: expected {kind.__name__}, got {type(v).__name__} ({v!r})"]
        if pattern is not None and not pattern.match(v):
            return [f"{where}: {v!r} does not match {pattern.pattern}"]
        if choices is not None and v not in choices:
            return [f"{where}: {v!r} is not one of {sorted(choices)}"]
        if minimum is not None and v < minimum:
            return [f"{where}: {v} is less than {minimum}"]
        return []
    return check


def quantity(v, where):
    # resource.Quantity is int-or-string.
    if type(v) is int and v >= 0:
        return []
    if type(v) is str and QUANTITY.match(v):
        return []
    return [f"{where}: {v!r} is not a resource quantity"]


def obj(fields, required=()):
    def check(v, where):
        if not isinstance(v, dict):
            return [f"{where}: expected a mapping, got {type(v).__name__}"]
        errs = [f"{where}.{k}: required" for k in required if k not in v]
        for k, item in v.items():
            if k not in fields:
                errs.append(f"{where}.{k}: not a field this check allows "
                            f"(allowed: {', '.join(sorted(fields))})")
            else:
                errs += fields[k](item, f"{where}.{k}")
        return errs
    return check


def list_of(item_check, min_len=0):
    def check(v, where):
        if not isinstance(v, list):
            return [f"{where}: expected a list, got {type(v).__name__}"]
        errs = [f"{where}: needs at least {min_len} item(s)"] if len(v) < min_len else []
        for i, item in enumerate(v):
            errs += item_check(item, f"{where}[{i}]")
        return errs
    return check


def map_of(key_choices, value_check):
    def check(v, where):
        if not isinstance(v, dict):
            return [f"{where}: expected a mapping, got {type(v).__name__}"]
        errs = []
        for k, item in v.items():
            if k not in key_choices:
                errs.append(f"{where}.{k}: not one of {sorted(key_choices)}")
            errs += value_check(item, f"{where}.{k}")
        return errs
    return check


STR = scalar(str)
NONNEG_INT = scalar(int, minimum=0)
POS_INT = scalar(int, minimum=1)

# The allow-list: the batch/v1 Job fields the manifests use, with their types.
RESOURCES = obj({
    "requests": map_of({"cpu", "memory", "ephemeral-storage"}, quantity),
    "limits": map_of({"cpu", "memory", "ephemeral-storage"}, quantity),
})
CONTAINER = obj({
    "name": scalar(str, DNS_LABEL),
    "image": STR,
    "command": list_of(STR),
    "args": list_of(STR),
    "workingDir": STR,
    "env": list_of(obj({"name": scalar(str, ENV_NAME), "value": STR}, required=("name",))),
    "resources": RESOURCES,
    "volumeMounts": list_of(obj({
        "name": scalar(str, DNS_LABEL),
        "mountPath": STR,
        "readOnly": scalar(bool),
    }, required=("name", "mountPath"))),
}, required=("name", "image"))
VOLUME = obj({
    "name": scalar(str, DNS_LABEL),
    "persistentVolumeClaim": obj({
        "claimName": scalar(str, DNS_SUBDOMAIN),
        "readOnly": scalar(bool),
    }, required=("claimName",)),
}, required=("name",))
POD_SPEC = obj({
    "restartPolicy": scalar(str, choices={"Never", "OnFailure"}),
    "containers": list_of(CONTAINER, min_len=1),
    "volumes": list_of(VOLUME),
}, required=("restartPolicy", "containers"))
JOB = obj({
    "apiVersion": scalar(str, choices={"batch/v1"}),
    "kind": scalar(str, choices={"Job"}),
    "metadata": obj({
        # A Job's name becomes a label value of its pods: at most 63 characters.
        "name": scalar(str, DNS_LABEL),
        "labels": map_of(set(), STR),
    }, required=("name",)),
    "spec": obj({
        "completionMode": scalar(str, choices={"NonIndexed", "Indexed"}),
        "completions": POS_INT,
        "parallelism": NONNEG_INT,
        "backoffLimit": NONNEG_INT,
        "backoffLimitPerIndex": NONNEG_INT,
        "ttlSecondsAfterFinished": NONNEG_INT,
        "template": obj({"spec": POD_SPEC}, required=("spec",)),
    }, required=("template",)),
}, required=("apiVersion", "kind", "metadata", "spec"))


def job_rules(job, where):
    """The rules of a Job the API server enforces beyond the field types."""
    errs = []
    spec = job["spec"]
    pod = spec["template"]["spec"]
    if spec.get("completionMode") == "Indexed" and "completions" not in spec:
        errs.append(f"{where}.spec.completions: required with completionMode Indexed")
    if "backoffLimitPerIndex" in spec and spec.get("completionMode") != "Indexed":
        errs.append(f"{where}.spec.backoffLimitPerIndex: only with completionMode Indexed")
    for what, items in [("containers", pod["containers"]), ("volumes", pod.get("volumes", []))]:
        names = [i["name"] for i in items]
        if len(set(names)) != len(names):
            errs.append(f"{where}.spec.template.spec.{what}: names not unique: {names}")
    volumes = {v["name"] for v in pod.get("volumes", [])}
    for c in pod["containers"]:
        env = [e["name"] for e in c.get("env", [])]
        if len(set(env)) != len(env):
            errs.append(f"{where}: container {c['name']}: env names not unique: {env}")
        for m in c.get("volumeMounts", []):
            if m["name"] not in volumes:
                errs.append(f"{where}: container {c['name']} mounts {m['name']!r}, "
                            f"which is not among the volumes {sorted(volumes)}")
            if not m["mountPath"].startswith("/"):
                errs.append(f"{where}: mountPath {m['mountPath']!r} is not absolute")
    return errs


STUB = """#!/bin/sh
# Stands in for mountsim: records its arguments, one per line, and a blank line.
for a in "$@"; do printf '%s\\n' "$a"; done >> "$MOUNTSIM_STUB_LOG"
printf '\\n' >> "$MOUNTSIM_STUB_LOG"
"""


def run_container(container, index, root):
    """Runs the container's command with /bin/sh, the stub mountsim first on PATH and its mount
    paths under root; returns the argument lists mountsim was called with (paths back under
    their mount paths)."""
    log = root / "stub.log"
    log.write_text("")
    argv = container.get("command", []) + container.get("args", [])
    mounts = [m["mountPath"] for m in container.get("volumeMounts", [])]
    for mp in mounts:
        (root / mp.lstrip("/")).mkdir(parents=True, exist_ok=True)

    def local(s):
        for mp in mounts:
            s = s.replace(mp, str(root / mp.lstrip("/")))
        return s

    env = {e["name"]: e["value"] for e in container.get("env", [])}
    env.update(PATH=f"{root / 'bin'}:{os.environ.get('PATH', '/usr/bin:/bin')}",
               MOUNTSIM_STUB_LOG=str(log))
    if index is not None:
        env["JOB_COMPLETION_INDEX"] = str(index)
    subprocess.run([local(a) for a in argv], env=env, cwd=root, check=True)
    calls = [c.split("\n") for c in log.read_text().split("\n\n") if c]

    def back(s):
        for mp in mounts:
            s = s.replace(str(root / mp.lstrip("/")), mp)
        return s
    return [[back(a) for a in c] for c in calls]


def option(args, name):
    return args[args.index(name) + 1] if name in args else None


def study_checks(jobs):
    """Pod k of the Indexed Job runs shard k+1 of N; the finish merges those files."""
    errs = []
    indexed = [(w, j) for w, j in jobs if j["spec"].get("completionMode") == "Indexed"]
    others = [(w, j) for w, j in jobs if j["spec"].get("completionMode") != "Indexed"]
    if len(indexed) != 1 or len(others) != 1:
        return [f"expected one Indexed Job (the shards) and one other (the finish), got "
                f"{len(indexed)} and {len(others)}"]
    (wi, shards_job), (wf, finish_job) = indexed[0], others[0]
    n = shards_job["spec"]["completions"]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "bin").mkdir()
        stub = root / "bin" / "mountsim"
        stub.write_text(STUB)
        stub.chmod(0o755)
        shard_files, spec, samples = [], set(), set()
        for k in range(n):
            calls = run_container(shards_job["spec"]["template"]["spec"]["containers"][0], k, root)
            if len(calls) != 1 or calls[0][0] != "design":
                errs.append(f"{wi}: pod {k} ran {calls}, not one `mountsim design`")
                continue
            args = calls[0]
            if option(args, "--shard") != f"{k + 1}/{n}":
                errs.append(f"{wi}: pod {k} ran --shard {option(args, '--shard')}, "
                            f"not {k + 1}/{n}")
            out = option(args, "--candidates-out")
            if out is None or not out.endswith(f"shard-{k + 1}.json"):
                errs.append(f"{wi}: pod {k} writes {out}, not .../shard-{k + 1}.json")
            shard_files.append(out)
            spec.add(args[1])
            samples.add(option(args, "--samples"))
        calls = run_container(finish_job["spec"]["template"]["spec"]["containers"][0], None, root)
    if [c[0] for c in calls] != ["merge", "design"]:
        return errs + [f"{wf}: ran {[c[0] for c in calls]}, not merge then design"]
    merge, design = calls
    cwd = None  # the finish runs `cd /study`; its relative paths are under that folder
    m = re.search(r"\bcd\s+(\S+)", " ".join(finish_job["spec"]["template"]["spec"]
                                             ["containers"][0].get("args", [])))
    if m:
        cwd = m.group(1)

    def absolute(p):
        return p if p.startswith("/") or cwd is None else f"{cwd}/{p}"
    merged_inputs = [absolute(p) for p in merge[1:merge.index("--out")]]
    if merged_inputs != shard_files:
        errs.append(f"{wf}: merges {merged_inputs[:3]}... ({len(merged_inputs)} files), "
                    f"not the {n} shard files {shard_files[:3]}...")
    if absolute(option(design, "--candidates")) != absolute(option(merge, "--out")):
        errs.append(f"{wf}: design --candidates {option(design, '--candidates')} is not the "
                    f"merge's --out {option(merge, '--out')}")
    if {absolute(design[1])} != spec or len(spec) != 1:
        errs.append(f"{wf}: finishes spec {absolute(design[1])}, the shards ran {sorted(spec)}")
    if {option(design, "--samples")} != samples or len(samples) != 1:
        errs.append(f"{wf}: finishes --samples {option(design, '--samples')}, "
                    f"the shards ran {sorted(samples, key=str)}")
    return errs


def main() -> int:
    files = [Path(a) for a in sys.argv[1:]] or sorted((REPO / "docs/kubernetes").glob("*.yaml"))
    if not files:
        print("error: no manifests found", file=sys.stderr)
        return 1
    errs, jobs = [], []
    for f in files:
        try:
            docs = [d for d in yaml.safe_load_all(f.read_text()) if d is not None]
        except yaml.YAMLError as e:
            errs.append(f"{f}: not YAML: {e}")
            continue
        for i, d in enumerate(docs):
            where = f"{f.name}[{i}]"
            e = JOB(d, where)
            if not e:
                e = job_rules(d, where)
            errs += e
            if not e:
                jobs.append((where, d))
    if not errs:
        errs += study_checks(jobs)
    for e in errs:
        print(f"error: {e}", file=sys.stderr)
    if errs:
        return 1
    print(f"kubernetes: {len(jobs)} batch/v1 Job(s) in {len(files)} file(s) valid; "
          f"the shard pods and the finish agree")
    return 0


if __name__ == "__main__":
    sys.exit(main())
