"""The gross false cue rule on constructed signals: angle, both magnitudes, duration, the
negative-G exception, and its summary in metrics.json."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.report.gross_false_cues import (
    MIN_DURATION_S,
    angles_deg,
    gross_false_cue_intervals,
    runs,
    summary,
)
from app.report.metrics import fidelity
from app.report.run_data import RunData, Series

DT = 0.004
G = 9.81


def _turning(angle_deg: np.ndarray, magnitude: float = G) -> np.ndarray:
    """Forces of `magnitude` turned by angle_deg from +z about x, (n, 3)."""
    a = np.radians(angle_deg)
    return magnitude * np.column_stack([np.zeros_like(a), np.sin(a), np.cos(a)])


def test_runs_of_true() -> None:
    assert runs(np.array([0, 1, 1, 0, 1], bool)) == [(1, 3), (4, 5)]
    assert runs(np.zeros(3, bool)) == []


def test_angles_between_forces_whatever_their_magnitudes() -> None:
    turned = np.array([0.0, 30.0, 90.0, 150.0, 180.0])
    angles = angles_deg(_turning(np.zeros(5), 2.0), _turning(turned, 20.0), np.full(5, 2.0),
                        np.full(5, 20.0))  # fmt: skip
    np.testing.assert_allclose(angles, turned, atol=1e-6)
    vanished = angles_deg(np.zeros((1, 3)), _turning(np.zeros(1)), np.zeros(1), np.full(1, G))
    assert vanished.tolist() == [90.0]  # no direction


@pytest.mark.parametrize(("angle", "false"), [(89.0, False), (91.0, True), (180.0, True)])
def test_more_than_ninety_degrees_apart_is_false(angle: float, false: bool) -> None:
    n = 200  # 0.8 s
    aircraft = _turning(np.zeros(n))
    delivered = _turning(np.full(n, angle))
    assert bool(gross_false_cue_intervals(aircraft, delivered, DT)) is false


def test_both_forces_must_exceed_three_mps2() -> None:
    n = 200
    up, down = _turning(np.zeros(n)), _turning(np.full(n, 180.0))
    assert gross_false_cue_intervals(up, down, DT) == [(0, n)]
    assert gross_false_cue_intervals(0.29 * up, down, DT) == []  # 2.8 m/s²: near 0 g
    assert gross_false_cue_intervals(up, 0.29 * down, DT) == []
    assert gross_false_cue_intervals(0.32 * up, 0.32 * down, DT) == [(0, n)]


def test_only_intervals_longer_than_the_minimum_count() -> None:
    n = 500
    aircraft = _turning(np.zeros(n))
    delivered = aircraft.copy()
    short = round(MIN_DURATION_S / DT)  # exactly 0.3 s: not longer
    delivered[10 : 10 + short] *= -1.0
    delivered[200 : 200 + short + 1] *= -1.0  # 0.304 s
    assert gross_false_cue_intervals(aircraft, delivered, DT) == [(200, 201 + short)]


def test_negative_g_trade_is_exempt_where_marked() -> None:
    n = 300
    push = _turning(np.full(n, 180.0), 1.2 * G)  # the aircraft pushes: f_z < 0
    upright = _turning(np.zeros(n))  # the cell stays upright (Fig. 7)
    exempt = np.zeros(n, bool)
    exempt[:150] = True
    assert gross_false_cue_intervals(push, upright, DT, exempt) == [(150, 300)]
    assert gross_false_cue_intervals(push, upright, DT, np.ones(n, bool)) == []


def test_a_slow_roll_against_a_fixed_force_turns_false_past_ninety_degrees() -> None:
    n = 1000  # the cell rolls 0 → 180° in 4 s while the aircraft's force stays seat-ward
    cell = np.linspace(0.0, 180.0, n)
    intervals = gross_false_cue_intervals(_turning(np.zeros(n)), _turning(cell), DT)
    assert len(intervals) == 1
    start, end = intervals[0]
    assert cell[start] == pytest.approx(90.0, abs=0.2)
    assert end == n
    assert summary(intervals, DT) == {
        "count": 1,
        "total_s": pytest.approx((end - start) * DT),
        "longest_s": pytest.approx((end - start) * DT),
    }


def _run(
    f_A: np.ndarray,
    f_H: np.ndarray,
    compensated: np.ndarray | None,
    meant: np.ndarray | None = None,
) -> RunData:
    """A recording of the cue f_A, the head IMU f_H and, if given, the reference's trade flags
    `compensated` and the specific force it meant, `meant` (n, 3)."""
    n = len(f_A)
    tick = np.arange(1, n + 1)
    zeros = np.zeros((n, 3))
    cue = Series(tick, {"t_s": tick * DT, "f_A": f_A, "omega_A": zeros}, {})
    state = Series(tick, {"f_H": f_H, "omega_H": zeros}, {})
    fields = {} if compensated is None else {"negative_g_compensated": compensated.astype(float)}
    if meant is not None:
        fields["f_H"] = meant
    reference = Series(tick if fields else tick[:0], fields, {})
    empty = Series(np.zeros(0, dtype=np.int64), {}, {})
    return RunData(cue=cue, reference=reference, command=empty, state=state)


def test_fidelity_block_reports_them_and_honours_the_recorded_trade() -> None:
    n = 500
    push = _turning(np.full(n, 180.0), 1.2 * G)
    upright = _turning(np.zeros(n))
    block = fidelity(_run(push, upright, None), 0.17, math.radians(3.0), 0.1)
    assert block["gross_false_cues"] == {
        "count": 1,
        "total_s": pytest.approx(2.0),
        "longest_s": pytest.approx(2.0),
    }
    traded = fidelity(_run(push, upright, np.ones(n, bool)), 0.17, math.radians(3.0), 0.1)
    assert traded["gross_false_cues"]["count"] == 0
    # the trade covers only negative g: the same cell against a seat-ward aircraft is false
    flipped = fidelity(_run(upright, -upright, np.ones(n, bool)), 0.17, math.radians(3.0), 0.1)
    assert flipped["gross_false_cues"]["count"] == 1


def test_the_reference_s_own_gross_false_cues_are_told_apart_from_the_robot_s() -> None:
    """The washout meant the aircraft's force, the robot delivered the other way: a gross false
    cue of the head IMU, none of the reference; a reference that means it itself has one."""
    n = 500
    upright = _turning(np.zeros(n))
    rolled = _turning(np.full(n, 120.0))
    no_trade = np.zeros(n, bool)
    robot = fidelity(_run(upright, rolled, no_trade, meant=upright), 0.17, math.radians(3.0), 0.1)
    assert robot["gross_false_cues"]["count"] == 1
    assert robot["reference_gross_false_cues"] == {"count": 0, "total_s": 0.0, "longest_s": 0.0}
    meant = fidelity(_run(upright, rolled, no_trade, meant=rolled), 0.17, math.radians(3.0), 0.1)
    assert meant["reference_gross_false_cues"]["total_s"] == pytest.approx(2.0)
