"""The ``mm`` command.

``mm sim SCENARIO [--duration S] [--record DIR] [--plot DIR] [--coupling cosim|monolithic|bare]``
``mm launch SCENARIO [--duration S] [--record DIR] [--run-dir DIR]`` (the node graph, separate processes)
``mm object modes OBJECT.yaml [--free | --clamp REGION] [-n N]``

Bad input is reported as ``mm: error: FILE: KEY: reason`` on one line, exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mm_dynamics.errors import ConfigError


def _cmd_sim(args: argparse.Namespace) -> int:
    from .runner import run_scenario, summary_lines
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.record is not None and Path(args.record).exists() and any(Path(args.record).iterdir()):
        raise ConfigError(str(args.record), "--record", "directory exists and is not empty")
    from . import plots

    if scenario.object is not None:
        from .team_runner import run_team, team_summary_lines

        result = run_team(scenario, duration=args.duration, record=args.record, scheme=args.coupling)
        lines, plot = team_summary_lines(result), plots.plot_team
    else:
        if args.coupling is not None:
            raise ConfigError(str(args.scenario), "--coupling", "only for scenarios with an object")
        result = run_scenario(scenario, duration=args.duration, record=args.record)
        lines, plot = summary_lines(result), plots.plot_run
    for line in lines:
        print(line)
    if args.plot is not None:
        for path in plot(result, Path(args.plot)):
            print(f"  plot: {path}")
    return 0


def _cmd_launch(args: argparse.Namespace) -> int:
    from .launch import launch

    return launch(args.scenario, args.duration or 0.0, args.record, args.run_dir).code


def _cmd_object_modes(args: argparse.Namespace) -> int:
    from mm_object_fem.model import load_object
    from mm_object_fem.modes import natural_modes

    if args.n < 1:
        raise ConfigError("-n", "-n", "must be at least 1")
    obj = load_object(args.object)
    modes = natural_modes(obj, args.n, clamp=args.clamp)
    where = f"clamped at grasp {args.clamp!r}" if args.clamp else "free-free"
    print(f"{obj.spec.name}: {obj.n_nodes} nodes, {len(obj.cells)} {obj.kind} elements, "
          f"{obj.ndof} DOF, mass {obj.total_mass():.4g} kg, {where}")
    print(f"{'mode':>4}  {'frequency [Hz]':>15}  type")
    for i, (f, kind) in enumerate(zip(modes.frequencies, modes.types), start=1):
        print(f"{i:>4}  {f:>15.6g}  {kind}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``mm: error: ...``, exit status 2) instead of usage + error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"mm: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="mm", description="Mobile manipulator team simulation tools.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sim = sub.add_parser("sim", help="run a scenario in-process")
    sim.add_argument("scenario", type=Path, help="scenario YAML file")
    sim.add_argument("--duration", type=float, default=None, help="sim time [s] (default: the scenario's)")
    sim.add_argument("--record", type=Path, default=None, help="write a rosbag2 (MCAP) directory here")
    sim.add_argument("--plot", type=Path, default=None, help="write PNG plots into this directory")
    sim.add_argument("--coupling", choices=("cosim", "monolithic", "bare"), default=None,
                     help="team scenarios: robot-object coupling (default: the scenario's)")
    sim.set_defaults(func=_cmd_sim)
    lau = sub.add_parser("launch", help="run a team scenario through the ROS 2 node graph (one process per node)")
    lau.add_argument("scenario", type=Path, help="scenario YAML file (with an object)")
    lau.add_argument("--duration", type=float, default=None, help="sim time [s] (default: the scenario's)")
    lau.add_argument("--record", type=Path, default=None, help="record every topic into this rosbag2 directory")
    lau.add_argument("--run-dir", type=Path, default=None,
                     help="params files, logs and result files (default: a new temporary directory)")
    lau.set_defaults(func=_cmd_launch)
    obj = sub.add_parser("object", help="deformable-object tools")
    obj_sub = obj.add_subparsers(dest="object_command", required=True, parser_class=_Parser)
    modes = obj_sub.add_parser("modes", help="natural frequencies of an object file")
    modes.add_argument("object", type=Path, help="object YAML file")
    group = modes.add_mutually_exclusive_group()
    group.add_argument("--free", action="store_true", help="free-free (default)")
    group.add_argument("--clamp", metavar="REGION", default=None, help="clamp the nodes of this grasp region")
    modes.add_argument("-n", type=int, default=10, help="number of modes (default 10)")
    modes.set_defaults(func=_cmd_object_modes)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "duration", None) is not None and not args.duration > 0:
        parser.error("--duration must be positive")
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"mm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
