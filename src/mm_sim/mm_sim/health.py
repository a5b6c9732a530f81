"""Run health: what makes a team run physically wrong, flagged while it runs (no ROS).

The start is checked before anything runs (``team.startup.check_static_start``, scenario ``duration``).
During the run ``RunHealth`` watches

- the object's utilization (grasp force / limit, von Mises / limit): above 1 is an ERROR;
- the distribution QP: a returned solution that violates one of its hard constraints by more than
  ``VIOLATION_TOL`` of the row's scale (``force_distribution.constraint_violation``, solver-independent)
  means the QP had no feasible point; the controller then commands the least-violation solution — a WARN;
- the task: at the end of the scenario's own duration the object must be at the task's end pose within the
  task's ``goal_tolerance`` — else an ERROR.  A run cut short (``--duration``) is not flagged; the summary
  says where the task stood.

It gives the ``object/health`` status of /diagnostics at every publish instant (``status``), the summary's
lines with where and when (``lines``) and whether anything was flagged (``flagged``: ``--strict`` exits 1).
The in-process run and the graph's stability monitor feed it the same numbers in the same order, so both
publish the same statuses.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from mm_controller.force_distribution import GROUPS, VIOLATION_TOL

from .scenario import Scenario

LEVELS = ("OK", "WARN", "ERROR")
NAME = "object/health"


@dataclass
class Flag:
    """One kind of condition over the run: when it first and last held, how often, its worst value."""

    kind: str          # "utilization" | "distribution" | "task"
    level: int         # 1 WARN, 2 ERROR
    first: float       # s of sim time
    last: float
    count: int         # samples (utilization) / control steps (distribution) it held
    peak: float        # the worst value (utilization; scaled violation; position error [m])
    peak_t: float
    where: str         # at the worst value

    def line(self) -> str:
        what = {"utilization": f"object utilization above 1: peak {self.peak:.3f}",
                "distribution": "distribution QP without a feasible solution, least-violation solution "
                                f"commanded: peak scaled violation {self.peak:.3g}",
                "task": "task not finished at the end of the scenario's duration"}[self.kind]
        span = (f"at t={self.first:.3f} s" if self.count == 1 or self.first == self.last
                else f"from t={self.first:.3f} s to t={self.last:.3f} s ({self.count} times)")
        return f"health {LEVELS[self.level]}: {what} ({self.where}) {span}, worst at t={self.peak_t:.3f} s"


def utilization_where(grasps: dict, elements) -> str:
    """Where the largest utilization sits: ``grasp NAME`` or ``element K`` (as /object/utilization has it)."""
    elements = np.asarray(elements, float)
    k = int(np.argmax(elements)) if elements.size else -1
    best_e = float(elements[k]) if elements.size else -math.inf
    name, best_g = max(grasps.items(), key=lambda kv: kv[1], default=(None, -math.inf))
    return f"grasp {name}" if best_g > best_e else f"element {k}"


class RunHealth:
    """See the module docstring.  ``carry``: the controller's CarryTask (None for hold / lift tasks); whether
    a run was cut short follows from the time ``finish`` is called at against the scenario's own duration."""

    def __init__(self, scenario: Scenario, carry=None) -> None:
        self.scenario, self.carry = scenario, carry
        self.flags: dict[str, Flag] = {}
        self.current: dict[str, tuple[int, str]] = {}    # kind -> (level, message) holding now
        self.period: dict[str, tuple[float, str]] = {}   # QP conditions since the last status: (value, message)
        self.utilization_now = self.utilization_max = 0.0
        self.violation_now = 0.0
        self.end_line = ""

    # ------------------------------------------------------------------ observations
    def _flag(self, kind: str, level: int, t: float, value: float, where: str) -> None:
        f = self.flags.get(kind)
        if f is None:
            self.flags[kind] = Flag(kind, level, t, t, 1, value, t, where)
            return
        f.last, f.count = t, f.count + 1
        if value > f.peak:
            f.peak, f.peak_t, f.where = value, t, where

    def utilization(self, t: float, max_value: float, grasps: dict, elements) -> None:
        """One sample of the object's utilization (max; per grasp; per element)."""
        self.utilization_now = float(max_value)
        self.utilization_max = max(self.utilization_max, self.utilization_now)
        if max_value > 1.0:
            where = utilization_where(grasps, elements)
            self._flag("utilization", 2, t, float(max_value), where)
            self.current["utilization"] = (2, f"utilization {max_value:.3f} > 1 ({where})")
        else:
            self.current.pop("utilization", None)

    def distribution(self, t: float, least_violation: bool, violation: dict) -> None:
        """One control step's distribution QP: whether the least-violation solution was commanded and the
        scaled violation per constraint group."""
        self.violation_now = max(violation.values(), default=0.0)  # per GROUPS entry (Distribution.violation)
        if least_violation and self.violation_now > VIOLATION_TOL:
            worst = max(GROUPS, key=lambda g: violation.get(g, 0.0))
            where = f"{worst} constraints"
            self._flag("distribution", 1, t, self.violation_now, where)
            old = self.period.get("distribution")
            if old is None or self.violation_now > old[0]:   # the worst since the last status
                self.period["distribution"] = (self.violation_now, f"distribution QP infeasible: least-violation "
                                               f"solution commanded ({where} violated by {self.violation_now:.3g} "
                                               "of their scale)")

    def finish(self, t: float, tracking_error: tuple[float, float]) -> None:
        """The run's last sample at t [s] with the object's error against the task's pose there."""
        task = self.scenario.task
        end = self.scenario.task_end
        if end is None:
            return
        if t < self.scenario.duration - 1e-9:
            self.end_line = (f"run cut short at t={t:.3f} s (the scenario runs {self.scenario.duration:g} s): "
                             f"the task stood at {self.phase(t)}")
            return
        pos, ang = tracking_error
        if pos > task.goal_position or math.degrees(ang) > task.goal_orientation:
            where = (f"the object {1e3 * pos:.1f} mm and {math.degrees(ang):.2f} deg from its end pose; tolerance "
                     f"{1e3 * task.goal_position:g} mm, {task.goal_orientation:g} deg")
            self._flag("task", 2, t, pos, where)
            self.current["task"] = (2, f"task not finished: {where}")
            self.end_line = f"task not finished at t={t:.3f} s: {where}"
        else:
            self.end_line = (f"task finished: the object {1e3 * pos:.2f} mm and {math.degrees(ang):.3f} deg from "
                             "its end pose")

    # ------------------------------------------------------------------ reports
    def phase(self, t: float) -> str:
        """Where the task stands at t."""
        task = self.scenario.task
        if self.carry is not None:
            return self.carry.phase(t)
        if task.kind == "lift":
            if t < task.start:
                return "hold before the lift"
            return f"lift ({min(t - task.start, task.duration):.2f} of {task.duration:g} s)" \
                if t < task.start + task.duration else "done"
        return "hold"

    @property
    def flagged(self) -> bool:
        return bool(self.flags)

    def status(self, t: float) -> dict:
        """The ``object/health`` DiagnosticStatus (as a dict of ``conversions.msg_from_diagnostics``) at a
        publish instant: the object now, the distribution QP over the control steps since the last status."""
        now = dict(self.current)
        if "distribution" in self.period:
            now["distribution"] = (1, self.period.pop("distribution")[1])
        level = max((lv for lv, _ in now.values()), default=0)
        message = "; ".join(msg for _, msg in now.values()) or "OK"
        values = {"task_phase": self.phase(t), "utilization": f"{self.utilization_now:.4f}",
                  "utilization_max": f"{self.utilization_max:.4f}",
                  "qp_max_violation": f"{self.violation_now:.3g}",
                  "flags": ",".join(self.flags) or "none"}
        return {"level": level, "name": NAME, "hardware_id": "object", "message": message, "values": values}

    def lines(self) -> list[str]:
        """The summary's lines: every flag with where and when, how the task ended."""
        out = [f.line() for f in self.flags.values()]
        if self.end_line:
            out.append(self.end_line)
        if not self.flags:
            out.append("health OK: nothing flagged")
        return ["  " + line for line in out]

    def to_dict(self) -> dict:
        return {"flags": [asdict(f) for f in self.flags.values()], "lines": self.lines()}
