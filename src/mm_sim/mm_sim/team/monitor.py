"""The stability margins of a team, from robot states: what /mmK/stability, /diagnostics and the run summary
report (the in-process run and the graph's stability_monitor node alike)."""

from __future__ import annotations

import numpy as np

from mm_controller.stability import StabilityReport, Thresholds, stability_margins

from ..health import LEVELS

RECOVERY = 20  # control steps a lower level must hold before it is reported


class StabilityMonitor:
    """Margins of every robot at every control step (``mm_controller.stability.stability_margins``), levels
    against each robot's static report of the start-up (which sets N_min and the WARN levels), the minima over
    the run and debounced events: a rise of the level or a new kind of condition at once, a recovery once it
    has held for RECOVERY control steps (a margin hovering at its threshold does not flood the log).

    names, models : the robots (MobileManipulator each), robot order; static : their static reports;
    braked : the platforms are braked (hold and lift tasks: wheel forces are brake reactions).
    """

    def __init__(self, names: list[str], models: list, static: list[StabilityReport], thresholds: Thresholds,
                 braked: bool = False) -> None:
        self.names, self.models, self.static = list(names), list(models), list(static)
        self.thresholds, self.braked = thresholds, braked
        self.latest = list(self.static)
        self.levels = [rep.level for rep in self.static]
        self.kinds: list[set] = [set() for _ in self.static]
        self.below = [0 for _ in self.static]
        self.min = {n: [np.inf, np.inf, np.inf] for n in self.names}   # normal [N], force angle, ZMP margin [m]
        self.events: list[str] = []

    @property
    def n_min(self) -> dict[str, list[float]]:
        """N_min [N] per wheel of every robot (from the static reports)."""
        return {n: (self.thresholds.n_min_fraction * s.normal).tolist() for n, s in zip(self.names, self.static)}

    def update(self, t: float, states) -> None:
        """The margins at sim time t [s] from every robot's (data (evaluated, full level), η̇, u [N m], load
        W [N, N m] of the object on the end effector)."""
        for k, (name, mm, (data, eta_dot, u, load)) in enumerate(zip(self.names, self.models, states)):
            rep = stability_margins(mm, data, eta_dot, u, load, static=self.static[k], thresholds=self.thresholds,
                                    braked=self.braked)
            self.latest[k] = rep
            m = self.min[name]
            m[0], m[1], m[2] = min(m[0], rep.min_normal), min(m[1], rep.force_angle), min(m[2], rep.zmp_margin)
            kind = lambda msg: msg.split(":")[0].split(" ")[0]  # noqa: E731 — tipping, skid, force-angle, low
            kinds = {kind(msg) for msg in rep.messages}
            fresh = [msg for msg in rep.messages if kind(msg) not in self.kinds[k]]
            self.below[k] = self.below[k] + 1 if rep.level < self.levels[k] else 0
            if rep.level > self.levels[k] or fresh or self.below[k] >= RECOVERY:
                self.events.append(f"t={t:.3f} s {name}: {LEVELS[rep.level]}: "
                                   f"{'; '.join(fresh or rep.messages) or 'margins back above their thresholds'}")
                self.levels[k] = rep.level
                self.below[k] = 0
                self.kinds[k] = set()
            self.kinds[k] |= kinds
