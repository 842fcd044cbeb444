"""An emergency stop on the control topic during the overhead roll brings the cell to rest within
the braking time, every joint within its limits."""

from __future__ import annotations

from runs import (
    ZERO_VIOLATIONS,
    OnceAt,
    assert_braked_to_rest,
    first_safe_stop_tick,
    poisoner_and_overrides,
    run_pipeline,
    violations_from,
)

from app import messages as m
from app.planner.config import PlannerConfig
from app.robot import load_robot

STOP_AT_S = 26.0


def test_emergency_stop_during_roll_brakes_to_rest(tmp_path):
    poisoner, overrides = poisoner_and_overrides("estop")
    press = OnceAt(
        STOP_AT_S, lambda s: poisoner.control(m.ControlAction.EMERGENCY_STOP, s.tick, s.t_s)
    )
    try:
        run = run_pipeline(tmp_path, "overhead", ("duration_s=30", *overrides), monitor=press,
                           key=poisoner.key)  # fmt: skip
    finally:
        poisoner.close()
    assert run.result.safe_stop and not run.result.completed
    failure = run.result.failure
    assert (failure.service, failure.why) == ("planner", "safe stop (emergency_stop)"), failure
    assert not run.result.failures, run.result.failures
    data = run.data
    assert data.stats["planner"].counters.get("safe_stop_reason_emergency_stop") == 1.0
    assert any(c.action is m.ControlAction.EMERGENCY_STOP for c in data.controls)
    # the planner stopped within a window of the press (lockstep: the flight leads by W ticks)
    assert 0 < first_safe_stop_tick(data) - press.done.tick <= 64
    assert_braked_to_rest(data, load_robot().limits, PlannerConfig().brake_share)
    after = violations_from(data, first_safe_stop_tick(data) - 1)
    assert after == {"planner": ZERO_VIOLATIONS, "plant": ZERO_VIOLATIONS}
    assert run.metrics["limit_violations"] == {"planner": ZERO_VIOLATIONS, "plant": ZERO_VIOLATIONS}
