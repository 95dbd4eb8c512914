#!/usr/bin/env python3
"""Check a mountsim MCAP recording with the Python `mcap` reader (the one other tools use).

    python check_mcap.py FILE.mcap [--expect-mounts N] [--expect-topic TOPIC ...]

It checks that the file has a summary section with statistics; that every channel has a
JSON Schema ("jsonschema") whose data is a JSON object schema, and "json" messages; that
every message is a JSON object holding its schema's required fields, with time_s matching
its log time; that the message counts agree with the statistics; and that /engine/state and
at least N /mounts/<name>/transmitted channels exist, and every --expect-topic channel (such
as /snubbers/contacts) with at least one message. It prints one line,
"check_mcap: OK: ...", or "check_mcap: FAIL: ..." on stderr and exits with status 1.

Needs the `mcap` package (pip install mcap; it pulls zstandard and lz4 for the chunks).
"""

import argparse
import json
import sys
from collections import Counter


MAGIC = b"\x89MCAP0\r\n"


class CheckError(Exception):
    """A failed check, with the reason."""


def check(path, expect_mounts, expect_topics=()):
    """Checks the recording at `path`; returns the one-line report or raises CheckError."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        head = stream.read(len(MAGIC))
        if head != MAGIC:
            raise CheckError("not an MCAP file (no magic at the start)")
        stream.seek(-len(MAGIC), 2)
        if stream.read(len(MAGIC)) != MAGIC:
            raise CheckError("no MCAP magic at the end: truncated, or the writer was not finished")
        stream.seek(0)
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            raise CheckError("no summary section (was the recording finished?)")
        stats = summary.statistics
        if stats is None:
            raise CheckError("the summary has no statistics record")
        if not summary.channels:
            raise CheckError("no channels")

        required = {}  # channel id -> required field names
        for channel_id, channel in sorted(summary.channels.items()):
            where = f"channel {channel.topic!r}"
            if channel.message_encoding != "json":
                raise CheckError(
                    f"{where}: message encoding {channel.message_encoding!r}, expected 'json'"
                )
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise CheckError(f"{where}: no schema (schema id {channel.schema_id})")
            if schema.encoding != "jsonschema":
                raise CheckError(
                    f"{where}: schema {schema.name!r} encoding {schema.encoding!r}, "
                    "expected 'jsonschema'"
                )
            try:
                schema_json = json.loads(schema.data)
            except (ValueError, UnicodeDecodeError) as error:
                raise CheckError(f"{where}: schema {schema.name!r} is not JSON: {error}")
            if not isinstance(schema_json, dict) or schema_json.get("type") != "object":
                raise CheckError(f"{where}: schema {schema.name!r} is not of type object")
            required[channel_id] = list(schema_json.get("required", []))

        topics = sorted(c.topic for c in summary.channels.values())
        if "/engine/state" not in topics:
            raise CheckError(f"no /engine/state channel; channels: {', '.join(topics)}")
        transmitted = [
            t for t in topics if t.startswith("/mounts/") and t.endswith("/transmitted")
        ]
        if len(transmitted) < expect_mounts:
            raise CheckError(
                f"{len(transmitted)} /mounts/*/transmitted channel(s), expected at least "
                f"{expect_mounts}; channels: {', '.join(topics)}"
            )

        counts = Counter()
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            where = f"{channel.topic!r} message {message.sequence} (log time {message.log_time} ns)"
            try:
                value = json.loads(message.data)
            except (ValueError, UnicodeDecodeError) as error:
                raise CheckError(f"{where}: not JSON: {error}")
            if not isinstance(value, dict):
                raise CheckError(f"{where}: not a JSON object")
            missing = [f for f in required[channel.id] if f not in value]
            if missing:
                raise CheckError(f"{where}: missing field(s) {', '.join(missing)}")
            time_s = value.get("time_s")
            # The writer logs at round(time_s * 1e9) ns, in the same double arithmetic.
            if isinstance(time_s, (int, float)) and abs(time_s * 1e9 - message.log_time) > 0.5:
                raise CheckError(f"{where}: time_s = {time_s} s does not match the log time")
            counts[channel.id] += 1

        total = sum(counts.values())
        if total != stats.message_count:
            raise CheckError(
                f"read {total} messages, the statistics say {stats.message_count}"
            )
        for channel_id, expected in stats.channel_message_counts.items():
            if counts[channel_id] != expected:
                topic = summary.channels[channel_id].topic
                raise CheckError(
                    f"channel {topic!r}: read {counts[channel_id]} messages, "
                    f"the statistics say {expected}"
                )

        for topic in expect_topics:
            ids = [i for i, c in summary.channels.items() if c.topic == topic]
            if not ids or sum(counts[i] for i in ids) == 0:
                raise CheckError(f"no message on {topic!r}; channels: {', '.join(topics)}")

        status = "?"
        for metadata in reader.iter_metadata():
            if metadata.name == "run":
                status = metadata.metadata.get("status", "?")

    return (
        f"{len(summary.channels)} channels, {total} messages "
        f"({len(transmitted)} mounts, run {status})"
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="the .mcap recording")
    parser.add_argument(
        "--expect-mounts",
        type=int,
        default=1,
        metavar="N",
        help="the least number of /mounts/*/transmitted channels (default 1)",
    )
    parser.add_argument(
        "--expect-topic",
        action="append",
        default=[],
        metavar="TOPIC",
        help="a channel that must hold at least one message (repeatable), e.g. /snubbers/contacts",
    )
    args = parser.parse_args(argv)
    try:
        report = check(args.file, args.expect_mounts, args.expect_topic)
    except CheckError as error:
        print(f"check_mcap: FAIL: {args.file}: {error}", file=sys.stderr)
        return 1
    except ImportError as error:
        print(f"check_mcap: FAIL: cannot import the mcap package: {error}", file=sys.stderr)
        return 1
    except Exception as error:  # a reader error: a malformed or truncated file
        print(
            f"check_mcap: FAIL: {args.file}: {type(error).__name__}: {error}",
            file=sys.stderr,
        )
        return 1
    print(f"check_mcap: OK: {args.file}: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
