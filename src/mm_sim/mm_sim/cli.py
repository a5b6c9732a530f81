"""The ``mm`` command.  ``mm sim SCENARIO [--duration S] [--record DIR] [--plot DIR]``.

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
    result = run_scenario(scenario, duration=args.duration, record=args.record)
    for line in summary_lines(result):
        print(line)
    if args.plot is not None:
        from .plots import plot_run
        for path in plot_run(result, Path(args.plot)):
            print(f"  plot: {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mm", description="Mobile manipulator team simulation tools.")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("sim", help="run a scenario in-process")
    sim.add_argument("scenario", type=Path, help="scenario YAML file")
    sim.add_argument("--duration", type=float, default=None, help="sim time [s] (default: the scenario's)")
    sim.add_argument("--record", type=Path, default=None, help="write a rosbag2 (MCAP) directory here")
    sim.add_argument("--plot", type=Path, default=None, help="write PNG plots into this directory")
    sim.set_defaults(func=_cmd_sim)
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
