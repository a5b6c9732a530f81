"""The progress line of ``mm sim`` / ``mm launch`` (``mm_sim.progress``): what it says, on a terminal and off one,
and the status file the object node rewrites for the launcher."""

from __future__ import annotations

import io

from mm_sim.progress import Progress, read_status, write_status


def test_progress_line_numbers():
    """400 of 1000 steps of 5 ms (2 of 5 s) in 4 s of wall time: 40 %, 0.5x real time, 3 s of sim left → 6 s."""
    out = io.StringIO()
    p = Progress("mm sim", stream=out, tty=False, every=0.0)
    p.update(0, 1000, 0.005, 0.0)            # nothing to say before the first step
    p.update(400, 1000, 0.005, 4.0)
    assert out.getvalue() == "mm sim: t = 2.00 / 5 s (40 %), 0.50x real time, ETA 6 s\n"
    p.update(400, 1000, 0.005, 0.1)
    assert out.getvalue().splitlines()[-1].endswith("20.00x real time, ETA 0 s")


def test_progress_on_a_terminal_is_one_line_rewritten_and_cleared():
    out = io.StringIO()
    p = Progress("mm launch", stream=out, tty=True)
    p.update(10, 100, 0.01, 1.0)
    p.last = -1e9                            # the next update is due
    p.update(90, 100, 0.01, 9.0)
    p.close()
    text = out.getvalue()
    assert "\n" not in text and text.count("\r") == 3 and text.endswith("\r\x1b[K")
    assert "t = 0.90 / 1 s (90 %), 0.10x real time, ETA 1 s" in text


def test_progress_every_five_seconds_off_a_terminal():
    out = io.StringIO()
    p = Progress("mm sim", stream=out, tty=False)
    for step in range(1, 50):
        p.update(step, 100, 0.01, 0.01 * step)
    assert len(out.getvalue().splitlines()) == 1   # the first, then nothing for 5 s of wall time


def test_status_file_round_trip(tmp_path):
    assert read_status(tmp_path) is None
    write_status(tmp_path, 120, 5600, 0.005, 1.5)
    assert read_status(tmp_path) == {"step": 120, "steps": 5600, "h": 0.005, "wall_s": 1.5}
    assert [f.name for f in tmp_path.iterdir()] == ["status.json"]
