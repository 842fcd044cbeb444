"""A service SIGKILLed mid-maneuver (layout 'processes', the overhead roll at t = 26 s).

Flight or washout dead: the planner notices at once (its shell wakes on the vanished liveliness
token; at worst the headless watchdog), brakes every joint to standstill within its limits and
reports safe_stop; over the whole run neither the commands nor the plant leave the limits.
"""

from __future__ import annotations

import numpy as np
import pytest
from runs import (
    ZERO_VIOLATIONS,
    assert_braked_to_rest,
    first_safe_stop_tick,
    run_pipeline,
    violations_from,
)

from app.bus.clock import HEADLESS_WATCHDOG_S
from app.planner.config import PlannerConfig
from app.robot import load_robot

KILL_AT_S = 26.0


@pytest.mark.parametrize("victim", ["flight", "washout"])
def test_upstream_killed_during_roll_safe_stops(tmp_path, victim):
    run = run_pipeline(tmp_path, "overhead", ("duration_s=30",), layout="processes",
                      kill={victim: KILL_AT_S})  # fmt: skip
    assert run.result.safe_stop and not run.result.completed
    failure = run.result.failure
    assert failure.service == victim and failure.why.startswith("exit status -9"), failure
    assert not any(f.startswith(("planner", "plant")) for f in run.result.failures)
    data = run.data
    planner = data.stats["planner"]
    assert planner.counters.get("safe_stop_reason_upstream_vanished") == 1.0
    # noticed within the watchdog: wall time from the victim's last output to the first stop
    status = np.array(data.command.text["status"])
    first_stop = np.flatnonzero(status == "safe_stop")[0]
    last_input = data.cue if victim == "flight" else data.reference
    noticed_s = (data.command["stamp_ns"][first_stop] - last_input["stamp_ns"][-1]) / 1e9
    assert 0.0 < noticed_s < HEADLESS_WATCHDOG_S, noticed_s
    assert data.command["t_s"][first_stop] >= KILL_AT_S - 0.5  # the roll was flown until then
    robot = load_robot()
    assert_braked_to_rest(data, robot.limits, PlannerConfig().brake_share)
    after = violations_from(data, first_safe_stop_tick(data) - 1)
    assert after == {"planner": ZERO_VIOLATIONS, "plant": ZERO_VIOLATIONS}
    assert run.metrics["limit_violations"] == {"planner": ZERO_VIOLATIONS, "plant": ZERO_VIOLATIONS}
    # the plant's last state is at rest where the last command put it
    assert np.all(np.abs(data.state["qd"][-1]) < 0.05 * robot.limits.qd_max)
