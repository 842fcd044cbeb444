"""The launcher's judgement of a run from its genuine messages (app/bus/progress.py): who hung,
and whether the run completed, with which service, tick and why when it did not."""

from __future__ import annotations

import time

import pytest

from app import messages as m
from app.bus.progress import OUTPUTS, STALL_S, RunProgress

STEPS = 100
A = m.ControlAction


def _header(cls: type[m.Header], tick: int, **fields) -> m.Header:
    base = {"tick": tick, "t_s": 0.004 * tick, "stamp_ns": time.time_ns()}
    if cls is m.Command:
        fields.setdefault("status", m.PlannerStatus.TRACKING)
        z = (0.0,) * 7
        base.update(q=z, qd=z, qdd=z, tau=z, solve_time_us=1.0, active_constraints=())
    elif cls is m.PlantState:
        z = (0.0,) * 7
        base.update(q=z, qd=z, tau=z, p_WH=(0.0, 0.0, 0.0), q_WH=(1.0, 0.0, 0.0, 0.0),
                    f_H=(0.0, 0.0, 9.8), omega_H=(0.0, 0.0, 0.0))  # fmt: skip
    elif cls is m.Reference:
        base.update(p_WH=(0.0, 0.0, 0.0), q_WH=(1.0, 0.0, 0.0, 0.0), v_WH=(0.0, 0.0, 0.0),
                    omega_WH=(0.0, 0.0, 0.0), f_H=(0.0, 0.0, 9.8))  # fmt: skip
    elif cls is m.Cue:
        v = (0.0, 0.0, 0.0)
        base.update(f_A=v, omega_A=v, omega_dot_A=v, q_LA=(1.0, 0.0, 0.0, 0.0), euler_rad=v,
                    euler_rate_rad_s=v, altitude_m=1.0, airspeed_mps=1.0, load_factor=1.0,
                    phase="level")  # fmt: skip
    return cls(**base, **fields)


def _control(action: m.ControlAction, source: str = "launcher") -> m.Control:
    return m.Control(tick=0, t_s=0.0, stamp_ns=time.time_ns(), action=action, source=source)


def _stats(service: str, tick: int, **counters: float) -> m.ServiceStats:
    return m.ServiceStats(tick=tick, t_s=0.004 * tick, stamp_ns=time.time_ns(), service=service,
                          received=tick, dropped=0, invalid=0, deadline_misses=0,
                          latency_us_median=1.0, latency_us_p99=1.0,
                          counters=counters)  # fmt: skip


def _flown(progress: RunProgress, upto: dict[str, int]) -> None:
    progress.observe(_control(A.START))
    for tick in range(1, max(upto.values()) + 1):
        for service, cls in OUTPUTS.items():
            if tick <= upto[service]:
                progress.observe(_header(cls, tick))


def _ended(progress: RunProgress, final: dict[str, int]) -> None:
    progress.observe(_control(A.STOP))
    for service, tick in final.items():
        progress.observe(_stats(service, tick))


def test_a_run_every_service_ticked_to_the_end_of_and_reported_completed():
    progress = RunProgress(STEPS)
    _flown(progress, dict.fromkeys(OUTPUTS, STEPS))
    _ended(progress, dict.fromkeys((*OUTPUTS, "launcher"), STEPS))
    assert progress.verdict({}) is None


def test_held_plant_ticks_to_the_end_do_not_make_a_stopped_planner_complete():
    """The issue's run: the planner stopped at tick 40, the plant held on to the last tick."""
    progress = RunProgress(STEPS)
    _flown(progress, {"flight": STEPS, "washout": STEPS, "planner": 40, "plant": STEPS})
    _ended(progress, {"flight": STEPS, "washout": STEPS, "plant": STEPS})
    failure = progress.verdict({})
    assert failure is not None and failure.as_dict() == {
        "service": "planner",
        "tick": 40,
        "why": "its last planner/command was tick 40 of 100",
    }


def test_a_service_without_final_stats_did_not_complete():
    progress = RunProgress(STEPS)
    _flown(progress, dict.fromkeys(OUTPUTS, STEPS))
    _ended(progress, {"flight": STEPS, "washout": STEPS, "planner": STEPS})
    failure = progress.verdict({})
    assert (failure.service, failure.tick) == ("plant", STEPS)
    assert "no final stats" in failure.why


def test_a_death_comes_before_the_safe_stop_it_caused():
    progress = RunProgress(STEPS)
    _flown(progress, {"flight": 30, "washout": 30, "planner": 30, "plant": 30})
    progress.observe(_header(m.Command, 31, status=m.PlannerStatus.SAFE_STOP))
    progress.observe(_stats("planner", 31, safe_stop_reason_upstream_vanished=1.0))
    assert str(progress.verdict({"flight": "exit status -9"})) == (
        "flight at tick 30: exit status -9"
    )
    assert str(progress.verdict({})) == "planner at tick 31: safe stop (upstream_vanished)"


def test_a_stop_from_the_viewer_is_named():
    progress = RunProgress(STEPS)
    _flown(progress, dict.fromkeys(OUTPUTS, 50))
    progress.observe(_control(A.STOP, source="viewer"))
    assert str(progress.verdict({})) == "viewer at tick 50: stopped the run at tick 50"


@pytest.mark.parametrize(
    ("upto", "hung"),
    [
        ({"flight": 54, "washout": 54, "planner": 50, "plant": 50}, "planner"),  # lockstep
        ({"flight": 900, "washout": 900, "planner": 50, "plant": 900}, "planner"),  # real time
        ({"flight": 54, "washout": 54, "planner": 54, "plant": 50}, "plant"),
        ({"flight": 54, "washout": 50, "planner": 50, "plant": 50}, "washout"),
        ({"flight": 50, "washout": 50, "planner": 50, "plant": 50}, "flight"),
    ],
)
def test_the_service_furthest_behind_upstream_first_has_hung(upto, hung):
    progress = RunProgress(1000)
    _flown(progress, upto)
    moved_at = time.monotonic()
    assert progress.stalled(moved_at + STALL_S - 0.5) is None
    failure = progress.stalled(moved_at + STALL_S + 0.5)
    assert failure is not None and failure.service == hung
    assert failure.tick == upto[hung] and "hung" in failure.why
    assert progress.verdict({"planner": "exit status -9"}) is failure  # the cause, not the kill


@pytest.mark.parametrize(("stopped", "hung", "how"),
                         [(set(), "plant", "stopped or blocked"),
                          ({"planner"}, "planner", "its process is stopped"),
                          ({"viewer"}, "plant", "stopped or blocked")])  # fmt: skip
def test_a_service_whose_process_is_stopped_has_hung_whatever_the_ticks_say(stopped, hung, how):
    """Seen once in lockstep: the planner stopped while it sent command 261, the launcher's copy
    got out, the plant's did not. By the ticks the plant, one behind, has hung; the launcher
    sees the planner's process stopped (a service that is not in the pipeline tells nothing)."""
    upto = {"flight": 264, "washout": 264, "planner": 261, "plant": 260}
    progress = RunProgress(1000)
    _flown(progress, upto)
    asked = []

    def processes_stopped() -> set[str]:
        asked.append(True)
        return stopped

    assert progress.stalled(time.monotonic() + STALL_S - 0.5, processes_stopped) is None
    assert not asked  # the processes are looked at once the run has stalled, not before
    failure = progress.stalled(time.monotonic() + STALL_S + 0.5, processes_stopped)
    assert failure is not None and (failure.service, failure.tick) == (hung, upto[hung])
    assert failure.why.endswith(f"(hung: {how})"), failure.why


def test_no_stall_while_paused_braking_or_at_the_end():
    later = time.monotonic() + 10 * STALL_S
    paused = RunProgress(1000)
    _flown(paused, dict.fromkeys(OUTPUTS, 50))
    paused.observe(_control(A.PAUSE, source="viewer"))
    assert paused.stalled(later) is None
    paused.observe(_control(A.RESUME, source="viewer"))
    assert paused.stalled(time.monotonic() + STALL_S + 0.5) is not None
    braking = RunProgress(1000)
    _flown(braking, dict.fromkeys(OUTPUTS, 50))
    braking.observe(_header(m.Command, 51, status=m.PlannerStatus.SAFE_STOP))
    assert braking.stalled(later) is None
    done = RunProgress(STEPS)
    _flown(done, dict.fromkeys(OUTPUTS, STEPS))
    assert done.stalled(later) is None
