"""Repeatability (app/qtg/repeatability.py): the QTG's stick file flown through the real pipeline
in lockstep repeats to the bit (the figure exactly 0), a flight that differs is told apart, and
in real time the default planner (the MPC) starts on its plans at the first tick, so its
flights repeat within the limit."""

from __future__ import annotations

from pathlib import Path

import pytest

from app import messages as m
from app.qtg.repeatability import LIMIT_M_S2, fly_file, max_deviation, summary
from app.report.metrics import run_metrics
from app.report.run_data import RunData, load_run

FLIGHT = ("duration_s=2",)


def flown(out: Path, index: int, overrides: tuple[str, ...] = FLIGHT) -> RunData:
    result, given = fly_file(index, overrides, out / str(index), realtime=False)
    assert result.completed, result.failure
    assert f"bus.run=qtg-repeatability-{index}" in given
    return load_run(out / str(index))


@pytest.fixture(scope="module")
def lockstep(tmp_path_factory: pytest.TempPathFactory) -> list[RunData]:
    out = tmp_path_factory.mktemp("repeatability")
    return [flown(out, index) for index in (1, 2, 3)]


def test_lockstep_flights_of_the_stick_file_repeat_exactly(lockstep: list[RunData]) -> None:
    deviation = max_deviation(lockstep)
    assert deviation["max_deviation_m_s2"] == 0.0
    assert deviation["by_axis_m_s2"] == {"x": 0.0, "y": 0.0, "z": 0.0}
    assert deviation["ticks"] == 500  # 2 s of 4 ms ticks, every one compared
    assert summary(deviation, [True, True, True])["pass"] is True
    assert summary(deviation, [True, False, True])["pass"] is False  # a run that failed


def test_a_flight_that_differs_is_told_apart(lockstep: list[RunData], tmp_path: Path) -> None:
    other = flown(tmp_path, 4, (*FLIGHT, "washout.k_acc=0.5"))
    deviation = max_deviation([*lockstep, other])
    assert deviation["max_deviation_m_s2"] > 0.0
    assert deviation["at_t_s"] > 0.0
    worse = deviation | {"max_deviation_m_s2": 2.0 * LIMIT_M_S2}
    assert summary(worse, [True] * 4)["pass"] is False


@pytest.mark.alone  # real time: the MPC keeps its period on a machine of its own (docstring)
def test_real_time_flights_with_the_mpc_start_on_its_plans_and_repeat(tmp_path: Path) -> None:
    """The MPC's plans 0 and 1 are made before the run (app/chain.py `prime_mpc`): no tick of a
    real-time flight goes without a plan, so its start does not depend on when the first solve
    ends (it did: 11-17 ticks braking, then a 3 m/s² step of the head's force into the plan,
    2.78 m/s² between runs). Part 60 qualifies the simulator on its own machine: shared with
    other tests, the solves fall behind (6 busy loops on 2 cores: 150-194 of 250 ticks on a late
    plan's stand-in, 0.35 m/s² between runs; a CI's suite 0.52), so the test runs alone."""
    overrides = ("duration_s=1", "planner.watchdog_s=0.25", "plant.command_timeout_s=0.25")
    runs, blocks = [], []
    for index in (1, 2, 3):
        result, given = fly_file(index, overrides, tmp_path / str(index))
        assert result.completed, result.failure
        assert "planner.kind=mpc" not in given  # the default planner
        data = load_run(tmp_path / str(index))
        block = run_metrics(result, "free_flight", given, data)["mpc"]
        # never without a plan (a late one, on a loaded machine, is stood in for by the last):
        # plans 0 and 1 are published before the launcher's start (app/mpc/service.py)
        start = next(c for c in data.controls if c.action is m.ControlAction.START)
        assert [p.index for p in data.plans[:2]] == [0, 1], [p.index for p in data.plans[:3]]
        assert max(p.stamp_ns for p in data.plans[:2]) < start.stamp_ns
        status = data.command.text["status"]
        assert "braking" not in status, (block["braking_ticks"], status.index("braking"))
        assert block["braking_ticks"] == 0 and block["preview_mismatches"] == 0, block
        runs.append(data)
        blocks.append({k: block[k] for k in ("late_plans", "fallback_ticks", "skipped_updates")})
    deviation = max_deviation(runs)
    assert deviation["ticks"] == 250
    assert deviation["max_deviation_m_s2"] <= LIMIT_M_S2, (deviation, blocks)
