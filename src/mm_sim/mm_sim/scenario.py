"""Scenario YAML: one description for the in-process run (and, later, the node graph).

Schema (version 1; later issues add ``object``, ``controller`` and ``task`` sections,
files without them stay valid)::

    scenario: example1_circle        # name
    description: free text           # optional
    duration: 60.0                   # [s] default run length (``--duration`` overrides)
    rates:
      physics_dt: 0.001              # [s] integrator step (RK4)
      substeps: 1                    # RK4 substeps per physics step
      publish_hz: 100                # [Hz] state publishing / recording rate (sim time)
    robots:
      - name: mm1                    # ROS namespace /mm1
        robot: ../robots/example1_tricycle.yaml   # relative to this file
        initial:                     # pose of {v} in world; all optional (0)
          x: 0.0                     # [m]
          y: 0.0                     # [m]
          yaw: 0.0                   # [rad]
          steering: {phi: 0.0}       # group angles [rad]
          arm: [..]                  # joint angles [rad] (default: robot file's arm.initial)
        control:                     # low-level actuator law (this issue)
          type: drive_steer_pd
          drive_torque: {front: 0.1}                 # [N m] constant, per driven wheel
          steer:                                     # per steering group
            phi: {kp: 0.1, kd: 0.01,                 # [N m/rad], [N m s/rad]
                  reference: {type: constant, value: 0.5236}}   # or type: sine, amplitude, omega, offset
          arm: {type: hold, kp: 400.0, kd: 40.0}     # optional: joint PD + gravity compensation

Controller law for ``drive_steer_pd`` (seed 001 Example 1):
τ_d = drive_torque,  τ_s = −kp (φ − φ_ref(t)) − kd φ̇.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mm_dynamics.config import Reader, RobotSpec, load_robot_spec, load_yaml
from mm_dynamics.errors import ConfigError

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
    kp: float
    kd: float


@dataclass(frozen=True)
class ControlSpec:
    kind: str
    drive_torque: dict[str, float]
    steer: dict[str, SteerGains]
    arm: ArmHold | None = None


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


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    duration: float
    physics_dt: float
    substeps: int
    publish_hz: float
    robots: tuple[RobotEntry, ...]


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
    kind = r.string("type", choices=("drive_steer_pd",))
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


def load_scenario(path: Path | str) -> Scenario:
    """Read and validate a scenario file; errors name the file and key."""
    path = Path(path)
    r = Reader(load_yaml(path), str(path))
    name = r.string("scenario")
    r.raw("description", None)
    duration = r.number("duration", positive=True)
    rates = r.child("rates", {})
    dt = rates.number("physics_dt", 0.001, positive=True)
    sub = rates.raw("substeps", 1)
    if isinstance(sub, bool) or not isinstance(sub, int) or sub < 1:
        raise rates.error("substeps", f"expected a positive integer, got {sub!r}")
    hz = rates.number("publish_hz", 100.0, positive=True)
    rates.finish()
    if abs(round(1.0 / (hz * dt)) * hz * dt - 1.0) > 1e-9:
        raise ConfigError(str(path), "rates.publish_hz", f"1/publish_hz must be a multiple of physics_dt={dt}")
    robots = []
    for rr in r.children("robots"):
        rname = rr.string("name")
        robot_path = (path.parent / rr.string("robot")).resolve()
        if not robot_path.is_file():
            raise rr.error("robot", f"file not found: {robot_path}")
        spec = load_robot_spec(robot_path, rname)
        initial = _initial(rr.child("initial", None), spec)
        control = _control(rr.child("control"), spec)
        rr.finish()
        robots.append(RobotEntry(rname, spec, initial, control))
    names = [e.name for e in robots]
    if len(set(names)) != len(names):
        raise ConfigError(str(path), "robots", "robot names must be unique")
    r.finish()
    return Scenario(name, str(path), duration, dt, sub, hz, tuple(robots))


def initial_state(mm, entry: RobotEntry) -> tuple[np.ndarray, np.ndarray]:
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
