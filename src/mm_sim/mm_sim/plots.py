"""Figures of a run, from its bag: one code path for ``mm plot BAG``, ``mm sim --plot`` and ``mm launch --plot``
(matplotlib is imported here only).

``figures(bag)`` builds matplotlib figures from the recorded topics and the run's description in the bag's
``custom_data`` (scenario name, task phases, grasp-force limit: ``scenario.run_description``); ``plot_bag``
writes them as PNG.  Every figure is titled with the scenario, every axis has one quantity and its unit,
limits are legend entries, and task phases are shaded and named.

Team bags (with /object/pose): ``<scenario>_paths`` (top-down: every base's mass-center path, the object's and
the desired object path), ``<scenario>_object`` (object height, position and orientation tracking error),
``<scenario>_loads`` (grasp forces with the limit, object utilization with its limit 1), ``<scenario>_margins``
(per robot: minimum wheel normal force with N_min, friction utilization, force-angle measure, ZMP margin).
Single-robot bags (Example 1): ``<robot>_path`` and ``<robot>_states`` (yaw, steering angle, speed, yaw and
steering rates, efforts — each on its own axis).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .bag.reader import bag_info, custom_data, decoded_messages

PHASE_COLORS = {"hold": "#dddddd", "lift": "#cfe3f7", "drive": "#d9f2d0", "set-down": "#f7e3cf"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _shade(ax, phases, label: bool) -> None:
    """Shade and (on the top axis) name the task's phases."""
    for name, a, b in phases:
        if b <= a:
            continue
        ax.axvspan(a, b, color=PHASE_COLORS.get(name, "#eeeeee"), alpha=0.6, lw=0, zorder=0)
        if label:
            ax.text(0.5 * (a + b), 1.01, name, transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                    fontsize=8)


def _finish(fig, axes, phases, title: str) -> None:
    for k, ax in enumerate(axes):
        _shade(ax, phases, label=k == 0)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s] (sim time)")
    fig.suptitle(title)
    fig.tight_layout()


def _top_down(fig, ax, title: str) -> None:
    """A view of the ground plane from above: equal axes in world metres."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m] (world)")
    ax.set_ylabel("y [m] (world)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()


def figures(bag: Path | str) -> dict[str, object]:
    """{file stem: matplotlib Figure} of every figure of the bag (see the module docstring)."""
    info = bag_info(bag)
    meta = custom_data(bag)
    name = meta.get("mm.scenario") or Path(bag).name
    phases = [tuple(p) for p in json.loads(meta.get("mm.phases", "[]"))]
    topics = {t.name: t.type for t in info.topics}
    robots = sorted({t.split("/")[1] for t in topics if t.endswith("/odom")})
    if "/object/pose" in topics:
        return _team_figures(bag, name, phases, robots, topics, meta)
    return _robot_figures(bag, name, robots)


def plot_bag(bag: Path | str, out_dir: Path | str) -> list[Path]:
    """Write every figure of ``figures(bag)`` as ``out_dir/<stem>.png``; returns the paths."""
    plt = _plt()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for stem, fig in figures(bag).items():
        path = out_dir / f"{stem}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written


def _team_figures(bag, name: str, phases, robots: list[str], topics: dict, meta: dict) -> dict:
    plt = _plt()
    wanted = ["/object/pose", "/object/desired_pose", "/object/tracking_error", "/object/utilization"]
    wanted += [f"/{r}/{k}" for r in robots for k in ("odom", "grasp_wrench", "stability")]
    data = decoded_messages(bag, [t for t in wanted if t in topics])
    out = {}

    # top-down paths
    fig, ax = plt.subplots(figsize=(7, 7))
    for r in robots:
        xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in data[f"/{r}/odom"]])
        ax.plot(xy[:, 0], xy[:, 1], lw=1.2, label=f"{r} base (mass center)")
        ax.plot(*xy[0], "o", color=ax.lines[-1].get_color(), ms=4)
    for topic, style, label in (("/object/desired_pose", "k--", "object, desired"),
                                ("/object/pose", "m-", "object (mass center)")):
        xy = np.array([[m.pose.position.x, m.pose.position.y] for _, m in data[topic]])
        ax.plot(xy[:, 0], xy[:, 1], style, lw=1.0, label=label)
        ax.plot(*xy[0], "o", color=ax.lines[-1].get_color(), ms=4)
    _top_down(fig, ax, f"{name}: paths seen from above (dots: start)")
    out[f"{name}_paths"] = fig

    # the object: height and tracking errors
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    t = np.array([_stamp(m) for _, m in data["/object/pose"]])
    axes[0].plot(t, [m.pose.position.z for _, m in data["/object/pose"]], label="object")
    td = np.array([_stamp(m) for _, m in data["/object/desired_pose"]])
    axes[0].plot(td, [m.pose.position.z for _, m in data["/object/desired_pose"]], "k--", lw=0.8, label="desired")
    axes[0].set_ylabel("object height z [m]")
    err = np.array([list(m.data) for _, m in data["/object/tracking_error"]])
    te = np.array([s for s, _ in data["/object/tracking_error"]])
    axes[1].plot(te, 1e3 * err[:, 0], label="position error")
    axes[1].set_ylabel("position error [mm]")
    axes[2].plot(te, np.degrees(err[:, 1]), color="C1", label="orientation error")
    axes[2].set_ylabel("orientation error [deg]")
    _finish(fig, axes, phases, f"{name}: object pose against the task")
    out[f"{name}_object"] = fig

    # grasp loads and utilization
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for r in robots:
        msgs = data[f"/{r}/grasp_wrench"]
        tw = np.array([_stamp(m) for _, m in msgs])
        f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for _, m in msgs])
        axes[0].plot(tw, np.linalg.norm(f, axis=1), label=f"{r}: |force|")
        axes[0].plot(tw, -f[:, 2], "--", color=axes[0].lines[-1].get_color(), lw=0.8, label=f"{r}: vertical (up)")
    limit = meta.get("mm.grasp_force_limit", "")
    if limit:
        axes[0].axhline(float(limit), color="r", lw=0.8, label=f"grasp-force limit {float(limit):g} N")
    axes[0].set_ylabel("grasp force [N]")
    util = data["/object/utilization"]
    tu = np.array([s for s, _ in util])
    axes[1].plot(tu, [m.data[0] for _, m in util], "k", label="max")
    dims = util[0][1].layout.dim if util else []
    if len(dims) >= 3:
        grasps = dims[1].label.split(":", 1)[-1].split(",") if dims[1].size else []
        for j, g in enumerate(grasps):
            axes[1].plot(tu, [m.data[1 + j] for _, m in util], lw=0.8, label=f"grasp {g} (force / limit)")
        n0 = 1 + len(grasps)
        if dims[2].size:
            axes[1].plot(tu, [max(m.data[n0:]) for _, m in util], lw=0.8, label="elements (von Mises / limit)")
    axes[1].axhline(1.0, color="r", lw=0.8, label="limit (utilization 1)")
    axes[1].set_ylabel("utilization [-]")
    _finish(fig, axes, phases, f"{name}: grasp loads and object utilization")
    out[f"{name}_loads"] = fig

    # stability margins per robot (layout of mm_controller.stability.StabilityReport.vector)
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for k, r in enumerate(robots):
        msgs = data[f"/{r}/stability"]
        ts = np.array([s for s, _ in msgs])
        v = np.array([list(m.data) for _, m in msgs])
        c = f"C{k}"
        axes[0].plot(ts, v[:, 1], color=c, label=f"{r}: min wheel normal force")
        axes[0].plot(ts, v[:, 1] - v[:, 2], ":", color=c, lw=0.8, label=f"{r}: N_min (floor)")
        axes[1].plot(ts, v[:, 3], color=c, label=f"{r}")
        axes[2].plot(ts, v[:, 4], color=c, label=f"{r}")
        axes[3].plot(ts, v[:, 5], color=c, label=f"{r}")
    axes[1].axhline(1.0, color="r", lw=0.8, label="limit (skid at 1)")
    axes[2].axhline(0.0, color="r", lw=0.8, label="tipping (0)")
    axes[3].axhline(0.0, color="r", lw=0.8, label="support polygon edge (0)")
    axes[0].set_ylabel("normal force [N]")
    axes[1].set_ylabel("friction utilization [-]")
    axes[2].set_ylabel("force-angle measure [N rad]")
    axes[3].set_ylabel("ZMP margin [m]")
    _finish(fig, axes, phases, f"{name}: stability margins per robot")
    out[f"{name}_margins"] = fig
    return out


def _robot_figures(bag, name: str, robots: list[str]) -> dict:
    plt = _plt()
    data = decoded_messages(bag, [f"/{r}/{k}" for r in robots for k in ("odom", "joint_states")])
    out = {}
    for r in robots:
        odom = [m for _, m in data[f"/{r}/odom"]]
        t = np.array([_stamp(m) for m in odom])
        xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in odom])
        fig, ax = plt.subplots(figsize=(6, 6))
        ax.plot(xy[:, 0], xy[:, 1], lw=1.2, label="mass-center path")
        ax.plot(*xy[0], "go", label="start")
        ax.plot(*xy[-1], "rs", label="end")
        _top_down(fig, ax, f"{name}: {r} path seen from above")
        out[f"{r}_path"] = fig

        js = [m for _, m in data[f"/{r}/joint_states"]]
        names = list(js[0].name) if js else []
        pos = np.array([list(m.position) for m in js])
        vel = np.array([list(m.velocity) for m in js])
        eff = np.array([list(m.effort) for m in js])
        tj = np.array([_stamp(m) for m in js])
        steer = [i for i, n in enumerate(names) if n.endswith("_steer")]
        fig, axes = plt.subplots(6, 1, figsize=(9, 13), sharex=True)
        axes[0].plot(t, np.unwrap([_yaw(m.pose.pose.orientation) for m in odom]), label="θ (yaw of the base)")
        axes[0].set_ylabel("yaw θ [rad]")
        for i in steer:
            axes[1].plot(tj, pos[:, i], label=names[i])
        axes[1].set_ylabel("steering angle [rad]")
        axes[2].plot(t, [m.twist.twist.linear.x for m in odom], label="v_x of the mass center ({v})")
        axes[2].set_ylabel("speed [m/s]")
        axes[3].plot(t, [m.twist.twist.angular.z for m in odom], label="ω (yaw rate)")
        axes[3].set_ylabel("yaw rate [rad/s]")
        for i in steer:
            axes[4].plot(tj, vel[:, i], label=names[i])
        axes[4].set_ylabel("steering rate [rad/s]")
        for i, n in enumerate(names):
            if eff.size and np.abs(eff[:, i]).max() > 0.0:
                axes[5].plot(tj, eff[:, i], label=n)
        axes[5].set_ylabel("effort [N m]")
        _finish(fig, axes, [], f"{name}: {r} states")
        out[f"{r}_states"] = fig
    return out
