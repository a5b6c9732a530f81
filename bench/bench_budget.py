"""Where a macro step of a carry goes, measured in this one run: two_mm_beam and four_mm_bale in-process with
the shipped rates (macro step 5 ms, control 200 Hz, every QP group on, margins at every control step).

Each part is the *exclusive* wall time of the functions that compute it (a part called from inside another
is counted once, in the inner part), wrapped where their callers look them up:

| part | functions |
|---|---|
| state evaluation | ``evaluate`` (every RK4 stage, the step's end state: S, Ṡη, CRBA, RNEA, frames) |
| robot dynamics | ``forward_dynamics`` (RK4 substeps, the step's end) |
| operational space | ``operational_space``, ``ee_motion`` |
| ground reactions | ``wheel_ground_reactions`` |
| augmented model | ``augmented_object_model`` |
| QP | ``distribute`` |
| stress model | ``StressSensitivity.linearized`` |
| object FE | ``GeneralizedAlpha.step`` |
| actuator maps | the controller's ``_actuator_map`` (B⁺, Jᵀ, null-space base tasks; eq. 21) |
| margins | ``stability_margins`` (without its ground reactions) |
| utilization | the object's utilization at every publish instant (``limits.utilization``) |
| bookkeeping | the rest of the step: controller glue, exchange records, sampling, energy |

The same run without the wrappers gives the measured step; the table says how far the instrumented sum is
from it (the wrappers' own cost).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class Budget:
    """Exclusive-time accounting of wrapped functions (a stack of running parts)."""

    def __init__(self) -> None:
        self.total: dict[str, float] = {}
        self.stack: list[list] = []

    def wrap(self, part: str, fn):
        def timed(*args, **kwargs):
            frame = [0.0]                      # time spent in wrapped callees
            self.stack.append(frame)
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                self.stack.pop()
                self.total[part] = self.total.get(part, 0.0) + dt - frame[0]
                if self.stack:
                    self.stack[-1][0] += dt
        return timed


def instrument(budget: Budget):
    """Wrap the parts' functions; returns a function that restores the originals."""
    import mm_controller.stability as stability
    import mm_controller.team_control as team_control
    import mm_dynamics.integrator as integrator
    import mm_sim.team.robot_side as robot_side
    import mm_sim.team_runner as team_runner
    from mm_object_fem.dynamics import GeneralizedAlpha
    from mm_object_fem.limits import StressSensitivity

    saved = []
    for mod, name, part in [(integrator, "evaluate", "state evaluation"),
                            (robot_side, "evaluate", "state evaluation"),
                            (integrator, "forward_dynamics", "robot dynamics"),
                            (robot_side, "forward_dynamics", "robot dynamics"),
                            (robot_side, "operational_space", "operational space"),
                            (robot_side, "ee_motion", "operational space"),
                            (team_control, "operational_space", "operational space"),
                            (team_control, "wheel_ground_reactions", "ground reactions"),
                            (stability, "wheel_ground_reactions", "ground reactions"),
                            (team_control, "augmented_object_model", "augmented model"),
                            (team_control, "distribute", "QP"),
                            (team_runner, "stability_margins", "margins"),
                            (team_runner, "utilization", "utilization"),
                            (GeneralizedAlpha, "step", "object FE"),
                            (team_control.CarryController, "_actuator_map", "actuator maps"),
                            (StressSensitivity, "linearized", "stress model")]:
        saved.append((mod, name, getattr(mod, name)))
        setattr(mod, name, budget.wrap(part, getattr(mod, name)))

    def restore() -> None:
        for mod, name, fn in reversed(saved):
            setattr(mod, name, fn)
    return restore


def run(name: str, duration: float | None):
    from mm_sim.scenario import load_scenario
    from mm_sim.team_runner import run_team

    sc = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml")
    res = run_team(sc, duration=duration)
    return res.wall_time, int(round(res.duration / sc.macro_step)), len(res.team.robots)


PARTS = ("state evaluation", "robot dynamics", "operational space", "ground reactions", "augmented model",
         "actuator maps", "QP", "stress model", "object FE", "margins", "utilization")


def main() -> int:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else None
    names = ("two_mm_beam", "four_mm_bale")
    budget = Budget()
    rows = {}
    for n in names:   # per scenario, the measured step (no wrappers) and then the instrumented run, back to back
        plain = run(n, duration)
        budget.total = {}
        restore = instrument(budget)
        wall, steps, _ = run(n, duration)
        restore()
        parts = {p: 1e3 * budget.total.get(p, 0.0) / steps for p in PARTS}
        parts["bookkeeping"] = 1e3 * wall / steps - sum(parts.values())
        rows[n] = (parts, 1e3 * wall / steps, 1e3 * plain[0] / plain[1])
    print(f"cost per 5 ms macro step by part [ms] ({'whole task' if duration is None else f'{duration:g} s'} "
          "per scenario, one run)")
    print(f"{'part':<20}" + "".join(f"{n:>16}" for n in names))
    for p in (*PARTS, "bookkeeping"):
        print(f"{p:<20}" + "".join(f"{rows[n][0][p]:>16.3f}" for n in names))
    print(f"{'sum (instrumented)':<20}" + "".join(f"{rows[n][1]:>16.3f}" for n in names))
    print(f"{'measured step':<20}" + "".join(f"{rows[n][2]:>16.3f}" for n in names))
    print(f"{'sum / measured':<20}" + "".join(f"{rows[n][1] / rows[n][2]:>16.3f}" for n in names))
    print(f"{'real-time factor':<20}" + "".join(f"{5.0 / rows[n][2]:>15.2f}x" for n in names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
