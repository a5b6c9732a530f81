"""Shared test helper for FE-object runs."""

from __future__ import annotations


def free_flight(ga, s, steps, energy):
    """Run ``steps`` steps; returns the final state, the worst |E − E0| and the momenta before and after."""
    e0, (p0, l0) = energy(s), ga.momentum(s)
    worst = 0.0
    for _ in range(steps):
        s, _ = ga.step(s)
        worst = max(worst, abs(energy(s) - e0))
    p1, l1 = ga.momentum(s)
    return s, e0, worst, (p0, l0), (p1, l1)
