#!/usr/bin/env python3
"""Check a mountsim Rerun recording with the Python Rerun SDK (the reader other tools use).

    python check_rrd.py FILE.rrd [--expect-entity PATH ...] [--min-rows N]
                                 [--expect-view CLASS=NAME ...] [--expect-series PATH ...]
                                 [--expect-summary FILE.json] [--absent-view CLASS=NAME ...]

It checks that the file starts with the RRD magic ("RRF2") and holds exactly one recording
of the application "mountsim", read through its footer (manifest) with
`rerun.experimental.RrdReader(path).store()`, so a file whose writer was not finished fails;
that every expected entity (such as mounts/front_left/transmitted; a leading "/" is optional) is
there; that every `mounts/<mount>/transmitted` series, and there must be at least one, has at
least N rows on the `sim_time` timeline; that every expected series (such as
mounts/front_left/snubber_force) is there with a row at every sample, as many `sim_time` rows
as the mounts' transmitted series; that the `run` document's summary equals, as JSON, the
given file (a `run --json` of the same run); that no entity has the same component both static
and temporal (static data would hide the temporal data); and that the file carries one
blueprint whose views include every expected `CLASS=NAME` (such as `3D=engine on its
mounts` or `TimeSeries=transmitted acceleration [m/s^2]`) and none of the absent ones (such as
`TimeSeries=snubber force [N]` in a scene without snubbers). If the `rerun` CLI is available
(`python -m rerun`, shipped with the SDK), it also runs `rerun rrd verify FILE`. It prints one
line, "check_rrd: OK: ...", or "check_rrd: FAIL: ..." on stderr and exits with status 1.

Needs `rerun-sdk==0.36.3`, the version of the Rust `rerun` crate that wrote the file
(pip install rerun-sdk==0.36.3; it pulls pyarrow and numpy). The `rerun.experimental`
reader API is new in 0.32 and still marked experimental: pin the version.
"""

import argparse
import json
import os
import subprocess
import sys
from collections import defaultdict

RRD_FOURCC = b"RRF2"
APPLICATION_ID = "mountsim"
SIM_TIME = "sim_time"
MOUNTS = "/mounts/"
TRANSMITTED = "/transmitted"


class CheckError(Exception):
    """A failed check, with the reason."""


def normalise(entity):
    """The entity path as Rerun writes it: with one leading "/"."""
    return "/" + entity.strip("/")


def read_recording(path):
    """Reads the recording's chunks; returns (rows per (entity, timeline), static components,
    temporal components, entities)."""
    try:
        import rerun.experimental as rrx
    except ImportError as e:
        raise CheckError(
            f"cannot import rerun.experimental ({e}); needs rerun-sdk==0.36.3"
        ) from e

    reader = rrx.RrdReader(path)
    recordings = reader.recordings()
    if len(recordings) != 1:
        raise CheckError(f"{len(recordings)} recordings in the file, expected 1")
    entry = recordings[0]
    if entry.application_id != APPLICATION_ID:
        raise CheckError(
            f"application id {entry.application_id!r}, expected {APPLICATION_ID!r}"
        )
    try:
        # Reads the manifest from the footer: fails on a file whose writer was not finished.
        store = reader.store(store=entry)
    except Exception as e:  # the reader raises ValueError or its own errors
        raise CheckError(f"cannot open the recording through its footer: {e}") from e

    rows = defaultdict(int)  # (entity, timeline or None) -> rows
    static_components = set()  # (entity, component)
    temporal_components = set()
    entities = set()
    for chunk in store.stream():
        entity = chunk.entity_path
        entities.add(entity)
        columns = chunk.to_record_batch().schema.names
        if chunk.is_static:
            rows[(entity, None)] += chunk.num_rows
            target = static_components
        else:
            for timeline in chunk.timeline_names:
                rows[(entity, timeline)] += chunk.num_rows
            target = temporal_components
        timelines = set(chunk.timeline_names)
        for column in columns:
            if column not in timelines and not column.startswith("rerun."):
                target.add((entity, column))
    return rows, static_components, temporal_components, entities


def verify_with_cli(path):
    """Runs `python -m rerun rrd verify` if the CLI is there; returns a note for the report."""
    env = dict(os.environ)
    # The CLI's anonymous usage statistics: off for a check (it honours CI=1).
    env.setdefault("CI", "1")
    try:
        result = subprocess.run(
            [sys.executable, "-m", "rerun", "rrd", "verify", path],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"rrd verify not run ({e})"
    output = (result.stdout + result.stderr).strip()
    if result.returncode != 0:
        if "No module named" in output:
            return "rrd verify not available"
        last = output.splitlines()[-1] if output else f"exit status {result.returncode}"
        raise CheckError(f"rerun rrd verify failed: {last}")
    return "rrd verify passed"


def read_blueprint_views(path):
    """The (class, name) of every view of the file's one blueprint."""
    import rerun.experimental as rrx

    reader = rrx.RrdReader(path)
    blueprints = reader.blueprints()
    if len(blueprints) != 1:
        raise CheckError(f"{len(blueprints)} blueprints in the file, expected 1")
    store = reader.store(store=blueprints[0])
    views = set()
    for chunk in store.stream():
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if "ViewBlueprint:class_identifier" in names and "ViewBlueprint:display_name" in names:
            classes = batch.column("ViewBlueprint:class_identifier").to_pylist()
            labels = batch.column("ViewBlueprint:display_name").to_pylist()
            for c, n in zip(classes, labels):
                views.add((c[0] if c else "", n[0] if n else ""))
    return views


def run_summary(path):
    """The summary JSON in the recording's `run` document (its one ```json block)."""
    import rerun.experimental as rrx

    reader = rrx.RrdReader(path)
    store = reader.store(store=reader.recordings()[0])
    for chunk in store.stream():
        if chunk.entity_path != "/run":
            continue
        batch = chunk.to_record_batch()
        if "TextDocument:text" not in batch.schema.names:
            continue
        for text in batch.column("TextDocument:text").to_pylist():
            body = text[0] if text else ""
            if "```json" in body:
                return json.loads(body.split("```json", 1)[1].split("```", 1)[0])
    raise CheckError("the run document holds no summary")


def check(path, expect_entities, min_rows, run_cli, expect_views=(), expect_series=(),
          expect_summary=None, absent_views=()):
    """Checks the recording at `path`; returns the one-line report or raises CheckError."""
    with open(path, "rb") as stream:
        head = stream.read(len(RRD_FOURCC))
    if head != RRD_FOURCC:
        raise CheckError(f"not an RRD file of this version (starts with {head!r}, expected {RRD_FOURCC!r})")

    rows, static_components, temporal_components, entities = read_recording(path)

    missing = [e for e in expect_entities if normalise(e) not in entities]
    if missing:
        raise CheckError(
            f"missing entities {missing}; the file has {sorted(entities)}"
        )

    transmitted = sorted(
        e for e in entities if e.startswith(MOUNTS) and e.endswith(TRANSMITTED)
    )
    if not transmitted:
        raise CheckError(
            f"no {MOUNTS}<mount>{TRANSMITTED} series; the file has {sorted(entities)}"
        )
    short = {e: rows[(e, SIM_TIME)] for e in transmitted if rows[(e, SIM_TIME)] < min_rows}
    if short:
        raise CheckError(f"fewer than {min_rows} rows on {SIM_TIME}: {short}")

    samples = max(rows[(e, SIM_TIME)] for e in transmitted)
    for e in expect_series:
        got = rows[(normalise(e), SIM_TIME)]
        if got != samples:
            raise CheckError(
                f"series {e}: {got} rows on {SIM_TIME}, expected one per sample ({samples})"
            )

    if expect_summary is not None:
        with open(expect_summary) as stream:
            expected = json.load(stream)
        got = run_summary(path)
        if got != expected:
            differ = sorted(k for k in set(got) | set(expected) if got.get(k) != expected.get(k))
            raise CheckError(f"the run document's summary differs from {expect_summary} in {differ}")

    shadowed = sorted(static_components & temporal_components)
    if shadowed:
        raise CheckError(f"components both static and temporal (the static hides the rest): {shadowed}")

    views = read_blueprint_views(path)
    missing_views = [v for v in expect_views if tuple(v.split("=", 1)) not in views]
    if missing_views:
        raise CheckError(f"blueprint lacks the views {missing_views}; it has {sorted(views)}")
    unwanted = [v for v in absent_views if tuple(v.split("=", 1)) in views]
    if unwanted:
        raise CheckError(f"blueprint holds the views {unwanted}, which it should not")

    note = verify_with_cli(path) if run_cli else "rrd verify skipped"
    counts = ", ".join(f"{e.lstrip('/')}={rows[(e, SIM_TIME)]}" for e in transmitted)
    return (
        f"{path}: {len(entities)} entities, {len(expect_entities)} expected present; "
        f"blueprint with {len(views)} views, {len(expect_views)} expected present, "
        f"{len(absent_views)} expected absent; "
        f"{len(expect_series)} expected series with a row per sample; "
        f"summary {'equal to ' + expect_summary if expect_summary else 'not compared'}; "
        f"{SIM_TIME} rows: {counts}; {note}"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("rrd", help="the .rrd file")
    parser.add_argument(
        "--expect-entity",
        action="append",
        default=[],
        metavar="PATH",
        help="an entity that must be present (repeatable), e.g. mounts/front_left/transmitted",
    )
    parser.add_argument(
        "--min-rows",
        type=int,
        default=1,
        metavar="N",
        help="the least number of sim_time rows of each mounts/<mount>/transmitted series (default 1)",
    )
    parser.add_argument(
        "--expect-view",
        action="append",
        default=[],
        metavar="CLASS=NAME",
        help="a view the blueprint must hold (repeatable), e.g. '3D=engine on its mounts'",
    )
    parser.add_argument(
        "--absent-view",
        action="append",
        default=[],
        metavar="CLASS=NAME",
        help="a view the blueprint must not hold (repeatable), e.g. 'TimeSeries=snubber force [N]'",
    )
    parser.add_argument(
        "--expect-series",
        action="append",
        default=[],
        metavar="PATH",
        help="a time series with a row at every sample (repeatable), e.g. mounts/front_left/snubber_force",
    )
    parser.add_argument(
        "--expect-summary",
        metavar="FILE",
        help="a run --json of the same run, which the run document's summary must equal",
    )
    parser.add_argument(
        "--no-cli", action="store_true", help="do not run `python -m rerun rrd verify`"
    )
    args = parser.parse_args()
    try:
        report = check(
            args.rrd,
            args.expect_entity,
            args.min_rows,
            not args.no_cli,
            args.expect_view,
            args.expect_series,
            args.expect_summary,
            args.absent_view,
        )
    except (CheckError, OSError) as e:
        print(f"check_rrd: FAIL: {args.rrd}: {e}", file=sys.stderr)
        return 1
    print(f"check_rrd: OK: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
