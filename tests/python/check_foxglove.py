#!/usr/bin/env python3
"""Validate the Foxglove 3D channels of a mountsim MCAP recording against the official schemas.

    python check_foxglove.py FILE.mcap SCHEMA_DIR [--min-messages N]

SCHEMA_DIR holds Foxglove's official JSON Schemas: either a folder of `<Name>.json` (or
`foxglove.<Name>.json`) files, or an install of the npm package `@foxglove/schemas` (the
`--prefix` folder given to `npm install`, or the package's own folder). The package ships
its JSON Schemas as the JavaScript module `@foxglove/schemas/jsonschema` (since 2.0 it has
no `jsonschema/` folder of files), so for a package the schemas are exported with `node`.

Every message on `/tf` and `/scene` is checked:
- the channel's schema is named as the official one (`foxglove.FrameTransforms`,
  `foxglove.SceneUpdate`), encoded `jsonschema`, with `json` messages;
- the message validates against the official JSON Schema (the dialect it declares, else
  Draft 2020-12), and against a strict copy that refuses any property the official schema
  does not have (a misspelt field would otherwise pass, the official schemas being open);
- it validates against the schema embedded in the file too, and that embedded schema has
  the official layout: the same properties, required fields and types at every level;
- every `timestamp` in it equals the message's log time.
It prints "check_foxglove: OK: ..." or "check_foxglove: FAIL: ..." on stderr and exits 1.

Needs the `mcap` and `jsonschema` packages (pip install mcap jsonschema), and `node` for
an npm install of the schemas.
"""

import argparse
import copy
import json
import os
import subprocess
import sys


CHANNELS = {"/tf": "foxglove.FrameTransforms", "/scene": "foxglove.SceneUpdate"}
PACKAGE = "@foxglove/schemas"


class CheckError(Exception):
    """A failed check, with the reason."""


def package_dir(schema_dir):
    """The `@foxglove/schemas` package folder under `schema_dir`, or None."""
    for candidate in (
        schema_dir,
        os.path.join(schema_dir, "node_modules", *PACKAGE.split("/")),
    ):
        manifest = os.path.join(candidate, "package.json")
        if os.path.isfile(manifest):
            with open(manifest, encoding="utf-8") as stream:
                if json.load(stream).get("name") == PACKAGE:
                    return candidate
    return None


def load_official(schema_dir):
    """The official schemas by their full name (`foxglove.SceneUpdate`), and where from."""
    names = [n.split(".", 1)[1] for n in CHANNELS.values()]
    package = package_dir(schema_dir)
    if package is not None:
        with open(os.path.join(package, "package.json"), encoding="utf-8") as stream:
            version = json.load(stream).get("version", "?")
        script = (
            "const s = require(process.argv[1]);"
            "process.stdout.write(JSON.stringify(Object.fromEntries("
            "process.argv.slice(2).map((n) => [n, s[n] ?? null]))));"
        )
        entry = os.path.join(os.path.abspath(package), "jsonschema")
        try:
            out = subprocess.run(
                ["node", "-e", script, entry, *names],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        except FileNotFoundError:
            raise CheckError("node is needed to read the schemas of an npm install")
        except subprocess.CalledProcessError as error:
            raise CheckError(f"node could not load {entry}: {error.stderr.strip()}")
        exported = json.loads(out)
        schemas = {}
        for name in names:
            if exported.get(name) is None:
                raise CheckError(f"{PACKAGE} {version} exports no {name} JSON Schema")
            schemas[f"foxglove.{name}"] = exported[name]
        return schemas, f"{PACKAGE} {version}"
    schemas = {}
    for name in names:
        for file in (f"{name}.json", f"foxglove.{name}.json"):
            path = os.path.join(schema_dir, file)
            if os.path.isfile(path):
                with open(path, encoding="utf-8") as stream:
                    schemas[f"foxglove.{name}"] = json.load(stream)
                break
        else:
            raise CheckError(
                f"{schema_dir}: neither an install of {PACKAGE} nor a folder with {name}.json"
            )
    return schemas, schema_dir


def validator(schema):
    """A validator of the dialect `schema` declares (Draft 2020-12 if none)."""
    from jsonschema import Draft202012Validator
    from jsonschema.validators import validator_for

    cls = validator_for(schema, default=Draft202012Validator)
    cls.check_schema(schema)
    return cls(schema)


def strict(schema):
    """`schema` with `additionalProperties: false` on every object that lists properties."""
    schema = copy.deepcopy(schema)

    def walk(node):
        if isinstance(node, dict):
            if isinstance(node.get("properties"), dict) and "additionalProperties" not in node:
                node["additionalProperties"] = False
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk(schema)
    return schema


def compare_layout(ours, official, where):
    """Raises CheckError where `ours` differs from `official` in properties, required
    fields or types (descriptions and titles may differ)."""
    if "type" in official and ours.get("type") != official["type"]:
        raise CheckError(f"{where}: type {ours.get('type')!r}, official {official['type']!r}")
    if sorted(ours.get("required", [])) != sorted(official.get("required", [])):
        raise CheckError(
            f"{where}: required {sorted(ours.get('required', []))}, "
            f"official {sorted(official.get('required', []))}"
        )
    consts = lambda s: sorted(o.get("const") for o in s.get("oneOf", []))  # noqa: E731
    if consts(ours) != consts(official):
        raise CheckError(f"{where}: values {consts(ours)}, official {consts(official)}")
    ours_props = ours.get("properties", {})
    official_props = official.get("properties", {})
    if sorted(ours_props) != sorted(official_props):
        raise CheckError(
            f"{where}: properties {sorted(ours_props)}, official {sorted(official_props)}"
        )
    for name, prop in official_props.items():
        compare_layout(ours_props[name], prop, f"{where}.{name}")
    if "items" in official:
        compare_layout(ours.get("items", {}), official["items"], f"{where}[]")


def timestamps(value, path=""):
    """Every `timestamp` object in `value`, with its path."""
    if isinstance(value, dict):
        for key, item in value.items():
            if key == "timestamp" and isinstance(item, dict):
                yield f"{path}.{key}", item
            else:
                yield from timestamps(item, f"{path}.{key}")
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from timestamps(item, f"{path}[{i}]")


def first_error(validator_, value):
    """The first validation error of `value` as text, or None."""
    from jsonschema.exceptions import best_match

    error = best_match(validator_.iter_errors(value))
    if error is None:
        return None
    at = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)
    return f"at {at or '(root)'}: {error.message}"


def check(path, schema_dir, min_messages):
    """Checks the recording at `path`; returns the one-line report or raises CheckError."""
    from mcap.reader import make_reader

    official, source = load_official(schema_dir)
    validators = {}
    for name, schema in official.items():
        if schema.get("title") not in (None, name):
            raise CheckError(f"{source}: the {name} schema is titled {schema.get('title')!r}")
        validators[name] = (validator(schema), validator(strict(schema)))

    counts = {topic: 0 for topic in CHANNELS}
    entities = 0
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            raise CheckError("no summary section (was the recording finished?)")
        embedded = {}  # channel id -> validator of the file's own schema
        for channel_id, channel in summary.channels.items():
            if channel.topic not in CHANNELS:
                continue
            expected = CHANNELS[channel.topic]
            schema = summary.schemas.get(channel.schema_id)
            if schema is None or schema.name != expected:
                raise CheckError(
                    f"channel {channel.topic!r}: schema "
                    f"{schema.name if schema else None!r}, expected {expected!r}"
                )
            if schema.encoding != "jsonschema" or channel.message_encoding != "json":
                raise CheckError(
                    f"channel {channel.topic!r}: encodings {schema.encoding!r} / "
                    f"{channel.message_encoding!r}, expected 'jsonschema' / 'json'"
                )
            ours = json.loads(schema.data)
            compare_layout(ours, official[expected], f"{channel.topic} schema {expected}")
            embedded[channel_id] = validator(ours)
        missing = [t for t in CHANNELS if t not in {c.topic for c in summary.channels.values()}]
        if missing:
            raise CheckError(f"no channel {', '.join(missing)} (recorded without geometry?)")

        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.topic not in CHANNELS:
                continue
            where = f"{channel.topic!r} message {message.sequence} (log time {message.log_time} ns)"
            try:
                value = json.loads(message.data)
            except (ValueError, UnicodeDecodeError) as error:
                raise CheckError(f"{where}: not JSON: {error}")
            open_, closed = validators[schema.name]
            for what, v in (
                (f"the official {schema.name}", open_),
                (f"the official {schema.name} (no other properties)", closed),
                ("the schema in the file", embedded[channel.id]),
            ):
                error = first_error(v, value)
                if error is not None:
                    raise CheckError(f"{where}: does not validate against {what}: {error}")
            for at, stamp in timestamps(value):
                ns = stamp.get("sec", 0) * 1_000_000_000 + stamp.get("nsec", 0)
                if ns != message.log_time:
                    raise CheckError(f"{where}: {at} is {ns} ns, not the log time")
            if channel.topic == "/scene":
                entities += len(value["entities"])
            counts[channel.topic] += 1

    for topic, count in counts.items():
        if count < min_messages:
            raise CheckError(f"{topic}: {count} message(s), expected at least {min_messages}")
    return (
        f"{counts['/tf']} /tf and {counts['/scene']} /scene messages ({entities} entities) "
        f"valid against {source}"
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="the .mcap recording")
    parser.add_argument("schema_dir", help="the official schemas (see above)")
    parser.add_argument(
        "--min-messages",
        type=int,
        default=1,
        metavar="N",
        help="the least number of messages on each channel (default 1)",
    )
    args = parser.parse_args(argv)
    try:
        report = check(args.file, args.schema_dir, args.min_messages)
    except CheckError as error:
        print(f"check_foxglove: FAIL: {args.file}: {error}", file=sys.stderr)
        return 1
    except ImportError as error:
        print(f"check_foxglove: FAIL: cannot import a package: {error}", file=sys.stderr)
        return 1
    except Exception as error:  # a reader error: a malformed or truncated file
        print(
            f"check_foxglove: FAIL: {args.file}: {type(error).__name__}: {error}",
            file=sys.stderr,
        )
        return 1
    print(f"check_foxglove: OK: {args.file}: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
