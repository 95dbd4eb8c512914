"""Reads mountsim's UFF dataset 58 files with pyuff (a reader mountsim did not write) and
compares them with the same command's --json output.

    check_uff.py frf FILE.uff FRF.json        # frf --uff / --json
    check_uff.py steady FILE.uff STEADY.json  # steady --rpm-range ... --uff / --json
    check_uff.py run FILE.uff RUN.json        # run --uff / --json
    check_uff.py orders FILE.uff ORDERS.json  # orders --uff / --json

frf: each curve's complex transmissibility (JSON `real`, `imaginary`) and its frequencies;
steady: each order's and mount's phasor (JSON `orders[k].mounts[i]`) and the speeds; orders: each
tracked cut's phasor (JSON `cuts[j].tracked[k]`, `re_m_s2` and `im_m_s2`) and its speeds; run:
each mount's transmitted acceleration RMS and peak and its dynamic bottom-force RMS over the
summary's window (its last `samples` samples), recomputed from the UFF time histories. All to
1e-9 relative (an unevenly spaced abscissa, written in the format's E13.5, to 5e-6); the function, abscissa and ordinate type codes and the entity names are checked
too. Exit 1 with the reason on any mismatch.
"""

import json
import sys

import numpy as np
import pyuff

RTOL = 1e-9
# An unevenly spaced abscissa is written value by value in E13.5, the format's own field:
# 6 significant digits, so half a unit in the 6th digit is the most it may differ.
ABSCISSA_E13_RTOL = 5e-6


def abscissa_rtol(d):
    return RTOL if int(d["abscissa_spacing"]) == 1 else ABSCISSA_E13_RTOL


def fail(message):
    print(f"check_uff: {message}", file=sys.stderr)
    sys.exit(1)


def close(name, got, want, rtol=RTOL):
    got = np.asarray(got)
    want = np.asarray(want)
    if got.shape != want.shape:
        fail(f"{name}: {got.shape} values, expected {want.shape}")
    scale = np.maximum(np.abs(want), 1e-300)
    err = np.max(np.abs(got - want) / scale) if want.size else 0.0
    if not err <= rtol:
        fail(f"{name}: relative error {err:.3e} above {rtol:g}")
    return float(err)


def expect(name, got, want):
    if got != want:
        fail(f"{name}: {got!r}, expected {want!r}")


def read(path):
    uff = pyuff.UFF(path)
    types = list(uff.get_set_types())
    if not types or any(t != 58 for t in types):
        fail(f"{path}: dataset types {types}, expected only 58")
    sets = uff.read_sets()
    return sets if isinstance(sets, list) else [sets]


def check_frf(sets, report):
    curves = report["curves"]
    expect("datasets", len(sets), len(curves))
    worst = 0.0
    for d, c in zip(sets, curves):
        expect("func_type", int(d["func_type"]), 5)
        expect("ord_data_type", int(d["ord_data_type"]), 6)
        expect("abscissa_spec_data_type", int(d["abscissa_spec_data_type"]), 18)
        expect("rsp_ent_name", d["rsp_ent_name"].strip(), c["mount"][:10])
        expect("rsp_node", int(d["rsp_node"]), 2)
        expect("ref_node", int(d["ref_node"]), 1)
        z = np.array([p["real"] + 1j * p["imaginary"] for p in c["points"]])
        f = np.array([p["frequency_hz"] for p in c["points"]])
        worst = max(worst, close(f"{c['label']} TR", d["data"], z))
        close(f"{c['label']} frequency", d["x"], f, abscissa_rtol(d))
    return worst


def check_steady(sets, report):
    points = report["points"]
    orders = [o["order"] for o in points[0]["orders"]]
    mounts = [m["name"] for m in points[0]["orders"][0]["mounts"]]
    expect("datasets", len(sets), len(orders) * len(mounts))
    rpm = np.array([p["rpm"] for p in points])
    worst = 0.0
    for k, order in enumerate(orders):
        for i, mount in enumerate(mounts):
            d = sets[k * len(mounts) + i]
            expect("func_type", int(d["func_type"]), 27)
            expect("ord_data_type", int(d["ord_data_type"]), 6)
            expect("abscissa_spec_data_type", int(d["abscissa_spec_data_type"]), 19)
            expect("ordinate_spec_data_type", int(d["ordinate_spec_data_type"]), 12)
            expect("rsp_ent_name", d["rsp_ent_name"].strip(), mount[:10])
            if f"order {order:g}" not in d["id1"] or mount not in d["id1"]:
                fail(f"id1 {d['id1']!r} does not name order {order} and mount {mount}")
            a = np.array(
                [
                    p["orders"][k]["mounts"][i]["transmitted_re_m_s2"]
                    + 1j * p["orders"][k]["mounts"][i]["transmitted_im_m_s2"]
                    for p in points
                ]
            )
            worst = max(worst, close(f"order {order} {mount}", d["data"], a))
            close("rpm", d["x"], rpm, abscissa_rtol(d))
    return worst


def check_orders(sets, report):
    cuts = report["cuts"]
    expect("datasets", len(sets), len(cuts))
    worst = 0.0
    for d, c in zip(sets, cuts):
        order, mount = c["order"], c["mount"]
        expect("func_type", int(d["func_type"]), 27)
        expect("ord_data_type", int(d["ord_data_type"]), 6)
        expect("abscissa_spec_data_type", int(d["abscissa_spec_data_type"]), 19)
        expect("ordinate_spec_data_type", int(d["ordinate_spec_data_type"]), 12)
        expect("rsp_ent_name", d["rsp_ent_name"].strip(), mount[:10])
        expect("rsp_node", int(d["rsp_node"]), 2)
        if f"order {order:g}" not in d["id1"] or mount not in d["id1"]:
            fail(f"id1 {d['id1']!r} does not name order {order} and mount {mount}")
        if c["scene"] not in d["id3"]:
            fail(f"id3 {d['id3']!r} does not name the scene {c['scene']}")
        a = np.array([p["re_m_s2"] + 1j * p["im_m_s2"] for p in c["tracked"]])
        rpm = np.array([p["rpm"] for p in c["tracked"]])
        label = f"{c['scene']} order {order} {mount}"
        worst = max(worst, close(label, d["data"], a))
        close(f"{label} rpm", d["x"], rpm, abscissa_rtol(d))
    return worst


def check_run(sets, summary):
    mounts = summary["mounts"]
    expect("datasets", len(sets), 2 * len(mounts))
    n = summary["samples"]
    worst = 0.0
    for i, m in enumerate(mounts):
        acc, force = sets[2 * i], sets[2 * i + 1]
        for d, ordinate in ((acc, 12), (force, 9)):
            expect("func_type", int(d["func_type"]), 1)
            expect("ord_data_type", int(d["ord_data_type"]), 4)
            expect("abscissa_spec_data_type", int(d["abscissa_spec_data_type"]), 17)
            expect("ordinate_spec_data_type", int(d["ordinate_spec_data_type"]), ordinate)
            expect("rsp_ent_name", d["rsp_ent_name"].strip(), m["name"][:10])
        a = np.asarray(acc["data"])[-n:]
        f = np.asarray(force["data"])[-n:]
        t = np.asarray(acc["x"])[-n:]
        close("window start", [t[0]], [summary["window_s"][0]], abscissa_rtol(acc))
        close("window end", [t[-1]], [summary["window_s"][1]], abscissa_rtol(acc))
        worst = max(worst, close(f"{m['name']} RMS", [np.sqrt(np.mean(a * a))],
                                 [m["transmitted_rms_m_s2"]]))
        worst = max(worst, close(f"{m['name']} peak", [np.max(np.abs(a))],
                                 [m["transmitted_peak_m_s2"]]))
        worst = max(worst, close(f"{m['name']} force RMS", [np.std(f)], [m["bottom_force_rms_n"]]))
    return worst


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("frf", "steady", "run", "orders"):
        fail("usage: check_uff.py frf|steady|run|orders FILE.uff REPORT.json")
    kind, path, report_path = sys.argv[1:]
    with open(report_path) as fh:
        report = json.load(fh)
    sets = read(path)
    checks = {"frf": check_frf, "steady": check_steady, "run": check_run, "orders": check_orders}
    worst = checks[kind](sets, report)
    spacing = sorted({"even" if int(d["abscissa_spacing"]) == 1 else "uneven" for d in sets})
    print(f"check_uff: {path}: {len(sets)} datasets of type 58 read by pyuff ({', '.join(spacing)} "
          f"abscissa), largest relative difference of the values from the JSON {worst:.2e}")


if __name__ == "__main__":
    main()
