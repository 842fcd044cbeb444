"""`rms catalogue`'s grid and table (the runs themselves are the fidelity tests' and the
command's: 27 headless runs take minutes)."""

from __future__ import annotations

import tomllib

import pytest

from app.report.catalogue import FIGURES, FIXED_ENTRIES, SCENARIOS_DIR, entries, table

ZERO = {"count": 0, "total_s": 0.0, "longest_s": 0.0}


def test_every_figure_is_flown_as_written_slower_east_and_faster_south_west() -> None:
    grid = entries()
    assert len(grid) == 3 * (len(FIGURES) + len(FIXED_ENTRIES)) == 27
    assert len({(e.scenario, e.overrides) for e in grid}) == 27
    for name in FIGURES:
        written = tomllib.loads((SCENARIOS_DIR / f"{name}.toml").read_text())
        speed = written["aircraft"]["initial"]["airspeed_kt"]
        varied = [e.overrides for e in grid if e.scenario == name]
        assert varied[0] == ()
        slower, faster = (dict(o.split("=") for o in v) for v in varied[1:])
        assert float(slower["aircraft.initial.airspeed_kt"]) == pytest.approx(0.85 * speed, 0.01)
        assert float(faster["aircraft.initial.airspeed_kt"]) == pytest.approx(1.15 * speed, 0.01)
        assert (slower["aircraft.initial.heading_deg"], faster["aircraft.initial.heading_deg"]) == (
            "90", "225")  # fmt: skip


def test_the_table_shows_each_run_and_says_what_failed() -> None:
    def row(scenario, gross=ZERO, meant=ZERO, error="", violations=0):
        return {"scenario": scenario, "overrides": [], "gross_false_cues": gross,
                "reference_gross_false_cues": meant, "total_error": 12.34,
                "limit_violations": violations, "error": error}  # fmt: skip

    two = {"count": 2, "total_s": 1.02, "longest_s": 0.6}
    text = table([row("loop"), row("loop", two), row("loop", error="safe stop", gross=None),
                  row("roll", violations=3), row("roll"), row("roll", meant=two)])  # fmt: skip
    lines = text.splitlines()
    assert lines[2] == ("| loop | 0 / 12.3 | **1.02 s** (2) [reference 0] / 12.3 | "
                        "failed: safe stop |")  # fmt: skip
    assert lines[3] == ("| roll (300 kt 135°, 400 kt 300°) | 0 / 12.3, 3 limit violations | "
                        "0 / 12.3 | 0 [reference 1.02 s] / 12.3 |")  # fmt: skip
