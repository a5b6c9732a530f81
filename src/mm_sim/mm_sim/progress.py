"""Progress of a run while it steps (``mm sim``, ``mm launch``): sim time, %, real-time factor, ETA.

On a terminal one line updated in place; otherwise (a log, CI) a line every ``every`` s of wall time.  Written
to stderr, so the run's summary on stdout stays as it was.  ``mm launch`` reads the numbers from the status
file the object node rewrites (``write_status``), not from a subscription: the display costs the graph
nothing.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

STATUS_NAME = "status.json"
STATUS_PERIOD = 0.5   # s of wall time between two rewrites of the status file


def write_status(run_dir: Path | str, step: int, steps: int, h: float, wall: float) -> None:
    """Rewrite ``<run_dir>/status.json`` atomically: macro step reached, of how many, step [s], stepping wall [s]."""
    path = Path(run_dir) / STATUS_NAME
    tmp = path.with_name(STATUS_NAME + ".part")
    tmp.write_text(json.dumps({"step": step, "steps": steps, "h": h, "wall_s": wall}))
    os.replace(tmp, path)


def read_status(run_dir: Path | str) -> dict | None:
    try:
        return json.loads((Path(run_dir) / STATUS_NAME).read_text())
    except (OSError, ValueError):
        return None


def _duration(s: float) -> str:
    s = max(0, int(round(s)))
    return f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"


class Progress:
    """``update(step, steps, h, wall)`` after a step; ``close()`` at the end.  ``stream`` (default stderr);
    ``tty`` whether it is a terminal (default: ask it)."""

    def __init__(self, label: str, stream=None, tty: bool | None = None, every: float = 5.0) -> None:
        self.label, self.stream = label, stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.every = every if not self.tty else 0.25
        self.last = -float("inf")
        self.shown = False

    def line(self, step: int, steps: int, h: float, wall: float) -> str:
        t, end = step * h, steps * h
        rtf = t / wall if wall > 0 else 0.0
        eta = (end - t) / rtf if rtf > 0 else float("inf")
        return (f"{self.label}: t = {t:.2f} / {end:g} s ({100 * step / max(steps, 1):.0f} %), "
                f"{rtf:.2f}x real time, ETA {_duration(eta) if eta != float('inf') else '?'}")

    def update(self, step: int, steps: int, h: float, wall: float) -> None:
        now = time.monotonic()
        if step <= 0 or now - self.last < self.every:
            return
        self.last = now
        text = self.line(step, steps, h, wall)
        if self.tty:
            self.stream.write("\r" + text + "\x1b[K")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.tty and self.shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
        self.shown = False
