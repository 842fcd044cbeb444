"""OMCT: the sine fit, the frequency grid, and the quick test through the real cores."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from app.report.omct import (
    FREQUENCIES_RAD_S,
    describing_function,
    fit_phasor,
    omct_command,
    windows,
)


def test_twelve_frequencies_in_fifth_decades() -> None:
    assert len(FREQUENCIES_RAD_S) == 12
    assert FREQUENCIES_RAD_S[0] == pytest.approx(0.1)
    assert FREQUENCIES_RAD_S[-1] == pytest.approx(15.85, abs=0.01)
    assert np.allclose(np.diff(np.log10(FREQUENCIES_RAD_S)), 0.2)


def test_fit_recovers_gain_and_phase_under_offset_and_drift() -> None:
    w = 2.0
    t = np.arange(0.0, 4 * math.pi / w, 0.004)
    u = 0.7 * np.sin(w * t)
    y = 1.4 * np.sin(w * t - math.radians(30.0)) + 3.0 + 0.1 * t
    h = describing_function(t, u, y, w)
    assert abs(h) == pytest.approx(2.0, rel=1e-6)
    assert math.degrees(np.angle(h)) == pytest.approx(-30.0, abs=1e-4)
    assert abs(fit_phasor(t, u, w)) == pytest.approx(0.7)


def test_windows_are_whole_periods_of_at_least_the_minimum() -> None:
    for w in (0.1, 3.0, 15.85):
        settle, window = windows(w, 1.0, 4.0)
        period = 2 * math.pi / w
        assert window >= 4.0 and settle >= period
        assert window / period == pytest.approx(round(window / period))


def test_quick_omct_through_the_cores(tmp_path: Path) -> None:
    paths = omct_command(tmp_path, quick=True)
    assert [p.name for p in paths] == ["omct.csv", "omct.json", "omct_bode.png"]
    rows = json.loads((tmp_path / "omct.json").read_text())
    assert {r["test"] for r in rows} == {"p→p", "f_y→f_y", "roll→f_y", "f_y→roll"}
    for r in rows:
        if r["test"] in ("p→p", "f_y→f_y"):  # above the washout's corner: nearly 1, in phase
            assert 0.75 < r["gain"] < 1.25, r
            assert abs(r["phase_deg"]) < 45.0, r
    assert len((tmp_path / "omct.csv").read_text().splitlines()) == len(rows) + 1
