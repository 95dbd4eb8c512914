#!/usr/bin/env python3
"""Check `mountsim run --csv/--parquet/--wav` against the MCAP recording of the same run,
with readers mountsim did not write (pandas, pyarrow, Python's `wave`, the `mcap` package).

    python check_columnar.py RUN.mcap [--csv RUN.csv] [--parquet RUN.parquet]
                             [--wav RUN.wav --wav-mount NAME]

- CSV and Parquet: the columns are time_s, crank_angle_rad, rpm, MOUNT.transmitted_m_s2 and
  MOUNT.bottom_force_n per mount, engine.acceleration_{x,y,z}_m_s2 and, with a receiver
  body, receiver.acceleration_{x,y,z}_m_s2; one row per MCAP sample, every value equal to
  the MCAP's (both keep the f64 exactly: the MCAP's JSON and the CSV print round-trip
  decimals, Parquet stores doubles). The Parquet metadata says the run completed.
- WAV: mono 16-bit PCM at a standard rate; the INFO comment gives the full scale, and the
  samples times it are the MCAP's transmitted acceleration of the mount, linearly
  interpolated at the WAV's instants (numpy), within half a quantisation step.

It prints the file sizes and the read times (wall clock and the process's CPU time) of each
format against the MCAP's (a report, not a check), then one line "check_columnar: OK: ..." or "check_columnar: FAIL: ..." on
stderr with status 1.
"""

import argparse
import json
import os
import sys
import time
import wave


def clock():
    """Wall-clock and CPU time of the process now, s."""
    return time.perf_counter(), time.process_time()


def since(t0):
    """Wall-clock and CPU time since `t0` (from `clock`), s. The CPU time (all threads of
    the process) is the steadier figure on a loaded machine."""
    wall, cpu = clock()
    return wall - t0[0], cpu - t0[1]


class CheckError(Exception):
    """A failed check, with the reason."""


def read_mcap(path):
    """The MCAP's samples as columns named like the table's, and its mount names."""
    from mcap.reader import make_reader

    columns = {}
    mounts = []
    receiver = False
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        for _schema, channel, message in reader.iter_messages():
            topic = channel.topic
            if topic == "/rotors":
                d = json.loads(message.data)
                columns.setdefault("time_s", []).append(d["time_s"])
                columns.setdefault("crank_angle_rad", []).append(d["crank_angle_rad"])
                columns.setdefault("rpm", []).append(d["rpm"])
            elif topic in ("/engine/state", "/receiver/state"):
                body = topic.split("/")[1]
                receiver |= body == "receiver"
                d = json.loads(message.data)
                for axis, v in zip("xyz", d["linear_acceleration_m_s2"]):
                    columns.setdefault(f"{body}.acceleration_{axis}_m_s2", []).append(v)
            elif topic.startswith("/mounts/") and topic.endswith("/transmitted"):
                name = topic[len("/mounts/") : -len("/transmitted")]
                if name not in mounts:
                    mounts.append(name)
                d = json.loads(message.data)
                columns.setdefault(f"{name}.transmitted_m_s2", []).append(
                    d["transmitted_acceleration_m_s2"]
                )
                columns.setdefault(f"{name}.bottom_force_n", []).append(d["bottom_force_n"])
    names = ["time_s", "crank_angle_rad", "rpm"]
    for m in mounts:
        names += [f"{m}.transmitted_m_s2", f"{m}.bottom_force_n"]
    for body in ["engine", "receiver"] if receiver else ["engine"]:
        names += [f"{body}.acceleration_{a}_m_s2" for a in "xyz"]
    return names, columns, mounts


def read_mcap_two_topics(path):
    """The read that the MCAP needs for two time series (one mount's channel and /rotors):
    decode every message of those topics."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        reader = make_reader(stream)
        topics = None
        summary = reader.get_summary()
        mounts = [c.topic for c in summary.channels.values() if c.topic.endswith("/transmitted")]
        topics = [sorted(mounts)[0], "/rotors"]
        n = 0
        for _s, _c, message in reader.iter_messages(topics=topics):
            json.loads(message.data)
            n += 1
    return n


def compare_table(label, names, got_columns, got, expected):
    if list(got_columns) != names:
        raise CheckError(f"{label}: columns {list(got_columns)}, expected {names}")
    for name in names:
        a = got[name]
        b = expected[name]
        if len(a) != len(b):
            raise CheckError(f"{label}: {name}: {len(a)} rows, the MCAP has {len(b)}")
        bad = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        if bad:
            i = bad[0]
            raise CheckError(
                f"{label}: {name}: {len(bad)} values differ from the MCAP, first at row {i}: "
                f"{a[i]!r} against {b[i]!r}"
            )


def check_wav(path, expected, mount, timings):
    import numpy as np

    t0 = clock()
    with wave.open(path, "rb") as w:
        channels, width, rate, frames = (
            w.getnchannels(),
            w.getsampwidth(),
            w.getframerate(),
            w.getnframes(),
        )
        raw = w.readframes(frames)
    timings["wav"] = since(t0)
    if channels != 1 or width != 2:
        raise CheckError(f"{path}: {channels} channels of {8 * width} bits, expected mono 16-bit")
    if rate not in (8000, 11025, 16000, 22050, 32000, 44100, 48000, 96000):
        raise CheckError(f"{path}: {rate} Hz is not a standard audio rate")
    # The INFO comment, read from the RIFF chunks directly.
    data = open(path, "rb").read()
    if data[:4] != b"RIFF" or int.from_bytes(data[4:8], "little") + 8 != len(data):
        raise CheckError(f"{path}: the RIFF size does not cover the file")
    at = data.find(b"LIST")
    if at < 0 or data[at + 8 : at + 12] != b"INFO":
        raise CheckError(f"{path}: no LIST/INFO chunk")
    comment = None
    pos, end = at + 12, at + 8 + int.from_bytes(data[at + 4 : at + 8], "little")
    while pos < end:
        cid, size = data[pos : pos + 4], int.from_bytes(data[pos + 4 : pos + 8], "little")
        text = data[pos + 8 : pos + 8 + size].rstrip(b"\0").decode()
        if cid == b"ICMT":
            comment = text
        pos += 8 + size + (size % 2)
    if comment is None:
        raise CheckError(f"{path}: no ICMT comment in the INFO chunk")
    fields = dict(
        part.split("=", 1) for part in (p.strip() for p in comment.split(";")) if "=" in part
    )
    full_scale = float(fields["full_scale_m_s2"])
    if fields.get("mount") != mount:
        raise CheckError(f"{path}: the comment names mount {fields.get('mount')!r}, not {mount!r}")
    samples = np.frombuffer(raw, dtype="<i2").astype(float) / 32767.0 * full_scale
    t = np.asarray(expected["time_s"])
    a = np.asarray(expected[f"{mount}.transmitted_m_s2"])
    dt = t[1] - t[0]
    instants = (t[0] + np.arange(frames) / rate) if abs(1.0 / dt - rate) > 1e-6 else t[:frames]
    if instants[-1] > t[-1] + 1e-9 or frames < len(t) * rate * dt * 0.999 - 1:
        raise CheckError(f"{path}: {frames} frames do not span the run's {t[-1] - t[0]} s")
    want = np.interp(instants, t, a)
    step = full_scale / 32767.0
    err = np.max(np.abs(samples - want))
    if err > 0.5 * step * (1 + 1e-6) + 1e-12 * full_scale:
        raise CheckError(
            f"{path}: the samples differ from the MCAP by up to {err:.3e} m/s^2, more than half "
            f"a quantisation step ({0.5 * step:.3e})"
        )
    if abs(np.max(np.abs(want)) - full_scale) > 1e-9 * full_scale and abs(
        np.max(np.abs(samples)) - full_scale
    ) > step:
        raise CheckError(f"{path}: not normalised: peak {np.max(np.abs(samples))}, scale {full_scale}")
    return f"wav {frames} frames at {rate} Hz, full scale {full_scale:.4e} m/s^2, max error {err:.2e}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("mcap")
    p.add_argument("--csv")
    p.add_argument("--parquet")
    p.add_argument("--wav")
    p.add_argument("--wav-mount")
    args = p.parse_args()
    try:
        # Imported before any timing: the read times below are the reads alone.
        import mcap.reader  # noqa: F401
        import pandas as pd
        import pyarrow.parquet as pq

        timings = {}
        t0 = clock()
        read_mcap_two_topics(args.mcap)
        timings["mcap (two topics)"] = since(t0)
        t0 = clock()
        names, expected, mounts = read_mcap(args.mcap)
        timings["mcap (every sample column)"] = since(t0)
        if not mounts:
            raise CheckError(f"{args.mcap}: no /mounts/<name>/transmitted channel")
        done = []
        if args.parquet:
            t0 = clock()
            table = pq.read_table(args.parquet)
            timings["parquet (pyarrow, all columns)"] = since(t0)
            file_meta = pq.ParquetFile(args.parquet).metadata.metadata or {}
            meta = {k.decode(): v.decode() for k, v in file_meta.items()}
            if meta.get("mountsim.status") != "completed":
                raise CheckError(f"{args.parquet}: mountsim.status is {meta.get('mountsim.status')!r}")
            compare_table(
                args.parquet,
                names,
                table.column_names,
                {n: table.column(n).to_pylist() for n in table.column_names},
                expected,
            )
            t0 = clock()
            frame = pd.read_parquet(args.parquet, columns=[names[3], "rpm"])
            timings["parquet (pandas, two columns)"] = since(t0)
            if frame.shape != (len(expected["time_s"]), 2):
                raise CheckError(f"{args.parquet}: pandas reads {frame.shape}")
            done.append(f"parquet {table.num_rows} rows x {table.num_columns} columns equal")
        if args.csv:
            t0 = clock()
            frame = pd.read_csv(args.csv, float_precision="round_trip")
            timings["csv (pandas, all columns)"] = since(t0)
            compare_table(
                args.csv,
                names,
                frame.columns,
                {n: frame[n].tolist() for n in frame.columns},
                expected,
            )
            done.append(f"csv {len(frame)} rows x {len(frame.columns)} columns equal")
        if args.wav:
            done.append(check_wav(args.wav, expected, args.wav_mount or mounts[0], timings))
        for path in [args.mcap, args.csv, args.parquet, args.wav]:
            if path:
                print(f"size {os.path.getsize(path) / 1e6:10.3f} MB  {path}")
        for what, (wall, cpu) in timings.items():
            print(f"read {wall:10.4f} s wall {cpu:10.4f} s CPU   {what}")
        print(f"check_columnar: OK: {'; '.join(done)} (against {args.mcap})", file=sys.stderr)
    except (CheckError, KeyError, ValueError, OSError) as e:
        print(f"check_columnar: FAIL: {e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
