#!/usr/bin/env python3
"""mountsim against MuJoCo on the same model: agreement first, then the cost per step.

    python compare.py [--mountsim target/release/mountsim] [--scene scenes/standard-periodic-3000rpm.json]
                      [--out target/mujoco] [--repeats 5] [--criterion]

1. mountsim runs the scene once with an MCAP recording and a CSV (the lumped chains come
   from the recording's metadata), and gives its `modes` and `steady` solutions.
2. The same model is built as MJCF (mjcf_model.py) and brought to its static balance by
   Newton's method on MuJoCo's own accelerations.
3. Agreement: the static sag of the engine, the natural frequencies of the linearised MuJoCo
   model (finite differences of its accelerations) against `mountsim modes`, and a run of
   the scene's duration in MuJoCo against mountsim's run: the transmitted RMS per mount and
   the order amplitudes, with `mountsim steady` beside them.
4. Speed, interleaved `--repeats` times in this one process: MuJoCo's step (its C loop
   `mj_step(m, d, nstep)`, its `rollout` with the rotor controls of every step, and a Python
   loop over `mj_step`, whose difference from the C loop is the Python overhead), against
   `mountsim run` at two durations (the difference over the difference in steps is its cost
   per step, without start-up). Each is timed in CPU time (user + system, of this process or
   of the child) and in wall time; on a shared machine the CPU time is the steadier. With
   `--criterion`, also mountsim's criterion benchmark of the same scene
   (`time_domain/standard_periodic_0.2s`, wall time, start-up included) in the middle of the
   session. Then MuJoCo's cost of the model stripped of parts, to show where its time goes,
   and with `--callgrind` the instructions per step of both, which no load changes.

Everything is single-threaded. It prints a report and writes it as JSON to OUT/results.json.
"""

import argparse
import csv
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import mujoco
import mujoco.rollout

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mjcf_model import LATERAL_TIE_RATIO, SceneModel, read_mcap_chains  # noqa: E402

ORDERS = (1.0, 2.0, 6.0)


def run_mountsim(binary, args):
    """Runs mountsim; returns (stdout, wall s)."""
    start = time.perf_counter()
    proc = subprocess.Popen([str(binary), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = proc.communicate()
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"mountsim {' '.join(args)} failed ({proc.returncode}):\n{err.decode()}")
    return out.decode(), wall


def timed_mountsim(binary, args):
    """Runs mountsim and returns (wall s, user + system CPU s of the child)."""
    start = time.perf_counter()
    pid = os.posix_spawn(str(binary), [str(binary), *args], os.environ,
                         file_actions=[(os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0)])
    _, status, usage = os.wait4(pid, 0)
    wall = time.perf_counter() - start
    if status != 0:
        raise SystemExit(f"mountsim {' '.join(args)} failed (status {status})")
    return wall, usage.ru_utime + usage.ru_stime


def forward_qacc(m, d, qpos):
    d.qpos[:] = qpos
    d.qvel[:] = 0.0
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    return d.qacc.copy()


def static_balance(m, d):
    """Newton's method on qacc(qpos) = 0 at rest, the Jacobian by central differences in the
    tangent space (mj_integratePos handles the free joints' quaternions)."""
    qpos = m.qpos0.copy()
    history = []
    for _ in range(10):
        qacc = forward_qacc(m, d, qpos)
        history.append(float(np.abs(qacc).max()))
        # Stop at rounding: when the residual no longer falls.
        if len(history) > 2 and history[-1] > 0.5 * history[-2]:
            break
        jac = tangent_jacobian(m, d, qpos, lambda q: forward_qacc(m, d, q))
        step = np.linalg.solve(jac, -qacc)
        mujoco.mj_integratePos(m, qpos, step, 1.0)
    return qpos, history


def tangent_jacobian(m, d, qpos, f, eps=1e-7):
    cols = []
    for j in range(m.nv):
        dq = np.zeros(m.nv)
        dq[j] = eps
        qp, qm = qpos.copy(), qpos.copy()
        mujoco.mj_integratePos(m, qp, dq, 1.0)
        mujoco.mj_integratePos(m, qm, dq, -1.0)
        cols.append((f(qp) - f(qm)) / (2 * eps))
    return np.stack(cols, axis=1)


def linear_modes(m, d, qpos):
    """Undamped natural frequencies of the model linearised at `qpos` (at rest), with the
    modal damping ratios phi^T C phi / (2 omega phi^T M phi), as `mountsim modes` gives them."""
    forward_qacc(m, d, qpos)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    dadq = tangent_jacobian(m, d, qpos, lambda q: forward_qacc(m, d, q))
    eps = 1e-6

    def qacc_v(v):
        d.qpos[:] = qpos
        d.qvel[:] = v
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    dadv = np.stack([(qacc_v(e * eps) - qacc_v(-e * eps)) / (2 * eps) for e in np.eye(m.nv)], axis=1)
    stiffness = -mass @ dadq
    damping = -mass @ dadv
    stiffness = 0.5 * (stiffness + stiffness.T)
    chol = np.linalg.cholesky(mass)
    linv = np.linalg.inv(chol)
    lam, y = np.linalg.eigh(linv @ stiffness @ linv.T)
    phi = linv.T @ y
    omega = np.sqrt(np.maximum(lam, 0.0))
    zeta = np.einsum("ij,ij->j", phi, damping @ phi) / (2 * omega * np.einsum("ij,ij->j", phi, mass @ phi))
    return omega / (2 * np.pi), zeta


def full_state(m, d):
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state, spec)
    return state


def simulate(model, m, d, qpos, steps, chunk=10_000):
    """Runs the MJCF model from rest at `qpos` with `rollout`, in chunks; returns the
    transmitted acceleration of every recorded step (every `record_every`), m/s^2."""
    d.qpos[:] = qpos
    d.qvel[:] = 0.0
    d.time = 0.0
    mujoco.mj_forward(m, d)
    state = full_state(m, d)
    recorded = []
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        ctrl = model.rotor_controls(n, done)
        states, sensors = mujoco.rollout.rollout(m, d, state, ctrl)
        recorded.append(model.transmitted(sensors[0]))
        state = states[0, -1]
        done += n
    return np.concatenate(recorded)[:: model.record_every]


def simulate_xfrc(model, m, d, qpos, steps):
    """The same run as `simulate` over `steps`, in a Python loop that applies the rotor forces
    as `xfrc_applied` on the engine instead of through the rotor actuators: the force turned
    by the engine's rotation at the step's start, and its moment about the centre of mass."""
    engine = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "engine")
    adr = m.jnt_qposadr[m.body_jntadr[engine]]
    com_local = m.body_ipos[engine].copy()
    sites = [m.actuator_trnid[i, 0] for i in range(model.n_rotor_controls)]
    gears = m.actuator_gear[:model.n_rotor_controls, :3].copy()
    points = np.array([m.site_pos[s] for s in sites])
    ctrl = model.rotor_controls(steps)
    rot = np.empty(9)
    d.qpos[:] = qpos
    d.qvel[:] = 0.0
    d.time = 0.0
    d.ctrl[:] = 0.0
    out = np.empty((steps, m.nsensordata))
    for i in range(steps):
        mujoco.mju_quat2Mat(rot, d.qpos[adr + 3:adr + 7])
        r = rot.reshape(3, 3)
        forces = ctrl[i, :model.n_rotor_controls, None] * gears
        f_world = r @ forces.sum(axis=0)
        torque = sum(np.cross(r @ (p - com_local), r @ f) for p, f in zip(points, forces))
        d.xfrc_applied[engine, :3] = f_world
        d.xfrc_applied[engine, 3:] = torque
        mujoco.mj_step(m, d)
        out[i] = d.sensordata
    return model.transmitted(out)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def order_amplitudes(t, x, omega, orders=ORDERS):
    """Amplitudes (peak) of each order in `x` over whole periods of the window, by least
    squares on a constant and a cosine and sine per order."""
    cols = [np.ones_like(t)]
    for n in orders:
        cols += [np.cos(n * omega * t), np.sin(n * omega * t)]
    coef, *_ = np.linalg.lstsq(np.stack(cols, axis=1), x, rcond=None)
    return [float(np.hypot(coef[1 + 2 * i], coef[2 + 2 * i])) for i in range(len(orders))]


class Clock:
    """Wall and CPU time (this process's, user + system) of a block, accumulated."""

    def __init__(self):
        self.wall = 0.0
        self.cpu = 0.0

    def __enter__(self):
        self._w, self._c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall += time.perf_counter() - self._w
        self.cpu += time.process_time() - self._c


def time_mujoco(model, m, d, qpos, steps):
    """MuJoCo's cost per step three ways, {name: (wall s, CPU s) per step}: its C loop
    `mj_step(m, d, nstep)` (the controls held: the cost does not depend on their values),
    `rollout` with the rotor controls of every step (its state and sensor outputs into
    buffers allocated once), and a Python loop that sets the controls and calls `mj_step`."""
    def rest():
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        d.time = 0.0
        d.ctrl[:] = model.rotor_controls(1)[0]
        mujoco.mj_forward(m, d)

    out = {}
    rest()
    with Clock() as c:
        mujoco.mj_step(m, d, nstep=steps)
    out["mujoco_c_loop"] = (c.wall / steps, c.cpu / steps)

    chunk = 10_000
    rest()
    state = full_state(m, d)
    ctrl = model.rotor_controls(chunk)
    states = np.empty((1, chunk, state.size))
    sensors = np.empty((1, chunk, m.nsensordata))
    c = Clock()
    done = 0
    while done < steps:
        with c:
            mujoco.rollout.rollout(m, d, state, ctrl, state=states, sensordata=sensors)
        state = states[0, -1].copy()
        done += chunk
    out["mujoco_rollout"] = (c.wall / done, c.cpu / done)

    n_py = min(steps, 50_000)
    ctrl_py = model.rotor_controls(n_py)
    rest()
    step = mujoco.mj_step
    with Clock() as c:
        for i in range(n_py):
            d.ctrl[:] = ctrl_py[i]
            step(m, d)
    out["mujoco_python_loop"] = (c.wall / n_py, c.cpu / n_py)
    return out


def cost_breakdown(xml, steps):
    """MuJoCo's C-loop cost per step of the model and of variants stripped of parts of it
    (not the same physics: only where the time goes), CPU s per step."""
    def strip(text, tags):
        return re.sub(r"<(%s)>.*?</\1>" % "|".join(tags), "", text, flags=re.S)

    def drop_lines(text, pattern):
        return "\n".join(line for line in text.splitlines() if not re.search(pattern, line))

    variants = {
        "full model": xml,
        "without the sensors": strip(xml, ["sensor"]),
        "without the rotor actuators": drop_lines(xml, r'<general name="rotor'),
        "without the ground-spring actuators": drop_lines(xml, r'<general name="ground'),
        "without the lateral-spring actuators": drop_lines(xml, r'<general name="\w+_(lat|tie)'),
        "without the chain-end actuators": drop_lines(xml, r'<general name="\w+_k\d'),
        "bodies and joints only": strip(xml, ["sensor", "actuator", "tendon"]),
    }
    out = {}
    for name, text in variants.items():
        m = mujoco.MjModel.from_xml_string(text)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        with Clock() as c:
            mujoco.mj_step(m, d, nstep=steps)
        out[name] = c.cpu / steps
    return out


CALLGRIND_STEP = """
import sys
import mujoco
m = mujoco.MjModel.from_binary_path(sys.argv[1])
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
mujoco.mj_step(m, d, nstep=int(sys.argv[2]))
"""


def callgrind_instructions(command):
    """Instructions the command executes under valgrind's callgrind."""
    proc = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *command],
                          capture_output=True, text=True)
    match = re.search(r"Collected : (\d+)", proc.stderr)
    if proc.returncode != 0 or not match:
        raise SystemExit(f"valgrind {' '.join(command)} failed:\n{proc.stderr[-2000:]}")
    return int(match.group(1))


def instructions_per_step(binary, scene, m, out, dt_s):
    """Instructions per step of both (callgrind; independent of the machine's load), from the
    difference of two runs of 1000 and 3000 steps. The MuJoCo model goes to valgrind as a
    compiled binary model: its XML parser misreads numbers under valgrind."""
    mjb = out / "standard-periodic.mjb"
    mujoco.mj_saveModel(m, str(mjb), None)
    script = out / "callgrind_step.py"
    script.write_text(CALLGRIND_STEP)
    mj = [callgrind_instructions([sys.executable, str(script), str(mjb), str(n)]) for n in (1000, 3000)]
    ms = [callgrind_instructions([str(binary), "run", str(scene), "--duration", repr(n * dt_s), "--quiet"])
          for n in (1000, 3000)]
    return {"mujoco": (mj[1] - mj[0]) / 2000, "mountsim": (ms[1] - ms[0]) / 2000}


def criterion_bench(repo):
    """mountsim's criterion benchmark of the standard periodic scene: s per step (the
    bench's 10,000 steps per iteration) from its median estimate."""
    proc = subprocess.run(
        ["cargo", "bench", "--features", "fuzzing", "--bench", "simulation", "--",
         "time_domain/standard_periodic_0.2s$"],
        cwd=repo, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"cargo bench failed:\n{proc.stderr[-3000:]}")
    match = re.search(r"standard_periodic_0\.2s\s+time:\s+\[([^\]]+)\]", proc.stdout)
    if not match:
        raise SystemExit(f"no criterion estimate in:\n{proc.stdout[-3000:]}")
    units = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    parts = match.group(1).split()
    low, mid, high = (float(parts[i]) * units[parts[i + 1]] for i in (0, 2, 4))
    return {"low_s_per_step": low / 1e4, "median_s_per_step": mid / 1e4, "high_s_per_step": high / 1e4}


def main():
    repo = Path(__file__).resolve().parents[2]
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--mountsim", default=repo / "target/release/mountsim", type=Path)
    p.add_argument("--scene", default=repo / "scenes/standard-periodic-3000rpm.json", type=Path)
    p.add_argument("--out", default=repo / "target/mujoco", type=Path)
    p.add_argument("--repeats", default=5, type=int)
    p.add_argument("--timing-steps", default=100_000, type=int, help="MuJoCo steps per timing")
    p.add_argument("--durations", default="0.5,2.5", help="the two mountsim run durations, s")
    p.add_argument("--criterion", action="store_true", help="also run mountsim's criterion bench")
    p.add_argument("--no-tie", action="store_true",
                   help="lateral springs measured in the receiver's frame (shows why the tie exists)")
    p.add_argument("--callgrind", action="store_true",
                   help="also count the instructions per step of both under valgrind (a few minutes)")
    p.add_argument("--serial", action="store_true",
                   help="each chain a serial kinematic chain with joint springs (slower in MuJoCo)")
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results = {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "mujoco": mujoco.__version__, "numpy": np.__version__, "python": platform.python_version(),
        "scene": str(args.scene.relative_to(repo) if args.scene.is_relative_to(repo) else args.scene),
    }
    version, _ = run_mountsim(args.mountsim, ["--version"])
    results["mountsim"] = version.strip()

    # 1. mountsim's run (with the recording that carries its chains), modes and steady state.
    mcap_path, csv_path = args.out / "mountsim.mcap", args.out / "mountsim.csv"
    summary, _ = run_mountsim(args.mountsim, ["run", str(args.scene), "--mcap", str(mcap_path),
                                             "--csv", str(csv_path), "--json", "--force", "--quiet"])
    summary = json.loads(summary)
    modes_out, _ = run_mountsim(args.mountsim, ["modes", str(args.scene), "--json"])
    modes_ms = json.loads(modes_out)
    chains, first_engine = read_mcap_chains(mcap_path)
    model = SceneModel(args.scene, chains, lateral_tie=not args.no_tie, serial=args.serial)
    steady_out, _ = run_mountsim(args.mountsim, ["steady", str(args.scene), "--rpm",
                                                 str(model.scene["speed"]["constant_rpm"]), "--json"])
    steady = json.loads(steady_out)
    (args.out / "standard-periodic.xml").write_text(model.xml)

    # 2. The MJCF model at its static balance.
    m = mujoco.MjModel.from_xml_string(model.xml)
    d = mujoco.MjData(m)
    qpos, newton = static_balance(m, d)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    engine_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "engine")
    sag_mj = float(d.xpos[engine_id][2] - m.body_pos[engine_id][2])
    sag_ms = float(first_engine["position_m"][2] - model.scene["engine"]["position_m"][2])
    results["model"] = {"nq": m.nq, "nv": m.nv, "nu": m.nu, "ntendon": m.ntendon, "nsensordata": m.nsensordata,
                        "integrator": "Euler (semi-implicit, no implicit damping)", "dt_s": m.opt.timestep,
                        "chains": "serial" if args.serial else "nodes on the world",
                        "lateral_tie": None if args.no_tie else {"ratio": LATERAL_TIE_RATIO,
                                                                 "mass_kg": model.lateral_tie_mass_kg}}
    results["static"] = {"newton_max_qacc": newton, "engine_sag_mujoco_m": sag_mj, "engine_sag_mountsim_m": sag_ms,
                         "relative_difference": abs(sag_mj - sag_ms) / abs(sag_ms)}

    # 3a. Natural frequencies.
    f_mj, z_mj = linear_modes(m, d, qpos)
    ms_modes = modes_ms["modes"]
    n_cmp = min(len(ms_modes), 24)
    pairs = []
    for i in range(n_cmp):
        f_ms = ms_modes[i]["frequency_hz"]
        pairs.append({"mountsim_hz": f_ms, "mujoco_hz": float(f_mj[i]),
                      "relative": float(f_mj[i] / f_ms - 1.0),
                      "mountsim_zeta": ms_modes[i].get("damping_ratio"), "mujoco_zeta": float(z_mj[i])})
    results["modes"] = {"pairs": pairs,
                        "max_relative_rigid_12": max(abs(x["relative"]) for x in pairs[:12]),
                        "max_relative_all": max(abs(x["relative"]) for x in pairs)}

    # 3b. The run: transmitted RMS per mount and order amplitudes.
    steps = int(round(model.duration_s / model.dt_s))
    acc_mj = simulate(model, m, d, qpos, steps)
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    t_ms = np.array([float(r["time_s"]) for r in rows])
    names = [mt["name"] for mt in model.mounts]
    acc_ms = np.array([[float(r[f"{n}.transmitted_m_s2"]) for n in names] for r in rows])
    t_mj = np.arange(acc_mj.shape[0]) * model.dt_s * model.record_every
    window_ms = t_ms >= model.metrics_from_s - 1e-12
    window_mj = t_mj >= model.metrics_from_s - 1e-12
    steady_point = steady["points"][0]
    steady_orders = {}
    for o in steady_point["orders"]:
        for mt in o["mounts"]:
            steady_orders[(mt["name"], round(o["frequency_hz"] / (model.omega_rad_s / (2 * np.pi)), 6))] = float(
                np.hypot(mt["transmitted_re_m_s2"], mt["transmitted_im_m_s2"]))
    steady_rms = {mt["name"]: mt["transmitted_rms_m_s2"] for mt in steady_point["mounts"]}
    per_mount = []
    for i, n in enumerate(names):
        a, b = rms(acc_ms[window_ms, i]), rms(acc_mj[window_mj, i])
        om = order_amplitudes(t_ms[window_ms], acc_ms[window_ms, i], model.omega_rad_s)
        oj = order_amplitudes(t_mj[window_mj], acc_mj[window_mj, i], model.omega_rad_s)
        per_mount.append({"mount": n, "rms_mountsim": a, "rms_mujoco": b, "relative": b / a - 1.0,
                          "rms_steady": steady_rms[n],
                          "orders": [{"order": o, "mountsim": x, "mujoco": y, "relative": y / x - 1.0,
                                      "steady": steady_orders[(n, o)]}
                                     for o, x, y in zip(ORDERS, om, oj)]})
    all_ms = float(np.sqrt(np.mean([x["rms_mountsim"] ** 2 for x in per_mount])))
    all_mj = float(np.sqrt(np.mean([x["rms_mujoco"] ** 2 for x in per_mount])))
    results["run"] = {"steps": steps, "window_from_s": model.metrics_from_s, "per_mount": per_mount,
                      "all_mounts_mountsim": all_ms, "all_mounts_mujoco": all_mj,
                      "all_mounts_relative": all_mj / all_ms - 1.0,
                      "mountsim_summary_all_mounts": summary["transmitted_rms_m_s2"]}

    # 3c. The rotor forces as xfrc_applied (a Python loop) against the rotor actuators.
    n_x = 5_000
    via_actuators = simulate(model, m, d, qpos, n_x)
    via_xfrc = simulate_xfrc(model, m, d, qpos, n_x)[:: model.record_every]
    results["xfrc_check"] = {"steps": n_x, "max_abs_difference_m_s2": float(np.abs(via_xfrc - via_actuators).max()),
                             "max_abs_m_s2": float(np.abs(via_actuators).max())}

    # 4. Speed, interleaved.
    d1, d2 = (float(x) for x in args.durations.split(","))
    ms_steps = [int(round(x / model.dt_s)) for x in (d1, d2)]
    timings = {k: [] for k in ("mujoco_c_loop", "mujoco_rollout", "mujoco_python_loop", "mountsim_run")}
    criterion = None
    for r in range(args.repeats):
        for k, v in time_mujoco(model, m, d, qpos, args.timing_steps).items():
            timings[k].append(v)
        w = [timed_mountsim(args.mountsim, ["run", str(args.scene), "--duration", str(dur), "--quiet"])
             for dur in (d1, d2)]
        n = ms_steps[1] - ms_steps[0]
        timings["mountsim_run"].append(((w[1][0] - w[0][0]) / n, (w[1][1] - w[0][1]) / n))
        if args.criterion and r == args.repeats // 2:
            criterion = criterion_bench(repo)
    speed = {}
    for k, v in timings.items():
        wall, cpu = [x[0] for x in v], [x[1] for x in v]
        speed[k] = {"wall_min_s": min(wall), "wall_median_s": statistics.median(wall),
                    "cpu_min_s": min(cpu), "cpu_median_s": statistics.median(cpu), "all_wall_cpu_s": v}
    speed["mountsim_criterion"] = criterion
    ms, mj = speed["mountsim_run"], speed["mujoco_c_loop"]
    speed["ratio"] = {"cpu_median": ms["cpu_median_s"] / mj["cpu_median_s"],
                      "cpu_min": ms["cpu_min_s"] / mj["cpu_min_s"],
                      "wall_median": ms["wall_median_s"] / mj["wall_median_s"],
                      "wall_min": ms["wall_min_s"] / mj["wall_min_s"]}
    if criterion:
        speed["ratio"]["criterion_over_c_loop_wall_median"] = criterion["median_s_per_step"] / mj["wall_median_s"]
    speed["mujoco_breakdown"] = cost_breakdown(model.xml, 20_000)
    if args.callgrind:
        ins = instructions_per_step(args.mountsim, args.scene, m, args.out, model.dt_s)
        speed["instructions_per_step"] = ins
        speed["ratio"]["instructions"] = ins["mountsim"] / ins["mujoco"]
    results["speed"] = speed
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    report(results)


def report(r):
    print(f"{r['date_utc']} UTC, {r['machine']}; MuJoCo {r['mujoco']}, {r['mountsim']}; {r['scene']}")
    mo = r["model"]
    print(f"MJCF: nq {mo['nq']}, nv {mo['nv']}, {mo['nu']} actuators, {mo['ntendon']} tendons; "
          f"{mo['integrator']}, dt {mo['dt_s']:g} s")
    s = r["static"]
    print(f"static sag of the engine: MuJoCo {s['engine_sag_mujoco_m']:.9e} m, mountsim {s['engine_sag_mountsim_m']:.9e} m"
          f" ({s['relative_difference']:.1e} relative)")
    print("natural frequencies (Hz): mountsim / MuJoCo / relative")
    for x in r["modes"]["pairs"]:
        print(f"  {x['mountsim_hz']:12.6f} {x['mujoco_hz']:12.6f} {x['relative']:+.2e}")
    print(f"  largest over the 12 rigid-body modes {r['modes']['max_relative_rigid_12']:.2e}, "
          f"over all {len(r['modes']['pairs'])} {r['modes']['max_relative_all']:.2e}")
    ru = r["run"]
    print(f"run of {ru['steps']} steps, transmitted acceleration from {ru['window_from_s']} s:")
    print("  mount          RMS mountsim  RMS MuJoCo    MuJoCo/mountsim-1  (steady solve's RMS)")
    for x in ru["per_mount"]:
        print(f"  {x['mount']:14s} {x['rms_mountsim']:.6e} {x['rms_mujoco']:.6e} {x['relative']:+.2e}"
              f"          ({x['rms_steady']:.6e})")
    print(f"  all mounts     {ru['all_mounts_mountsim']:.6e} {ru['all_mounts_mujoco']:.6e} {ru['all_mounts_relative']:+.2e}"
          f"          (mountsim's own summary {ru['mountsim_summary_all_mounts']:.6e})")
    print("  order amplitudes (peak, m/s^2; least squares over the window): mountsim, MuJoCo, rel, steady")
    for x in ru["per_mount"]:
        for o in x["orders"]:
            print(f"  {x['mount']:14s} order {o['order']:g}  {o['mountsim']:.6e} {o['mujoco']:.6e} {o['relative']:+.2e}"
                  f"  {o['steady']:.6e}")
    worst = max(abs(o["relative"]) for x in ru["per_mount"] for o in x["orders"])
    print(f"  largest relative difference: RMS {max(abs(x['relative']) for x in ru['per_mount']):.2e}, orders {worst:.2e}")
    x = r["xfrc_check"]
    print(f"rotor forces as xfrc_applied instead of actuators, {x['steps']} steps: largest difference "
          f"{x['max_abs_difference_m_s2']:.1e} m/s^2 (of {x['max_abs_m_s2']:.2e})")
    sp = r["speed"]
    print(f"cost per step, us (over {len(sp['mujoco_c_loop']['all_wall_cpu_s'])} interleaved repeats):")
    print("                         CPU min  CPU median   wall min  wall median")
    for k in ("mujoco_c_loop", "mujoco_rollout", "mujoco_python_loop", "mountsim_run"):
        x = sp[k]
        print(f"  {k:20s} {x['cpu_min_s'] * 1e6:9.3f} {x['cpu_median_s'] * 1e6:11.3f}"
              f" {x['wall_min_s'] * 1e6:10.3f} {x['wall_median_s'] * 1e6:12.3f}")
    if sp["mountsim_criterion"]:
        c = sp["mountsim_criterion"]
        print(f"  mountsim criterion (wall, start-up included): [{c['low_s_per_step'] * 1e6:.3f} "
              f"{c['median_s_per_step'] * 1e6:.3f} {c['high_s_per_step'] * 1e6:.3f}]")
    print("where MuJoCo's time goes (C loop, CPU us per step; the variants are not the same physics):")
    for k, v in sp["mujoco_breakdown"].items():
        print(f"  {k:40s} {v * 1e6:7.2f}")
    ra = sp["ratio"]
    print(f"mountsim / MuJoCo (C loop) per step: {ra['cpu_median']:.3f} (CPU, medians), {ra['cpu_min']:.3f} (CPU, minima), "
          f"{ra['wall_median']:.3f} (wall, medians)")
    if "instructions" in ra:
        ins = sp["instructions_per_step"]
        print(f"instructions per step (callgrind): mountsim {ins['mountsim']:.0f}, MuJoCo {ins['mujoco']:.0f}, "
              f"ratio {ra['instructions']:.3f}")
    if "criterion_over_c_loop_wall_median" in ra:
        print(f"criterion's mountsim / MuJoCo's C loop (wall): {ra['criterion_over_c_loop_wall_median']:.3f}")


if __name__ == "__main__":
    main()
