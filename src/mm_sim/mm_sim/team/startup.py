"""The start-up of a team run, built once: everything the first macro step starts from.

:func:`build_startup` does the expensive, deterministic part of a run's start:

1. The object is placed at its scenario pose (world), each robot at its initial platform pose.
2. Each arm is solved (inverse kinematics, platform held) to put its end effector on its grasp point with
   the grasp orientation; an unreachable grasp (or lifted grasp) is a scenario error naming the key.
3. The object's static problem is solved with the grasps held at those frames (FE Newton), which gives
   the deformed shape and every grasp's static wrench G_k; a start no run should begin from is refused
   (:func:`check_static_start`).
4. Per robot the static stability report (η̇ = 0, the holding efforts, W_k = −G_k) and from it the wheel
   normal-force floor N_min = ``n_min_fraction`` × static normal force [N] — the one N_min of the run: the
   controller's distribution QP (also after a resume) and the stability monitor both use it.
5. A carry task's controller model: the Guyan condensation at the grasps (M0, C0, K0 and the condensed
   weight, eq. 23), each robot's task frame, and the object's stress model (``StressSensitivity``).

The result, a :class:`Startup`, is plain arrays and numbers: :meth:`Startup.save` writes it to a run
directory as ``startup.json`` (structure, scalars, a digest of the input files) + ``startup.npz``
(arrays; read with ``allow_pickle=False``), and :func:`load_startup` reads it back bit for bit.  ``mm launch``
builds it once and every node of the graph loads it and builds only its own part
(``mm_sim.team.assembly``); a node started by hand with only the scenario builds it itself — the same
function, the same numbers.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from mm_dynamics.errors import ConfigError

from ..scenario import Scenario

FORMAT = 1
JSON_NAME, NPZ_NAME = "startup.json", "startup.npz"
STATIC_MOVE_FRACTION = 0.05   # the static start may move the object by at most this share of its size
_REPORT_SCALARS = ("friction_utilization", "min_normal", "normal_margin", "force_angle", "zmp_margin")
_STATE_ARRAYS = ("x", "v", "a", "R", "w", "al", "g", "a_prev", "inertia")
_FRAME_ARRAYS = ("r_grasp", "R_grasp", "axle_in_F", "q_arm0", "u_max")


def rpy_matrix(rpy) -> np.ndarray:
    """world ← frame rotation of roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll), URDF convention)."""
    import pinocchio as pin

    return pin.rpy.rpyToMatrix(*[float(a) for a in rpy])


@dataclass
class RobotStart:
    """One robot's start: grasp configuration q (seed coordinates) and η [SI], the lifted grasp's
    configuration (lift and carry tasks; = q for a hold), the grasp orientation (world ← end effector), the
    static wrench G of the object's grasp (on the object, world axes) [N, N m], the efforts at t = 0 [N m],
    the static stability report, N_min and the QP's floor n_floor = N_min + cushion × static normal [N];
    a carry's task frame (``mm_controller.team_control.RobotTaskFrame`` without the model) and the grasp's
    pose at the start (p_ref [m], R_ref)."""

    name: str
    grasp: str
    q: np.ndarray
    eta: np.ndarray
    q_lift: np.ndarray
    R_grasp: np.ndarray
    G0: np.ndarray
    u0: np.ndarray
    static: object                      # mm_controller.stability.StabilityReport
    n_min: np.ndarray
    n_floor: np.ndarray
    frame: dict | None = None           # carry: RobotTaskFrame fields (arrays and numbers)
    p_ref: np.ndarray | None = None
    R_ref: np.ndarray | None = None

    @property
    def layout(self) -> dict:
        """Sizes of the robot's lock-step records: seed coordinates, reduced speeds, efforts."""
        return {"n_q": int(self.q.size), "n_eta": int(self.eta.size), "n_u": int(self.u0.size)}


@dataclass
class Startup:
    """See the module docstring.  ``s0``: the object's static state (``mm_object_fem.dynamics.ObjectState``);
    ``carry``: {"M0", "C0", "K0", "f_g"} (grasp order = robot order) for a carry task, else None; ``stress``:
    {"L", "s_ref", "G_ref"} of the stress model, or None (no von Mises limit or no carry)."""

    scenario: Scenario
    digest: str
    scheme: str
    lossless: bool
    object_tol: float
    substeps: int
    control_every: int
    robots: list[RobotStart]
    object_state: object                # ObjectState, or its arrays as loaded (made one on first use of s0)
    n_elements: int
    carry: dict | None = None
    stress: dict | None = None
    source: Path | None = field(default=None, compare=False)   # the startup.json it was loaded from

    @property
    def s0(self):
        """The object's static state (``mm_object_fem.dynamics.ObjectState``; a loaded start-up builds it on first
        use, so that a robot's node never imports the FE integrator)."""
        if isinstance(self.object_state, dict):
            from mm_object_fem.dynamics import GraspMotion, ObjectState

            raw = self.object_state
            frames = {g: GraspMotion(*f) for g, f in raw["frames"].items()}
            self.object_state = ObjectState(raw["t"], **raw["arrays"], frames=frames)
        return self.object_state

    def robot(self, name: str) -> RobotStart:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def grasps(self) -> tuple[str, ...]:
        return tuple(r.grasp for r in self.robots)

    def save(self, run_dir: Path | str) -> Path:
        """Write ``startup.json`` + ``startup.npz`` into ``run_dir``; returns the JSON's path."""
        out = Path(run_dir)
        out.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {}
        robots = []
        for r in self.robots:
            for key in ("q", "eta", "q_lift", "R_grasp", "G0", "u0", "n_min", "n_floor"):
                arrays[f"robot.{r.name}.{key}"] = getattr(r, key)
            for key in ("normal", "tangential", "zmp"):
                arrays[f"robot.{r.name}.static.{key}"] = getattr(r.static, key)
            entry = {"name": r.name, "grasp": r.grasp, "layout": r.layout,
                     "static": {"level": int(r.static.level), "messages": list(r.static.messages),
                                **{k: float(getattr(r.static, k)) for k in _REPORT_SCALARS}},
                     "n_min_N": r.n_min.tolist()}
            if r.frame is not None:
                for key in _FRAME_ARRAYS:
                    arrays[f"robot.{r.name}.frame.{key}"] = r.frame[key]
                arrays[f"robot.{r.name}.p_ref"], arrays[f"robot.{r.name}.R_ref"] = r.p_ref, r.R_ref
                entry["frame"] = {"axle_in_v": r.frame["axle_in_v"], "wheelbase": r.frame["wheelbase"],
                                  "wheel_y": list(r.frame["wheel_y"])}
            robots.append(entry)
        s0 = self.s0
        state = [k for k in _STATE_ARRAYS if getattr(s0, k) is not None]
        for k in state:
            arrays[f"object.{k}"] = getattr(s0, k)
        for g, f in s0.frames.items():
            for k in ("p", "Rg", "v", "w", "a", "al"):
                arrays[f"object.frame.{g}.{k}"] = getattr(f, k)
        for part in ("carry", "stress"):
            for k, v in (getattr(self, part) or {}).items():
                arrays[f"{part}.{k}"] = v
        meta = {"format": FORMAT, "scenario": str(self.scenario.source), "digest": self.digest,
                "scheme": self.scheme, "lossless": self.lossless, "object_tol": self.object_tol,
                "substeps": self.substeps, "control_every": self.control_every, "robots": robots,
                "object": {"t": s0.t, "state": state, "frames": list(s0.frames), "n_elements": self.n_elements},
                "carry": self.carry is not None, "stress": self.stress is not None}
        # each file appears complete (written under another name, then renamed), the JSON last: a reader that
        # sees startup.json finds both whole
        with open(out / (NPZ_NAME + ".part"), "wb") as fh:
            np.savez(fh, **{k: np.asarray(v) for k, v in arrays.items()})
        os.replace(out / (NPZ_NAME + ".part"), out / NPZ_NAME)
        (out / (JSON_NAME + ".part")).write_text(json.dumps(meta, indent=1))
        os.replace(out / (JSON_NAME + ".part"), out / JSON_NAME)
        return out / JSON_NAME


def input_digest(scenario: Scenario) -> str:
    """sha256 over every input file of the run: the scenario, each robot file and arm URDF, the object file."""
    files = [Path(scenario.source)]
    for e in scenario.robots:
        files += [Path(e.spec.source), Path(e.spec.arm.urdf)] if e.spec.arm is not None else [Path(e.spec.source)]
    if scenario.object is not None:
        files.append(Path(scenario.object.path))
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.resolve()).encode())
        h.update(f.read_bytes() if f.is_file() else b"<none>")
    return h.hexdigest()


def load_startup(path: Path | str, scenario: Scenario) -> Startup:
    """The start-up saved at ``path`` (``startup.json`` or its run directory) for ``scenario``; ConfigError
    naming the file when it is missing, damaged, or was built from other input files."""
    from mm_controller.stability import StabilityReport

    path = Path(path)
    path = path / JSON_NAME if path.is_dir() else path
    try:
        meta = json.loads(path.read_text())
        with np.load(path.with_name(NPZ_NAME), allow_pickle=False) as z:
            arr = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise ConfigError(str(path), "startup", f"cannot read the start-up: {exc}") from None
    if meta.get("format") != FORMAT:
        raise ConfigError(str(path), "format", f"expected start-up format {FORMAT}, got {meta.get('format')!r}")
    if meta["digest"] != input_digest(scenario):
        raise ConfigError(str(path), "digest", f"built from other input files than {scenario.source} "
                          f"(scenario {meta['scenario']}): build it again")
    robots = []
    for e in meta["robots"]:
        a = lambda k, n=e["name"]: arr[f"robot.{n}.{k}"]  # noqa: E731
        st = e["static"]
        static = StabilityReport(a("static.normal"), a("static.tangential"), st["friction_utilization"],
                                 st["min_normal"], st["normal_margin"], st["force_angle"], a("static.zmp"),
                                 st["zmp_margin"], st["level"], list(st["messages"]))
        frame = None
        if "frame" in e:
            frame = {k: a(f"frame.{k}") for k in _FRAME_ARRAYS}
            frame.update(axle_in_v=e["frame"]["axle_in_v"], wheelbase=e["frame"]["wheelbase"],
                         wheel_y=tuple(e["frame"]["wheel_y"]))
        robots.append(RobotStart(e["name"], e["grasp"], a("q"), a("eta"), a("q_lift"), a("R_grasp"), a("G0"),
                                 a("u0"), static, a("n_min"), a("n_floor"), frame,
                                 a("p_ref") if frame else None, a("R_ref") if frame else None))
    o = meta["object"]
    s0 = {"t": o["t"], "arrays": {k: arr[f"object.{k}"] for k in o["state"]},
          "frames": {g: [arr[f"object.frame.{g}.{k}"] for k in ("p", "Rg", "v", "w", "a", "al")] for g in o["frames"]}}
    part = lambda name: {k.split(".", 1)[1]: v for k, v in arr.items() if k.startswith(name + ".")} \
        if meta[name] else None  # noqa: E731
    return Startup(scenario, meta["digest"], meta["scheme"], meta["lossless"], meta["object_tol"],
                   meta["substeps"], meta["control_every"], robots, s0, o["n_elements"], part("carry"),
                   part("stress"), source=path)


def check_static_start(scenario: Scenario, obj, s0, G0: dict) -> None:
    """Refuse a static start no run should begin from (ConfigError naming the scenario and ``object.file``):

    - the equilibrium under gravity moves a node of the object by more than STATIC_MOVE_FRACTION of the
      object's largest dimension (a material meant in other units, e.g. ``young: 0.5`` for 0.5e9 Pa);
    - a node ends below the ground plane z = 0;
    - a grasp's static load exceeds the object's grasp-force limit, or any utilization (grasp force or von
      Mises, ``mm_object_fem.limits.utilization``) exceeds 1: the object cannot even be held."""
    from mm_object_fem.limits import utilization

    src, name = scenario.source, scenario.object.path.name
    x0 = obj.nodes0
    size = float((x0.max(axis=0) - x0.min(axis=0)).max())
    move = np.linalg.norm(s0.x - x0, axis=1)
    k = int(np.argmax(move))
    if move[k] > STATIC_MOVE_FRACTION * size:
        mat = obj.spec.material
        raise ConfigError(src, "object.file", f"{name}: the static start moves node {k} of the object by "
                          f"{move[k]:.4g} m under its weight, more than {100 * STATIC_MOVE_FRACTION:g} % of its "
                          f"largest dimension ({size:.3g} m): too soft for its grasps (material.young = "
                          f"{mat.young:.4g} Pa)")
    low = int(np.argmin(s0.x[:, 2]))
    if s0.x[low, 2] < 0.0:
        raise ConfigError(src, "object.pose", f"node {low} of {name} is {-s0.x[low, 2]:.4g} m below the ground "
                          "(z = 0) at the static start")
    limit = obj.spec.limits.grasp_force
    for g, w in G0.items():  # holding the object at all must respect its grasp-force limit
        if limit is not None and np.linalg.norm(w[:3]) > limit:
            raise ConfigError(src, "object.file",
                              f"the static load at grasp {g!r} ({np.linalg.norm(w[:3]):.1f} N) exceeds the "
                              f"object's grasp-force limit ({limit} N): limits and task contradict")
    util = utilization(obj, s0.x, s0.R, G0)
    if util.max_value > 1.0:
        raise ConfigError(src, "object.file", f"{name}: utilization {util.max_value:.3f} > 1 at the static start "
                          f"({util.max_where}): the object cannot be held as placed (limits.von_mises = "
                          f"{obj.spec.limits.von_mises} Pa)")


def build_object_model(scenario: Scenario, lossless: bool = False):
    """The FE object of the scenario placed at its pose (``lossless``: without material damping)."""
    from mm_object_fem.config import load_object_spec
    from mm_object_fem.model import build_object

    oe = scenario.object
    ospec = load_object_spec(oe.path)
    if lossless:
        ospec = replace(ospec, material=replace(ospec.material, alpha=0.0, beta=0.0))
    return build_object(ospec, (rpy_matrix(oe.rpy), np.asarray(oe.xyz, float)))


def object_integrator(startup: Startup, obj):
    """A fresh generalized-α integrator of the object for the run (every part builds its own the same way:
    the static solve's integrator is not reused, so no factorization state carries over)."""
    from mm_object_fem.dynamics import GeneralizedAlpha

    return GeneralizedAlpha(obj, startup.scenario.macro_step, grasped=startup.grasps, tol=startup.object_tol)


def build_startup(scenario: Scenario, scheme: str | None = None, *, lossless: bool = False,
                  object_tol: float | None = None) -> Startup:
    """Steps 1–5 of the module docstring; ConfigError (file and key) for an unreachable grasp or lift, no
    static equilibrium, or a start no run should begin from.  ``scheme`` overrides the scenario's coupling;
    ``lossless`` drops the object's material damping (energy checks); ``object_tol`` the FE Newton tolerance
    (default 1e-10 for the monolithic reference, 1e-7 otherwise)."""
    import pinocchio as pin

    from mm_controller.stability import Thresholds, stability_margins
    from mm_controller.team_control import DistributionSettings
    from mm_dynamics.dynamics import actuator_names
    from mm_dynamics.inverse_kinematics import UnreachableGrasp, solve_arm_ik
    from mm_dynamics.model import build_mobile_manipulator
    from mm_dynamics.state import evaluated
    from mm_object_fem.dynamics import GeneralizedAlpha, GraspMotion

    from ..scenario import initial_state
    from .assembly import hold_controller

    if scenario.object is None:
        raise ConfigError(scenario.source, "object", "a team start-up needs an object")
    scheme = scenario.coupling if scheme is None else scheme
    src, task = scenario.source, scenario.task
    obj = build_object_model(scenario, lossless)
    substeps = int(round(scenario.macro_step / scenario.physics_dt)) * scenario.substeps
    control_every = int(round(1.0 / (scenario.control_hz * scenario.macro_step)))
    solved = []
    for e in scenario.robots:
        mm = build_mobile_manipulator(e.spec)
        q, eta = initial_state(mm, e)
        p_grasp = obj.grasp_points[e.grasp.region]
        R_grasp = (rpy_matrix(e.grasp.rpy) if e.grasp.rpy is not None
                   else rpy_matrix((math.pi, 0.0, e.initial.yaw)))
        try:
            q = solve_arm_ik(mm, q, pin.SE3(R_grasp, p_grasp))
        except UnreachableGrasp as exc:
            raise ConfigError(src, f"robots[{e.index}].grasp", f"{e.name} cannot reach grasp "
                              f"{e.grasp.region!r} at {np.round(p_grasp, 4).tolist()} m: {exc}") from None
        q_lift = q
        if task.kind in ("lift", "carry"):
            try:  # the lifted grasp must be reachable from the start pose (a carry lifts before it drives)
                q_lift = solve_arm_ik(mm, q, pin.SE3(R_grasp, p_grasp + [0.0, 0.0, task.height]))
            except UnreachableGrasp as exc:
                key = "task.height" if task.kind == "lift" else "task.lift"
                raise ConfigError(src, key, f"{e.name} cannot lift grasp {e.grasp.region!r} by "
                                  f"{task.height} m: {exc}") from None
        solved.append((e, mm, q, eta, q_lift, R_grasp))
    regions = tuple(e.grasp.region for e in scenario.robots)
    tol = object_tol if object_tol is not None else (1e-10 if scheme == "monolithic" else 1e-7)
    ga = GeneralizedAlpha(obj, scenario.macro_step, grasped=regions, tol=tol)
    frames = {g: GraspMotion(obj.grasp_points[g], np.eye(3), *(np.zeros(3),) * 4) for g in regions}
    try:
        s0, G0 = ga.static_state(frames)
    except FloatingPointError as exc:
        raise ConfigError(src, "object.file", f"{scenario.object.path.name}: no static start: {exc} (material "
                          "and grasps cannot hold the object)") from None
    check_static_start(scenario, obj, s0, G0)
    carry = task.kind == "carry"
    thresholds = Thresholds(scenario.warn_fraction, scenario.n_min_fraction)
    cushion = DistributionSettings().cushion
    robots = []
    for e, mm, q, eta, q_lift, R_grasp in solved:
        G = np.asarray(G0[e.grasp.region], float)
        data = evaluated(mm, q, eta)
        if carry:
            u0 = np.zeros(len(actuator_names(mm)))   # the controller's first command sets them
        else:
            u0 = hold_controller(scenario, e, mm, q, q_lift, -G)(0.0, data)
        static = stability_margins(mm, data, np.zeros(mm.n_eta), u0, -G, static=None, thresholds=thresholds,
                                   braked=not carry)
        n_min = scenario.n_min_fraction * static.normal
        robots.append(RobotStart(e.name, e.grasp.region, q, eta, q_lift, R_grasp, G, u0, static, n_min,
                                 n_min + cushion * static.normal))
    startup = Startup(scenario, input_digest(scenario), scheme, lossless, tol, substeps, control_every, robots,
                      s0, len(obj.cells))
    if carry:
        _carry_model(startup, obj, solved, G0)
    return startup


def _carry_model(startup: Startup, obj, solved, G0: dict) -> None:
    """The carry controller's model: task frames of the robots, condensation, condensed weight, stress."""
    from mm_dynamics.dynamics import actuator_names, ee_motion
    from mm_dynamics.state import evaluated
    from mm_object_fem.grasp import condensed_at_grasps

    from ..scenario import formation_start

    scenario = startup.scenario
    R_o0, p_o0 = obj.pose
    regions = list(startup.grasps)
    axles, F0 = formation_start(scenario)   # rear axle (car-like) / drive axle (differential) midpoints
    RF0T = rpy_matrix((0.0, 0.0, F0[2])).T
    for rs, (e, mm, q, eta, _, _), axle in zip(startup.robots, solved, axles):
        fixed = [w for w in e.spec.wheels if w.kind == "fixed"]
        steered = [w for w in e.spec.wheels if w.kind == "steered"]
        ax = float(np.mean([w.position[0] for w in fixed]))
        ee = ee_motion(mm, evaluated(mm, q, eta))
        wheelbase = float(np.mean([w.position[0] for w in steered])) - ax if steered else 0.0
        u_max = np.full(len(actuator_names(mm)), np.inf)
        u_max[len(u_max) - mm.n_arm:] = mm.torque_limits_arm
        wheels = {w.name: w for w in e.spec.wheels}
        wheel_y = () if wheelbase else tuple(float(wheels[next(iter(m))].position[1]) for m in e.spec.platform.mobility)
        rs.frame = {"r_grasp": R_o0.T @ (ee.p - p_o0), "R_grasp": R_o0.T @ ee.R,
                    "axle_in_F": (RF0T @ np.array([*(axle - F0[:2]), 0.0]))[:2], "axle_in_v": ax,
                    "wheelbase": wheelbase, "q_arm0": q[mm.seed_arm0:].copy(), "wheel_y": wheel_y, "u_max": u_max}
        rs.p_ref, rs.R_ref = ee.p, ee.R
    cond = condensed_at_grasps(obj)
    order = np.concatenate([np.arange(6 * cond.names.index(g), 6 * cond.names.index(g) + 6) for g in regions])
    M0, C0, K0 = (X[np.ix_(order, order)] for X in (cond.M0, cond.C0, cond.K0))
    f_g = np.column_stack([np.asarray(cond.Psi.T @ obj.gravity_force(e)).ravel()[order] for e in np.eye(3)])
    startup.carry = {"M0": M0, "C0": C0, "K0": K0, "f_g": f_g}
    if obj.spec.limits.von_mises is not None:
        from mm_object_fem.limits import StressSensitivity

        s0 = startup.s0
        S = StressSensitivity.at_reference(obj, cond, regions, s0.x, s0.R, np.concatenate([G0[g] for g in regions]))
        startup.stress = {"L": S.L, "s_ref": S.s_ref, "G_ref": S.G_ref}


def startup_for(scenario: Scenario, path: str | Path | None, wait: float = 0.0) -> Startup:
    """What a node starts from: the start-up saved at ``path`` — ``mm launch`` builds it once, while its nodes
    start, so a node waits up to ``wait`` s of wall time for the file to appear — or, no path (a node started by
    hand with only the scenario), built here by the same function."""
    if not path:
        return build_startup(scenario)
    deadline = time.monotonic() + wait
    while not Path(path).exists():
        if time.monotonic() > deadline:
            raise ConfigError(str(path), "startup", f"no start-up written within {wait:g} s (is mm launch running?)")
        time.sleep(0.02)
    return load_startup(path, scenario)
