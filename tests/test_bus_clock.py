"""How far ahead a tick may be (`clock.TickExpectation`): genuine streams always pass, however
late, stalled or lossy; a tick beyond the pacing is refused and moves nothing."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app import messages as m
from app.bus.clock import REALTIME_SLACK_TICKS, ImplausibleTick, RunClock, TickExpectation

DT = 0.004
DT_NS = round(DT * 1e9)
MS = 1_000_000


def _clock(realtime: bool, window: int = 4) -> RunClock:
    return RunClock(dt=DT, steps=100_000, realtime=realtime, window_ticks=window)


def _cue(tick: int) -> m.Header:
    return m.Header(tick=tick, t_s=tick * DT, stamp_ns=0)


def _control(action: m.ControlAction) -> m.Control:
    return m.Control(tick=0, t_s=0.0, stamp_ns=0, action=action, source="launcher")


def _passes(expect: TickExpectation, tick: int, arrival_ns: int) -> bool:
    try:
        expect.check(_cue(tick), arrival_ns)
    except ImplausibleTick:
        return False
    expect.accepted(tick)
    return True


@pytest.mark.parametrize("window", [1, 4, 16])
def test_lockstep_allows_the_credit_window_ahead_of_the_newest_tick_and_no_more(window):
    expect = TickExpectation(_clock(False, window), now_ns=0)
    assert _passes(expect, window, 0)  # the first `window - 1` lost
    assert not _passes(expect, 2 * window + 1, 0)
    assert expect.newest == window  # the refused tick moved nothing
    assert _passes(expect, 2 * window, 0)


def test_lockstep_refusal_names_the_tick_the_bound_and_the_window():
    expect = TickExpectation(_clock(False, 4), now_ns=0)
    with pytest.raises(ImplausibleTick, match=r"tick = 1000005: beyond 4, .*credit window 4"):
        expect.check(_cue(1_000_005), 0)


@settings(max_examples=200, deadline=None)
@given(
    start_to_flight_ns=st.integers(0, 20 * MS),
    ticks=st.lists(
        st.tuples(st.floats(0.0, 150.0), st.floats(0.0, 120.0), st.booleans()), max_size=300
    ),
)
def test_real_time_genuine_streams_always_pass(start_to_flight_ns, ticks):
    """The flight starts after `start` was published, publishes tick k at t0 + k·ΔT or later
    (`late`, ms), in order (a stall, then a catch-up burst); the samples reach the receiver in
    order, each `delay` ms late (a stalled receiver), some `lost`: every one that arrives
    passes."""
    start_ns = 10_000 * MS
    expect = TickExpectation(_clock(True), now_ns=start_ns - 3_000 * MS)  # built at start-up
    expect.control(_control(m.ControlAction.START), start_ns)
    t0 = start_ns + start_to_flight_ns
    published = arrived = 0
    for k, (late, delay, lost) in enumerate(ticks, start=1):
        published = max(published, t0 + k * DT_NS + round(late * MS))
        arrived = max(arrived, published + round(delay * MS))
        if not lost:
            assert _passes(expect, k, arrived), (k, arrived - start_ns)


def test_real_time_refuses_a_tick_ahead_of_the_schedule_since_start_by_more_than_the_slack():
    start_ns = 5_000 * MS
    expect = TickExpectation(_clock(True), now_ns=0)
    expect.control(_control(m.ControlAction.START), start_ns)
    at = start_ns + 100 * DT_NS  # tick 100 is due
    assert _passes(expect, 100 + REALTIME_SLACK_TICKS, at)
    assert not _passes(expect, 101 + REALTIME_SLACK_TICKS, at)
    assert not _passes(expect, 1_000_000, at)
    assert expect.newest == 100 + REALTIME_SLACK_TICKS


def test_a_later_start_does_not_move_the_schedule_once_ticks_came():
    """A second `start` (the viewer's button) mid-run: the flight keeps its schedule."""
    expect = TickExpectation(_clock(True), now_ns=0)
    expect.control(_control(m.ControlAction.START), 0)
    assert _passes(expect, 500, 500 * DT_NS)
    expect.control(_control(m.ControlAction.START), 500 * DT_NS)
    assert _passes(expect, 501, 501 * DT_NS)


@pytest.mark.parametrize("paused_s", [0.5, 60.0])
def test_after_a_pause_resume_re_anchors_and_the_bound_stays_tight(paused_s):
    expect = TickExpectation(_clock(True), now_ns=0)
    expect.control(_control(m.ControlAction.START), 0)
    for k in range(1, 251):
        assert _passes(expect, k, k * DT_NS)
    expect.control(_control(m.ControlAction.PAUSE), 250 * DT_NS)
    resume_ns = 250 * DT_NS + round(paused_s * 1e9)
    expect.control(_control(m.ControlAction.RESUME), resume_ns)
    # the flight got `resume` 2 ms after its stamp: tick 251 is due then, and so on
    t0 = resume_ns + 2 * MS - 251 * DT_NS
    for k in range(251, 501):
        assert _passes(expect, k, t0 + k * DT_NS)
    # however long the pause, a tick the old schedule would allow is refused now
    assert not _passes(expect, 500 + 2 * REALTIME_SLACK_TICKS, t0 + 500 * DT_NS)


def test_resume_without_a_pause_leaves_the_schedule():
    """The flight only re-anchors after a pause; a late flight catching up still passes."""
    expect = TickExpectation(_clock(True), now_ns=0)
    expect.control(_control(m.ControlAction.START), 0)
    assert _passes(expect, 10, 40 * DT_NS)  # 30 ticks late
    expect.control(_control(m.ControlAction.RESUME), 40 * DT_NS)
    assert all(_passes(expect, k, 41 * DT_NS) for k in range(12, 42, 2))  # a lossy catch-up
