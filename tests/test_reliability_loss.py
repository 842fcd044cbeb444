"""Lost and delayed samples (`[bus.faults]`, applied in ServiceShell.receive of real services).

10 % random loss of the cue at the washout: the run completes, every loss is counted as dropped
(and only the losses), the robot stays within its limits. A delay burst longer than the headless
watchdog on the planner's references: the planner safe-stops (reason watchdog) and brakes to rest.
"""

from __future__ import annotations

import numpy as np
from runs import ZERO_VIOLATIONS, assert_braked_to_rest, run_pipeline

from app.bus.clock import HEADLESS_WATCHDOG_S
from app.bus.config import FaultConfig
from app.bus.faults import ReceiveFaults
from app.planner.config import PlannerConfig
from app.robot import load_robot

LOSS = ("bus.faults.drop_share=0.1", 'bus.faults.topics=["aircraft/cue"]',
        'bus.faults.services=["washout"]', "bus.faults.seed=7", "bus.window_ticks=8")  # fmt: skip


def test_receive_faults_drop_their_share_of_the_named_topics_only():
    faults = ReceiveFaults(FaultConfig(drop_share=0.1, topics=["aircraft/cue"]), "washout")
    drops = [faults.admit("aircraft/cue").drop for _ in range(20000)]
    assert abs(np.mean(drops) - 0.1) < 0.01
    assert not any(faults.admit("plant/state").drop for _ in range(1000))
    untouched = ReceiveFaults(FaultConfig(drop_share=0.5, services=["planner"]), "washout")
    assert not any(untouched.admit("aircraft/cue").drop for _ in range(1000))


def test_ten_percent_cue_loss_completes_with_losses_counted(tmp_path):
    run = run_pipeline(tmp_path, "overhead", ("duration_s=8", *LOSS))
    assert run.result.completed and not run.result.failures, run.result.failures
    data = run.data
    steps = len(data.cue)
    lost = steps - len(data.reference)
    assert 0.07 * steps < lost < 0.13 * steps
    washout = data.stats["washout"]
    assert washout.dropped == lost and washout.invalid == 0
    assert data.stats["planner"].dropped == lost  # the gaps travel on as reference gaps
    assert run.metrics["limit_violations"]["plant"] == ZERO_VIOLATIONS
    assert run.metrics["limit_violations"]["planner"] == ZERO_VIOLATIONS


def test_delay_burst_beyond_the_watchdog_safe_stops(tmp_path):
    delay = (
        "bus.faults.delay_every=500",
        f"bus.faults.delay_s={HEADLESS_WATCHDOG_S + 1.0}",
        'bus.faults.services=["planner"]',
        'bus.faults.topics=["washout/reference"]',
    )
    run = run_pipeline(tmp_path, "overhead", ("duration_s=8", *delay))
    assert run.result.safe_stop
    failure = run.result.failure
    assert (failure.service, failure.why) == ("planner", "safe stop (watchdog)"), failure
    assert not run.result.failures, run.result.failures
    data = run.data
    assert data.stats["planner"].counters.get("safe_stop_reason_watchdog") == 1.0
    status = np.array(data.command.text["status"])
    assert data.command.tick[np.flatnonzero(status == "safe_stop")[0]] == 500
    assert_braked_to_rest(data, load_robot().limits, PlannerConfig().brake_share)
    assert run.metrics["limit_violations"]["plant"] == ZERO_VIOLATIONS
