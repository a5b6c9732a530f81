"""PNG plots of a run (matplotlib is imported here only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_run(result, out_dir: Path) -> list[Path]:
    """Path in the plane (as seed 001 Figs. 5–6) and states over time, one pair per robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for r in result.robots:
        mm = r.mm
        t = np.array(r.t)
        q = np.array(r.q_hist)
        eta = np.array(r.eta_hist)
        u = np.array(r.u_hist)
        fig, ax = plt.subplots(figsize=(6, 6))
        ax.plot(q[:, 0], q[:, 1], lw=1.2)
        ax.plot(q[0, 0], q[0, 1], "go", label="start")
        ax.plot(q[-1, 0], q[-1, 1], "rs", label="end")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m] (world)")
        ax.set_ylabel("y [m] (world)")
        ax.set_title(f"{result.scenario.name}: {r.entry.name} mass-center path")
        ax.grid(True, alpha=0.3)
        ax.legend()
        p = out_dir / f"{r.entry.name}_path.png"
        fig.savefig(p, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(p)
        from mm_dynamics.dynamics import actuator_names

        fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
        axes[0].plot(t, q[:, 2], label="θ yaw")
        for k, g in enumerate(mm.groups):
            axes[0].plot(t, q[:, 3 + k], label=f"{g} steering")
        axes[0].set_ylabel("[rad]")
        for k in range(mm.n_mobility):
            axes[1].plot(t, eta[:, k], label=f"ξ{k + 1} mobility speed")
        axes[1].set_ylabel("[m/s]")
        for k, g in enumerate(mm.groups):
            axes[2].plot(t, eta[:, mm.eta_group0 + k], label=f"d{g}/dt")
        axes[2].set_ylabel("[rad/s]")
        for k, name in enumerate(actuator_names(mm)):
            axes[3].plot(t, u[:, k], label=name)
        axes[3].set_ylabel("[N m]")
        axes[3].set_xlabel("t [s] (sim time)")
        for a in axes:
            a.grid(True, alpha=0.3)
            if a.lines:
                a.legend(loc="upper right", fontsize=8)
        fig.suptitle(f"{result.scenario.name}: {r.entry.name} states")
        p = out_dir / f"{r.entry.name}_states.png"
        fig.savefig(p, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(p)
    return written


def plot_team(result, out_dir: Path) -> list[Path]:
    """PNG plots of a team run: grasp forces, object height and tracking error, utilization, and every
    robot's stability margins (minimum normal force, force-angle measure, ZMP margin) over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = np.array(result.t)
    loads = np.array(result.loads)
    robots = result.team.robots
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for k, r in enumerate(robots):
        ax[0].plot(t, -loads[:, k, 2], label=f"{r.name} ({r.grasp})")
    ax[0].plot(t, -loads[:, :, 2].sum(axis=1), "k--", label="sum")
    ax[0].set_ylabel("vertical grasp force [N]")
    ax[0].legend()
    ax[1].plot(t, [p[2] for p, _ in result.object_pose])
    ax[1].set_ylabel("object z [m]")
    err = np.array(result.tracking_error)
    ax2 = ax[2]
    ax2.plot(t, 1e3 * err[:, 0], label="position [mm]")
    ax2.plot(t, np.degrees(err[:, 1]), label="orientation [deg]")
    ax2.set_ylabel("tracking error")
    ax2.legend()
    ax[3].plot(t, result.utilization)
    ax[3].axhline(1.0, color="r", lw=0.8)
    ax[3].set_ylabel("max utilization [-]")
    ax[3].set_xlabel("t [s]")
    path = out_dir / f"{result.scenario.name}_team.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for k, r in enumerate(robots):
        reps = [row[k] for row in result.stability]
        ax[0].plot(t, [rep.min_normal for rep in reps], label=r.name)
        ax[1].plot(t, [rep.force_angle for rep in reps], label=r.name)
        ax[2].plot(t, [rep.zmp_margin for rep in reps], label=r.name)
    for a, lab in zip(ax, ("min wheel normal force [N]", "force-angle measure [N rad]", "ZMP margin [m]")):
        a.axhline(0.0, color="r", lw=0.8)
        a.set_ylabel(lab)
    ax[0].legend()
    ax[2].set_xlabel("t [s]")
    margins = out_dir / f"{result.scenario.name}_margins.png"
    fig.tight_layout()
    fig.savefig(margins, dpi=110)
    plt.close(fig)
    return [path, margins]
