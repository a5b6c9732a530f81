"""Scenario YAML: one description for the in-process run and the node graph.

Schema (version 2; files without ``object`` — the Example 1 ones — stay valid)::

    scenario: two_mm_beam            # name
    description: free text           # optional
    duration: 5.0                    # [s] run length; optional with a lift or carry task (default: the
                                     # task's own length; shorter than the task is refused); ``--duration``
                                     # may cut a run short on purpose
    rates:
      physics_dt: 0.001              # [s] robot integrator step (RK4)
      substeps: 1                    # RK4 substeps per physics step
      macro_step: 0.005              # [s] robot–object exchange step (team scenarios); multiple of physics_dt
      control_hz: 200                # [Hz] control rate (team scenarios); 1/control_hz multiple of macro_step
      publish_hz: 100                # [Hz] state publishing / recording rate (sim time)
    object:                          # optional: the carried deformable object
      file: ../objects/polymer_beam.yaml
      pose: {xyz: [0.8, 0.0, 0.9], rpy: [0.0, 0.0, 1.5708]}   # world ← object [m, rad]
    coupling: cosim                  # in-process scheme: cosim (default) | monolithic | bare
    task: {type: hold}               # or {type: lift, height: 0.1, start: 0.5, duration: 2.0}  [m, s, s]
                                     # lift / carry: goal_tolerance: {position: 0.02, orientation: 2.0}
                                     # [m, deg]: the object's end pose counts as reached within these
    stability: {warn_fraction: 0.25, n_min_fraction: 0.10}   # optional: WARN below 25 % of a margin's
                                     # static value; N_min = 10 % of each wheel's static load
    robots:
      - name: mm1                    # ROS namespace /mm1
        robot: ../robots/example1_tricycle.yaml   # relative to this file
        initial:                     # pose of {v} in world; all optional (0)
          x: 0.0                     # [m]
          y: 0.0                     # [m]
          yaw: 0.0                   # [rad]
          steering: {phi: 0.0}       # group angles [rad]
          arm: [..]                  # joint angles [rad] (default: robot file's arm.initial; with a
                                     # grasp: the inverse-kinematics seed)
        grasp:                       # team scenarios: which object region this robot holds
          region: left               # grasp region name of the object file
          rpy: [3.1416, 0.0, 0.0]    # end-effector orientation in world [rad] (default: tool z down,
                                     # tool x along the platform heading)
        control:                     # actuator law
          type: drive_steer_pd       # Example 1 law (below), or ``hold`` (team scenarios):
          drive_torque: {front: 0.1}                 # [N m] constant, per driven wheel
          steer:                                     # per steering group
            phi: {kp: 0.1, kd: 0.01,                 # [N m/rad], [N m s/rad]
                  reference: {type: constant, value: 0.5236}}   # or type: sine, amplitude, omega, offset
          arm: {type: hold, kp: 400.0, kd: 40.0}     # optional: joint PD + gravity compensation
        # control: {type: hold, kp: 3000.0, kd: 150.0}   braked platform, arm PD + gravity + load
        #                                                 compensation ([N m/rad], [N m s/rad])

Controller law for ``drive_steer_pd`` (Tanner 2001 Example 1):
τ_d = drive_torque,  τ_s = −kp (φ − φ_ref(t)) − kd φ̇.
Controller law for ``hold``: see ``mm_controller.low_level.ArmHold``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from mm_dynamics.config import Reader, RobotSpec, load_robot_spec, load_yaml
from mm_dynamics.errors import ConfigError
from mm_dynamics.model import MobileManipulator

@dataclass(frozen=True)
class Reference:
    """A scalar reference signal r(t) [rad]."""

    kind: str = "constant"
    value: float = 0.0
    amplitude: float = 0.0
    omega: float = 1.0
    offset: float = 0.0

    def __call__(self, t: float) -> tuple[float, float]:
        """(r(t), ṙ(t))."""
        if self.kind == "constant":
            return self.value, 0.0
        return (self.offset + self.amplitude * math.sin(self.omega * t),
                self.amplitude * self.omega * math.cos(self.omega * t))


@dataclass(frozen=True)
class SteerGains:
    kp: float
    kd: float
    reference: Reference


@dataclass(frozen=True)
class ArmHold:
    kp: float | tuple[float, ...]    # [N m/rad], scalar or one per arm joint
    kd: float | tuple[float, ...]    # [N m s/rad]


def _gains(r: Reader, name: str, spec: RobotSpec) -> float | tuple[float, ...]:
    """A non-negative gain, scalar or one per arm joint."""
    raw = r.raw(name)
    if isinstance(raw, list):
        n = len(raw)
        vals = r.vector(name, n)
        if any(v < 0 for v in vals):
            raise r.error(name, f"gains must be non-negative, got {list(vals)}")
        return vals
    return r.number(name, nonnegative=True)


@dataclass(frozen=True)
class ControlSpec:
    kind: str                        # "drive_steer_pd" | "hold"
    drive_torque: dict[str, float] = field(default_factory=dict)
    steer: dict[str, SteerGains] = field(default_factory=dict)
    arm: ArmHold | None = None       # drive_steer_pd: optional arm hold; hold: the arm gains


@dataclass(frozen=True)
class GraspEntry:
    region: str
    rpy: tuple[float, float, float] | None  # world orientation of the end effector [rad]


@dataclass(frozen=True)
class ObjectEntry:
    path: Path
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]


@dataclass(frozen=True)
class Task:
    kind: str = "hold"               # "hold" | "lift" | "carry"
    height: float = 0.0              # [m] lift height of every grasp (world z)
    start: float = 0.0               # [s] lift: start; carry: the initial hold
    duration: float = 1.0            # [s] of the (quintic) lift / set-down profile
    speed: float = 0.3               # carry: maximum object speed [m/s]
    ramp: float = 2.0                # carry: speed ramp time [s]
    transition: float = 0.5          # carry: clothoid length into and out of every turn [m]
    path: tuple = ()                 # carry: ("straight", L) | ("turn", angle [rad, + left], radius [m])
    internal_force: float = 0.0      # carry: internal-force setpoint [N] (tension, > 0)
    constraints: tuple = ()          # carry: (group, on) of the distribution QP (default all on)
    goal_position: float = 0.02      # lift / carry: the end pose is reached within this [m] …
    goal_orientation: float = 2.0    # … and this [deg]


@dataclass(frozen=True)
class InitialState:
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    steering: dict[str, float] = field(default_factory=dict)
    arm: tuple[float, ...] | None = None


@dataclass(frozen=True)
class RobotEntry:
    name: str
    spec: RobotSpec
    initial: InitialState
    control: ControlSpec
    grasp: GraspEntry | None = None
    index: int = 0                   # position in the scenario's robots list


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    duration: float                  # [s] the run's own length (given, else the task's)
    physics_dt: float
    substeps: int
    publish_hz: float
    robots: tuple[RobotEntry, ...]
    macro_step: float = 0.0          # [s] (team scenarios)
    control_hz: float = 0.0          # [Hz] (team scenarios)
    object: ObjectEntry | None = None
    coupling: str = "cosim"
    task: Task = Task()
    warn_fraction: float = 0.25      # stability: WARN below this fraction of a margin's static value
    n_min_fraction: float = 0.10     # stability: N_min = this fraction of each wheel's static load
    task_end: float | None = None    # [s] the task's own length (lift, carry); None: a hold, no end


def _reference(r: Reader) -> Reference:
    kind = r.string("type", "constant", choices=("constant", "sine"))
    if kind == "constant":
        ref = Reference("constant", value=r.number("value"))
    else:
        ref = Reference("sine", amplitude=r.number("amplitude"), omega=r.number("omega", positive=True),
                        offset=r.number("offset", 0.0))
    r.finish()
    return ref


def _control(r: Reader, spec: RobotSpec) -> ControlSpec:
    kind = r.string("type", choices=("drive_steer_pd", "hold"))
    if kind == "hold":
        if spec.arm is None:
            raise r.error("type", "hold needs a robot with an arm")
        arm = ArmHold(_gains(r, "kp", spec), _gains(r, "kd", spec))
        r.finish()
        return ControlSpec(kind, arm=arm)
    wheel_names = {w.name: w for w in spec.wheels}
    drive = {}
    d = r.child("drive_torque", {})
    for name in d.data:
        if name not in wheel_names:
            raise d.error(name, f"unknown wheel (robot has {', '.join(wheel_names)})")
        if wheel_names[name].actuation != "driven":
            raise d.error(name, "wheel is not driven (actuation: free)")
        drive[name] = d.number(name)
    d.finish()
    steer = {}
    s = r.child("steer", {})
    for group in s.data:
        if group not in spec.platform.steering_groups:
            raise s.error(group, f"unknown steering group (robot has {', '.join(spec.platform.steering_groups) or 'none'})")
        g = s.child(group)
        steer[group] = SteerGains(g.number("kp", nonnegative=True), g.number("kd", nonnegative=True),
                                  _reference(g.child("reference", {})))
        g.finish()
    s.finish()
    arm = None
    a = r.child("arm", None)
    if a is not None:
        if spec.arm is None:
            raise a.error("type", "robot has no arm")
        a.string("type", "hold", choices=("hold",))
        arm = ArmHold(a.number("kp", nonnegative=True), a.number("kd", nonnegative=True))
        a.finish()
    r.finish()
    return ControlSpec(kind, drive, steer, arm)


def _initial(r: Reader | None, spec: RobotSpec) -> InitialState:
    if r is None:
        return InitialState()
    steering = {}
    s = r.child("steering", {})
    for group in s.data:
        if group not in spec.platform.steering_groups:
            raise s.error(group, "unknown steering group")
        steering[group] = s.number(group)
    s.finish()
    arm = None
    if r.has("arm"):
        raw = r.raw("arm")
        if not isinstance(raw, list):
            raise r.error("arm", f"expected a list of joint angles [rad], got {raw!r}")
        arm = r.vector("arm", len(raw))
    init = InitialState(r.number("x", 0.0), r.number("y", 0.0), r.number("yaw", 0.0), steering, arm)
    r.finish()
    return init


def _multiple(a: float, b: float) -> bool:
    """Is a an integer multiple (≥ 1) of b?"""
    n = round(a / b)
    return n >= 1 and abs(n * b - a) <= 1e-9 * a


def _grasp(r: Reader | None) -> GraspEntry | None:
    if r is None:
        return None
    g = GraspEntry(r.string("region"), r.vector("rpy", 3) if r.has("rpy") else None)
    r.finish()
    return g


def _object(r: Reader | None, base: Path) -> ObjectEntry | None:
    if r is None:
        return None
    path = (base / r.string("file")).resolve()
    if not path.is_file():
        raise r.error("file", f"object file not found: {path}")
    pose = r.child("pose", {})
    xyz = pose.vector("xyz", 3, (0.0, 0.0, 0.0))
    rpy = pose.vector("rpy", 3, (0.0, 0.0, 0.0))
    pose.finish()
    r.finish()
    return ObjectEntry(path, xyz, rpy)


def _path(r: Reader) -> tuple:
    raw = r.raw("path")
    if not isinstance(raw, list) or not raw:
        raise r.error("path", "expected a list of segments: {straight: L} or {turn: degrees, radius: R}")
    segs = []
    for i, item in enumerate(raw):
        seg = Reader(item, r.source, r.key(f"path[{i}]"))
        if seg.has("straight"):
            segs.append(("straight", seg.number("straight", positive=True)))
        else:
            angle = seg.number("turn")
            if angle == 0.0:
                raise seg.error("turn", "a turn needs a non-zero angle [deg]")
            segs.append(("turn", math.radians(angle), seg.number("radius", positive=True)))
        seg.finish()
    return tuple(segs)


def _task(r: Reader | None) -> Task:
    if r is None:
        return Task()
    kind = r.string("type", "hold", choices=("hold", "lift", "carry"))
    if kind == "hold":
        r.finish()
        return Task()
    tol = r.child("goal_tolerance", {})
    goal = (tol.number("position", 0.02, positive=True), tol.number("orientation", 2.0, positive=True))
    tol.finish()
    if kind == "lift":
        t = Task("lift", r.number("height"), r.number("start", 0.0, nonnegative=True),
                 r.number("duration", positive=True), goal_position=goal[0], goal_orientation=goal[1])
    else:
        cons = r.child("constraints", {})
        from mm_controller.force_distribution import GROUPS as groups
        for key in cons.data:
            if key not in groups:
                raise cons.error(key, f"unknown constraint group (one of {', '.join(groups)})")
            if not isinstance(cons.data[key], bool):
                raise cons.error(key, f"expected true or false, got {cons.data[key]!r}")
            cons.used.add(key)
        cons.finish()
        t = Task("carry", r.number("lift", 0.2), r.number("hold", 2.0, nonnegative=True),
                 r.number("lift_time", 2.0, positive=True), r.number("speed", 0.3, positive=True),
                 r.number("ramp", 2.0, positive=True), r.number("transition", 0.5, positive=True), _path(r),
                 r.number("internal_force", 0.0), tuple(sorted(cons.data.items())), *goal)
        from mm_controller.trajectory import PathSpec, PlanarPath

        try:
            length = PlanarPath(PathSpec(t.path, t.transition)).length
        except ValueError as exc:
            raise r.error("path", str(exc)) from None
        if length < t.speed * t.ramp:
            raise r.error("path", f"the path ({length:.2f} m) is shorter than the speed ramps need "
                                  f"({t.speed * t.ramp:.2f} m)")
    r.finish()
    return t


def load_scenario(path: Path | str) -> Scenario:
    """Read and validate a scenario file; errors name the file and key."""
    path = Path(path)
    r = Reader(load_yaml(path), str(path))
    name = r.string("scenario")
    r.raw("description", None)
    duration = r.number("duration", None, positive=True)
    rates = r.child("rates", {})
    dt = rates.number("physics_dt", 0.001, positive=True)
    sub = rates.raw("substeps", 1)
    if isinstance(sub, bool) or not isinstance(sub, int) or sub < 1:
        raise rates.error("substeps", f"expected a positive integer, got {sub!r}")
    hz = rates.number("publish_hz", 100.0, positive=True)
    obj = _object(r.child("object", None), path.parent)
    if obj is not None:
        macro = rates.number("macro_step", 0.005, positive=True)
        control_hz = rates.number("control_hz", 200.0, positive=True)
        if not _multiple(macro, dt):
            raise rates.error("macro_step", f"{macro} s is not a multiple of physics_dt={dt} s")
        if not _multiple(1.0 / control_hz, macro):
            raise rates.error("control_hz", f"the control period 1/{control_hz:g} s is not a multiple of "
                                            f"macro_step={macro} s")
        if not _multiple(1.0 / hz, macro):
            raise rates.error("publish_hz", f"1/publish_hz is not a multiple of macro_step={macro} s")
    else:
        macro = control_hz = 0.0
        if not _multiple(1.0 / hz, dt):
            raise rates.error("publish_hz", f"1/publish_hz must be a multiple of physics_dt={dt}")
    rates.finish()
    coupling = r.string("coupling", "cosim", choices=("cosim", "monolithic", "bare"))
    st = r.child("stability", {})
    warn_fraction = st.number("warn_fraction", 0.25, positive=True)
    n_min_fraction = st.number("n_min_fraction", 0.10, nonnegative=True)
    if warn_fraction >= 1.0:
        raise st.error("warn_fraction", f"must be below 1, got {warn_fraction}")
    if n_min_fraction >= 1.0:
        raise st.error("n_min_fraction", f"must be below 1, got {n_min_fraction}")
    st.finish()
    task = _task(r.child("task", None))
    robots = []
    for i, rr in enumerate(r.children("robots")):
        rname = rr.string("name")
        robot_path = (path.parent / rr.string("robot")).resolve()
        if not robot_path.is_file():
            raise rr.error("robot", f"robot file not found: {robot_path}")
        spec = load_robot_spec(robot_path, rname)
        initial = _initial(rr.child("initial", None), spec)
        grasp = _grasp(rr.child("grasp", None))
        if task.kind == "carry":
            if rr.has("control"):
                raise rr.error("control", "a carry task is driven by the team controller; remove the robot's "
                                          "own control section")
            control = ControlSpec("team")
        else:
            control = _control(rr.child("control"), spec)
        if obj is not None and grasp is None:
            raise rr.error("grasp", "every robot of a scenario with an object needs a grasp")
        if obj is None and grasp is not None:
            raise rr.error("grasp", "a grasp needs an object section in the scenario")
        if grasp is not None and control.kind not in ("hold", "team"):
            raise rr.error("control.type", "robots holding the object use control type 'hold'")
        if task.kind == "carry":
            car = len(spec.platform.steering_groups) == 1 and len(spec.platform.mobility) == 1
            diff = (not spec.platform.steering_groups and len(spec.platform.mobility) == 2
                    and all(len(m) == 1 for m in spec.platform.mobility))
            if spec.arm is None or not (car or diff):
                raise rr.error("robot", "the carry controller drives car-like bases (one mobility speed, one "
                                        "steering group) or differential drives (one rolling speed per side), "
                                        "each with an arm")
        rr.finish()
        robots.append(RobotEntry(rname, spec, initial, control, grasp, i))
    names = [e.name for e in robots]
    if len(set(names)) != len(names):
        raise ConfigError(str(path), "robots", "robot names must be unique")
    if obj is not None:
        from mm_object_fem.config import load_object_spec

        ospec = load_object_spec(obj.path)
        regions = [g.name for g in ospec.grasps]
        used = set()
        for e in robots:
            if e.grasp.region not in regions:
                raise ConfigError(str(path), f"robots[{e.index}].grasp.region",
                                  f"unknown grasp region {e.grasp.region!r} (object {obj.path.name} has "
                                  f"{', '.join(regions) or 'none'})")
            if e.grasp.region in used:
                raise ConfigError(str(path), f"robots[{e.index}].grasp.region",
                                  f"region {e.grasp.region!r} is held by two robots")
            used.add(e.grasp.region)
    elif task.kind != "hold":
        raise ConfigError(str(path), "task.type", f"a {task.kind} task needs an object")
    if task.kind == "carry" and len({round(e.initial.yaw, 9) for e in robots}) != 1:
        raise ConfigError(str(path), "robots", "a carry formation needs every robot at the same initial yaw")
    r.finish()
    sc = Scenario(name, str(path), duration, dt, sub, hz, tuple(robots), macro, control_hz, obj, coupling, task,
                  warn_fraction, n_min_fraction)
    end = task_length(sc)
    if duration is None:
        if end is None:
            raise r.error("duration", "required: a scenario without a lift or carry task has no length of its own")
        duration = end
    elif end is not None and duration < end - 1e-9:
        raise r.error("duration", f"{duration:g} s is shorter than the task ({end:.3f} s: {task_summary(sc)}); "
                                  "leave duration out to run the task's own length")
    return replace(sc, duration=duration, task_end=end)


def task_length(sc: Scenario) -> float | None:
    """The task's own length [s]: a lift's start + duration, a carry's hold + lift + drive + set-down (from
    the path, the speeds and the formation geometry, as the controller runs it); None for a hold."""
    if sc.task.kind == "lift":
        return sc.task.start + sc.task.duration
    if sc.task.kind == "carry":
        return carry_task(sc).end_time
    return None


def task_summary(sc: Scenario) -> str:
    """The task's phases and their lengths, for messages."""
    task = sc.task
    if task.kind == "lift":
        return f"hold {task.start:g} s, lift {task.duration:g} s"
    if task.kind == "carry":
        c = carry_task(sc)
        return (f"hold {c.hold:g} s, lift {c.lift_time:g} s, drive {c.carry_time:.3f} s, "
                f"set down {c.lift_time:g} s")
    return "hold, no end"


def task_phases(sc: Scenario) -> list[tuple[str, float, float]]:
    """(name, start [s], end [s]) of the task's phases: carry hold, lift, drive, set-down; lift hold, lift;
    a hold over the whole run."""
    task = sc.task
    if task.kind == "carry":
        c = carry_task(sc)
        return [("hold", 0.0, c.hold), ("lift", c.hold, c.t_carry), ("drive", c.t_carry, c.t_down),
                ("set-down", c.t_down, c.end_time)]
    if task.kind == "lift":
        return [("hold", 0.0, task.start), ("lift", task.start, task.start + task.duration)]
    return [("hold", 0.0, sc.duration)] if sc.object is not None else []


def run_description(sc: Scenario) -> dict[str, str]:
    """What a bag records about its run (rosbag2 ``custom_data``, read by ``mm plot``): ``mm.scenario``
    (name), ``mm.source`` (file), ``mm.task`` (kind), ``mm.phases`` (JSON [[name, start, end], …] in s) and,
    with an object, ``mm.grasp_force_limit`` [N] ("" when none)."""
    import json

    out = {"mm.scenario": sc.name, "mm.source": str(sc.source), "mm.task": sc.task.kind,
           "mm.phases": json.dumps([[n, round(a, 9), round(b, 9)] for n, a, b in task_phases(sc)])}
    if sc.object is not None:
        from mm_object_fem.config import load_object_spec

        limit = load_object_spec(sc.object.path).limits.grasp_force
        out["mm.grasp_force_limit"] = "" if limit is None else repr(float(limit))
    return out


def formation_start(sc: Scenario) -> tuple[list[np.ndarray], tuple[float, float, float]]:
    """(rear-axle midpoints (2,) of every robot [m, world] — the drive axle of a differential drive —, the
    formation frame F0 = (x, y, yaw): their mean and the common initial heading)."""
    axles = []
    for e in sc.robots:
        ax = float(np.mean([w.position[0] for w in e.spec.wheels if w.kind == "fixed"]))
        c, s_ = math.cos(e.initial.yaw), math.sin(e.initial.yaw)
        axles.append(np.array([e.initial.x + c * ax, e.initial.y + s_ * ax]))
    return axles, (*np.mean(axles, axis=0), float(sc.robots[0].initial.yaw))


def carry_task(sc: Scenario):
    """The carry task's timeline and object motion (``mm_controller.trajectory.CarryTask``) of a carry
    scenario: the path from the formation frame's start, the object at its scenario pose."""
    import pinocchio as pin

    from mm_controller.trajectory import CarryTask, PathSpec, PlanarPath

    task, oe = sc.task, sc.object
    path = PlanarPath(PathSpec(task.path, task.transition))
    R_o0 = pin.rpy.rpyToMatrix(*[float(a) for a in oe.rpy])
    return CarryTask(path, np.asarray(oe.xyz, float), R_o0, formation_start(sc)[1], hold=task.start,
                     lift=task.height, lift_time=task.duration, speed=task.speed, ramp=task.ramp)


def initial_state(mm: MobileManipulator, entry: RobotEntry) -> tuple[np.ndarray, np.ndarray]:
    """(q_seed, η) at rest in the entry's initial pose."""
    q = mm.neutral_seed()
    init = entry.initial
    q[0], q[1], q[2] = init.x, init.y, init.yaw
    for g, val in init.steering.items():
        q[3 + mm.groups.index(g)] = val
    if init.arm is not None:
        if len(init.arm) != mm.n_arm:
            raise ConfigError(entry.spec.source, f"robots[{entry.name}].initial.arm",
                              f"expected {mm.n_arm} joint angles, got {len(init.arm)}")
        q[mm.seed_arm0:] = init.arm
    return q, np.zeros(mm.n_eta)
