"""The same model as a mountsim scene, written as MJCF for MuJoCo.

The scene file gives the bodies, the rotors, the mount placements, the receiver and the time
step; the lumped chains (node masses, spring rates, dashpots) come from the `chain/<mount>`
metadata records of a mountsim MCAP recording of the same scene, so that both simulators
integrate the very same numbers. docs/physics.md, sections 3, 4 and 6, describes the model.

How each part of mountsim's model is expressed in MuJoCo:

- Engine and receiver: bodies with a free joint each. Their mass, centre of mass and inertia
  include the chain end nodes bolted to them, as mountsim adds them (point masses at the
  attachment points, by the parallel-axis theorem).
- Chain interior nodes: one body each, a child of the world on a slide joint along the mount
  axis `d` (from the engine side to the receiver side), so that its joint coordinate is the
  node's displacement `u` along `d` from the unloaded state. Gravity acts on it.
- Springs between two interior nodes: fixed tendons `u_i - u_(i+1)` with the spring's
  stiffness, its dashpot as tendon damping, and a rest length of zero.
- The first and the last spring of a chain join a body's attachment point to a node: a
  `general` actuator with a site transmission from the attachment point to the node's site
  (`refsite`), whose length is `d . (p_site - p_node)` in the node's frame, which only
  translates and so stays aligned with the world. An affine bias `k l0 - k l - c dl/dt`
  makes it the spring and dashpot of mountsim, acting on the body at the attachment point
  along the fixed world axis `d`, as mountsim's chain end force does.
- Lateral springs: mountsim's acts along the fixed world directions normal to `d`, between
  the engine point and the receiver point, so the couple of the pair goes to the ground. A
  site transmission measured in the receiver's frame would hand that couple to the receiver
  instead: the rigid-body modes then move by up to 5.6 % and order 6 by up to 0.9 %
  (`compare.py --no-tie`). Each mount therefore has a small
  world-aligned body W on two slide joints normal to `d`: a spring joins the engine point to
  W, and W follows the receiver point through a tie `LATERAL_TIE_RATIO` times stiffer than
  the lateral spring. The two in series have exactly the lateral stiffness (the first spring
  is stiffened by `r / (r - 1)`), and W's mass is the least the explicit step resolves
  (`omega_W dt = LATERAL_TIE_OMEGA_DT`): about 1 g, carried laterally by the receiver.
- Ground springs and dashpots of the receiver: actuators from the receiver's ground point to
  a world site at its reference position, one per world axis.
- Rotors: actuators with a site transmission at the rotor's point on the engine, with the
  force directions (`e1`, `e2` of a rotating rotor, the direction of a reciprocating one) in
  the engine's frame, so they turn with the engine as mountsim's do. Their controls are the
  force components at each step's start time, computed from the crank angle (`rotor_controls`).
- Transmitted acceleration: a `framelinacc` sensor at each mount's receiver point, taken
  along `d`.
"""

import json
import math
from pathlib import Path

import numpy as np

# W's tie to the receiver point is this many times stiffer than the lateral spring.
LATERAL_TIE_RATIO = 100.0
# W's own angular frequency times the step: W's mass is the tie's stiffness times
# (dt / LATERAL_TIE_OMEGA_DT)^2, within the explicit step's limit of 2.
LATERAL_TIE_OMEGA_DT = 0.9


class UnsupportedScene(Exception):
    """A scene feature this MJCF translation does not cover."""


def read_mcap_chains(path):
    """The lumped chains from a mountsim MCAP recording: {mount: {node_masses_kg, ...}}, and
    the first /engine/state message (the run's starting state)."""
    from mcap.reader import make_reader

    chains = {}
    first_engine = None
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        for record in reader.iter_metadata():
            if record.name.startswith("chain/"):
                chains[record.name[len("chain/"):]] = {
                    key: json.loads(value) for key, value in record.metadata.items()
                }
        for _schema, _channel, message in reader.iter_messages(topics=["/engine/state"]):
            first_engine = json.loads(message.data)
            break
    return chains, first_engine


def box_inertia(mass_kg, size_m):
    a, b, c = size_m
    return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass_kg / 12.0


def body_inertia(spec):
    inertia = spec["inertia"]
    if "uniform_box" in inertia:
        return box_inertia(spec["mass_kg"], inertia["uniform_box"]["size_m"])
    return np.array(inertia["tensor"]["kg_m2"], dtype=float)


def with_point_masses(mass_kg, com_m, inertia_kg_m2, masses):
    """Mass, centre of mass and inertia about it of a body with point masses added
    (`masses`: [(kg, point)]), by the parallel-axis theorem."""
    total = mass_kg + sum(m for m, _ in masses)
    com = (np.asarray(com_m) * mass_kg + sum(m * np.asarray(p) for m, p in masses)) / total

    def steiner(m, r):
        return (np.eye(3) * r.dot(r) - np.outer(r, r)) * m

    inertia = inertia_kg_m2 + steiner(mass_kg, np.asarray(com_m) - com)
    for m, p in masses:
        inertia = inertia + steiner(m, np.asarray(p) - com)
    return total, com, inertia


def in_plane_pair(axis):
    """mountsim's (e1, e2) for a rotor axis: e1 from the next world axis after the dominant
    one, made normal to the axis; e2 = axis x e1."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    c = np.zeros(3)
    c[(int(np.argmax(np.abs(a))) + 1) % 3] = 1.0
    e1 = c - a * a.dot(c)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def fmt(v):
    return " ".join(repr(float(x)) for x in np.atleast_1d(v))


class SceneModel:
    """The scene's model in MuJoCo: the MJCF text and what is needed to drive and read it."""

    def __init__(self, scene_path, chains, lateral_tie=True, serial=False):
        scene_path = Path(scene_path)
        scene = json.loads(scene_path.read_text())
        self.scene = scene
        for key in ("torques",):
            if scene.get(key):
                raise UnsupportedScene(f"{scene_path}: {key}: not translated to MJCF")
        speed = scene["speed"]
        if set(speed) != {"constant_rpm"}:
            raise UnsupportedScene(f"{scene_path}: speed: only constant_rpm is translated")
        self.omega_rad_s = speed["constant_rpm"] * 2.0 * math.pi / 60.0
        self.theta0_rad = math.radians(scene.get("initial_crank_angle_deg", 0.0))
        receiver = scene["receiver"]
        if "body" not in receiver:
            raise UnsupportedScene(f"{scene_path}: receiver: only a receiver body is translated")
        rbody = receiver["body"]
        time = scene["time"]
        self.dt_s = time["dt_s"]
        if time.get("chain_substep_max_s", self.dt_s) < self.dt_s:
            raise UnsupportedScene(f"{scene_path}: time.chain_substep_max_s: chain sub-steps are not translated")
        self.duration_s = time["duration_s"]
        self.metrics_from_s = time["metrics_from_s"]
        self.record_every = int(round(1.0 / (time["record_rate_hz"] * self.dt_s)))
        gravity = np.array(scene.get("gravity_m_s2", [0.0, 0.0, -9.81]), dtype=float)
        self.gravity_m_s2 = gravity

        engine = scene["engine"]
        e_pos = np.array(engine.get("position_m", [0, 0, 0]), dtype=float)
        r_pos = np.array(rbody.get("position_m", [0, 0, 0]), dtype=float)
        e_points = engine["points_m"]
        r_points = rbody["points_m"]

        self.mounts = []
        self.lateral_tie_mass_kg = 0.0
        engine_extra, receiver_extra = [], []
        for placement in scene["mounts"]:
            name = placement["name"]
            chain = chains[name]
            masses = chain["node_masses_kg"]
            k = chain["stiffness_n_m"]
            c = chain["dashpots_n_s_m"]
            if len(masses) < 3:
                raise UnsupportedScene(f"{scene_path}: mounts.{name}: a chain without interior nodes is not translated")
            pe = np.array(e_points[placement["engine_point"]], dtype=float)
            pr = np.array(r_points[placement["receiver_point"]], dtype=float)
            top = e_pos + pe
            bottom = r_pos + pr
            span = bottom - top
            d = span / np.linalg.norm(span)
            engine_extra.append((masses[0], pe))
            receiver_extra.append((masses[-1], pr))
            self.mounts.append(
                dict(name=name, masses=masses, k=k, c=c, top=top, bottom=bottom, d=d,
                     engine_point=pe, receiver_point=pr,
                     lateral=placement.get("lateral_stiffness_n_m", 0.0))
            )

        e_mass, e_com, e_inertia = with_point_masses(
            engine["mass_kg"], engine.get("center_of_mass_m", [0, 0, 0]), body_inertia(engine), engine_extra)
        r_mass, r_com, r_inertia = with_point_masses(
            rbody["mass_kg"], rbody.get("center_of_mass_m", [0, 0, 0]), body_inertia(rbody), receiver_extra)
        self.engine_mass_kg = e_mass
        self.engine_com_world_m = e_pos + e_com

        def inertial(mass, com, inertia):
            i = inertia
            return (f'<inertial pos="{fmt(com)}" mass="{float(mass)!r}" '
                    f'fullinertia="{fmt([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])}"/>')

        world, tendons, actuators, sensors = [], [], [], []
        engine_sites, receiver_sites = [], []
        # Rotors first: their actuators are the first controls.
        self.rotors = []
        for ri, rotor in enumerate(scene.get("rotors", [])):
            kind = rotor["type"]
            site = f"rotor{ri}"
            engine_sites.append(f'<site name="{site}" pos="{fmt(rotor.get("point_m", [0, 0, 0]))}"/>')
            if kind == "rotating":
                e1, e2 = in_plane_pair(rotor["axis"])
                directions = [e1, e2]
            elif kind == "reciprocating":
                s = np.asarray(rotor["direction"], dtype=float)
                directions = [s / np.linalg.norm(s)]
            else:
                raise UnsupportedScene(f"{scene_path}: rotors[{ri}].type: {kind} is not translated")
            for j, g in enumerate(directions):
                actuators.append(f'<general name="{site}_{j}" site="{site}" gear="{fmt(g)} 0 0 0"/>')
            self.rotors.append(dict(kind=kind, u=rotor["unbalance_kg_m"], order=rotor["order"],
                                    phase=math.radians(rotor.get("phase_deg", 0.0))))
        self.n_rotor_controls = len(actuators)

        def spring(name, site, refsite, gear, k, l0, c):
            return (f'<general name="{name}" site="{site}" refsite="{refsite}" gear="{fmt(gear)} 0 0 0" '
                    f'gainprm="0" biastype="affine" biasprm="{fmt([k * l0, -k, -c])}"/>')

        for m in self.mounts:
            name, d, n = m["name"], m["d"], len(m["masses"]) - 1
            length = np.linalg.norm(m["bottom"] - m["top"])
            engine_sites.append(f'<site name="{name}_top" pos="{fmt(m["engine_point"])}"/>')
            receiver_sites.append(f'<site name="{name}_bottom" pos="{fmt(m["receiver_point"])}"/>')
            node_pos = [m["top"] + d * length * i / n for i in range(n + 1)]
            k, c = m["k"], m["c"]
            if serial:
                # Each node a child of the previous: joint i + 1 is u_(i+1) - u_i, and spring i
                # its joint spring.
                nested = []
                for i in range(1, n):
                    offset = node_pos[i] - (node_pos[i - 1] if i > 1 else 0.0)
                    spring_attrs = (f' stiffness="{k[i - 1]!r}" damping="{c[i - 1]!r}" springref="0"'
                                    if i > 1 else "")
                    nested.append(
                        f'<body name="{name}_n{i}" pos="{fmt(offset)}">'
                        f'<joint name="{name}_u{i}" type="slide" axis="{fmt(d)}"{spring_attrs}/>'
                        f'<inertial pos="0 0 0" mass="{m["masses"][i]!r}" diaginertia="1e-9 1e-9 1e-9"/>'
                        f'<site name="{name}_s{i}"/>')
                world.append("".join(nested) + "</body>" * (n - 1))
            else:
                for i in range(1, n):
                    world.append(
                        f'<body name="{name}_n{i}" pos="{fmt(node_pos[i])}">'
                        f'<joint name="{name}_u{i}" type="slide" axis="{fmt(d)}"/>'
                        f'<inertial pos="0 0 0" mass="{m["masses"][i]!r}" diaginertia="1e-9 1e-9 1e-9"/>'
                        f'<site name="{name}_s{i}"/></body>')
                for i in range(1, n - 1):
                    tendons.append(
                        f'<fixed name="{name}_k{i}" stiffness="{k[i]!r}" damping="{c[i]!r}" springlength="0">'
                        f'<joint joint="{name}_u{i}" coef="1"/><joint joint="{name}_u{i + 1}" coef="-1"/></fixed>')
            actuators.append(spring(f"{name}_k0", f"{name}_top", f"{name}_s1", d, k[0],
                                    d.dot(node_pos[0] - node_pos[1]), c[0]))
            actuators.append(spring(f"{name}_k{n - 1}", f"{name}_bottom", f"{name}_s{n - 1}", d, k[n - 1],
                                    d.dot(node_pos[n] - node_pos[n - 1]), c[n - 1]))
            # Two unit vectors normal to d, for the lateral spring.
            a1, a2 = in_plane_pair(d)
            if m["lateral"] > 0.0:
                if lateral_tie:
                    tie = m["lateral"] * LATERAL_TIE_RATIO
                    tie_mass = tie * (self.dt_s / LATERAL_TIE_OMEGA_DT) ** 2
                    self.lateral_tie_mass_kg = tie_mass
                    lateral = m["lateral"] * LATERAL_TIE_RATIO / (LATERAL_TIE_RATIO - 1.0)
                    world.append(
                        f'<body name="{name}_w" pos="{fmt(m["top"])}">'
                        f'<joint name="{name}_w1" type="slide" axis="{fmt(a1)}"/>'
                        f'<joint name="{name}_w2" type="slide" axis="{fmt(a2)}"/>'
                        f'<inertial pos="0 0 0" mass="{tie_mass!r}" diaginertia="1e-9 1e-9 1e-9"/>'
                        f'<site name="{name}_w"/></body>')
                    for j, a in enumerate((a1, a2)):
                        actuators.append(spring(f"{name}_lat{j}", f"{name}_top", f"{name}_w", a,
                                                lateral, 0.0, 0.0))
                        actuators.append(spring(f"{name}_tie{j}", f"{name}_bottom", f"{name}_w", a,
                                                tie, 0.0, 0.0))
                else:
                    # The lateral spring measured in the receiver's frame (for comparison only).
                    for j, a in enumerate((a1, a2)):
                        actuators.append(spring(f"{name}_lat{j}", f"{name}_top", f"{name}_bottom", a,
                                                m["lateral"], 0.0, 0.0))
            sensors.append(f'<framelinacc name="{name}_acc" objtype="site" objname="{name}_bottom"/>')

        for gi, g in enumerate(rbody.get("ground", [])):
            p = np.array(g["point_m"], dtype=float)
            receiver_sites.append(f'<site name="ground{gi}" pos="{fmt(p)}"/>')
            world.append(f'<site name="ground{gi}_ref" pos="{fmt(r_pos + p)}"/>')
            damping = g.get("damping_n_s_m", [0.0, 0.0, 0.0])
            for j in range(3):
                if g["stiffness_n_m"][j] > 0.0 or damping[j] > 0.0:
                    axis = np.eye(3)[j]
                    actuators.append(spring(f"ground{gi}_{'xyz'[j]}", f"ground{gi}", f"ground{gi}_ref", axis,
                                            g["stiffness_n_m"][j], 0.0, damping[j]))

        self.n_controls = len(actuators)
        self.xml = "\n".join([
            '<mujoco model="mountsim scene">',
            '  <compiler angle="radian" autolimits="true"/>',
            f'  <option timestep="{self.dt_s!r}" integrator="Euler" gravity="{fmt(gravity)}">',
            '    <flag contact="disable" eulerdamp="disable"/>',
            '  </option>',
            '  <worldbody>',
            f'    <body name="engine" pos="{fmt(e_pos)}"><freejoint name="engine"/>{inertial(e_mass, e_com, e_inertia)}',
            *("      " + s for s in engine_sites),
            '    </body>',
            f'    <body name="receiver" pos="{fmt(r_pos)}"><freejoint name="receiver"/>{inertial(r_mass, r_com, r_inertia)}',
            *("      " + s for s in receiver_sites),
            '    </body>',
            *("    " + w for w in world),
            '  </worldbody>',
            '  <tendon>', *("    " + t for t in tendons), '  </tendon>',
            '  <actuator>', *("    " + a for a in actuators), '  </actuator>',
            '  <sensor>', *("    " + s for s in sensors), '  </sensor>',
            '</mujoco>',
        ])

    def rotor_controls(self, steps, start_step=0):
        """The rotor actuators' controls for steps [start_step, start_step + steps): the force
        components at each step's start time, at the scene's constant speed, N."""
        t = (start_step + np.arange(steps)) * self.dt_s
        theta = self.theta0_rad + self.omega_rad_s * t
        columns = []
        for r in self.rotors:
            psi = r["order"] * theta + r["phase"]
            amplitude = r["u"] * (r["order"] * self.omega_rad_s) ** 2
            if r["kind"] == "rotating":
                columns += [amplitude * np.cos(psi), amplitude * np.sin(psi)]
            else:
                columns.append(amplitude * np.cos(psi))
        ctrl = np.zeros((steps, self.n_controls))
        ctrl[:, :self.n_rotor_controls] = np.stack(columns, axis=1)
        return ctrl

    def transmitted(self, sensordata):
        """Each mount's transmitted acceleration along its axis from the framelinacc sensors
        (rows: steps), m/s^2. The sensor reads the acceleration less gravity (it reads -g at
        rest), so gravity is added back."""
        return np.stack([(sensordata[:, 3 * i:3 * i + 3] + self.gravity_m_s2) @ m["d"]
                         for i, m in enumerate(self.mounts)], axis=1)
