"""The node graph's plan, without rclpy: which nodes run, their lock-step topics and layouts, step counts.

Lock-step topics (std_msgs/Float64MultiArray, reliable keep-all, data[0] = macro step n):

| topic                  | from → to                          | layout (float64)                                     |
|------------------------|------------------------------------|------------------------------------------------------|
| /mmK/sim_state         | robot_sim → controller, monitor    | exchange.RobotState: [n, q, η, η̇, u, W] at t_n       |
| /mmK/effort_command    | controller → robot_sim             | [n, u] from t_n on                                   |
| /mmK/exchange          | robot_sim → object_sim             | exchange.RobotExchange (67): [n, p, R, v, ω, a, α, Λ, F − μ − ν] |
| /mmK/grasp_load        | object_sim → robot_sim             | exchange.GraspLoad (7): [n, f, m] over [t_n, t_n+1]  |

/clock (rosgraph_msgs/Clock) comes from object_sim: t_{n+1} once step n is done.
Per macro step n: robots publish sim_state (control steps only) → the controller answers effort_command →
robots publish exchange → object_sim steps the FE object and answers grasp_load → robots integrate.
"""

from __future__ import annotations

from dataclasses import dataclass

from .scenario import Scenario

STATE_LABEL = "step,q,eta,eta_dot,u,wrench"
EFFORT_LABEL = "step,u"
EXCHANGE_LABEL = "step,p(3),R(9),v(3),w(3),a(3),alpha(3),Lambda(36),F-mu-nu(6)"
LOAD_LABEL = "step,force(3),moment(3)"

ROBOT_EXE, OBJECT_EXE, CONTROLLER_EXE, MONITOR_EXE, RECORDER_EXE = (
    "robot_sim", "object_sim", "controller", "stability_monitor", "recorder")


@dataclass(frozen=True)
class Steps:
    """Macro-step counts of a run: N steps of h [s]; control every ``control_every``, publish every ``every``."""

    n: int
    h: float
    control_every: int
    every: int

    def control_steps(self, include_end: bool = False):
        return range(0, self.n + (1 if include_end else 0), self.control_every)


def steps(scenario: Scenario, duration: float = 0.0) -> Steps:
    d = duration if duration > 0.0 else scenario.duration
    return Steps(int(round(d / scenario.macro_step)), scenario.macro_step,
                 int(round(1.0 / (scenario.control_hz * scenario.macro_step))),
                 int(round(1.0 / (scenario.publish_hz * scenario.macro_step))))


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph: executable, namespace, node name and its own parameters."""

    exe: str
    namespace: str
    name: str
    params: dict

    @property
    def fqn(self) -> str:
        return f"{self.namespace.rstrip('/')}/{self.name}"


def graph_nodes(scenario: Scenario, record: bool) -> list[NodeSpec]:
    """The processes a scenario needs: a robot_sim per robot, object_sim, the controller (carry tasks), the
    stability monitor and, when recording, the recorder (listed first: it must subscribe before the rest run)."""
    nodes = [NodeSpec(RECORDER_EXE, "/", "recorder", {})] if record else []
    nodes += [NodeSpec(ROBOT_EXE, f"/{e.name}", "robot_sim", {"robot": e.name}) for e in scenario.robots]
    nodes.append(NodeSpec(OBJECT_EXE, "/", "object_sim", {}))
    if scenario.task.kind == "carry":
        nodes.append(NodeSpec(CONTROLLER_EXE, "/", "controller", {}))
    nodes.append(NodeSpec(MONITOR_EXE, "/", "stability_monitor", {}))
    return nodes
