"""Service loops over a real Zenoh session: several in one thread (driver.Cooperative), one alone
(driver.run_alone), waits that run out, and messages kept while a loop waits for a stop."""

from __future__ import annotations

import threading
import time

import pytest

from app import messages as m
from app.bus.auth import RunKey
from app.bus.clock import RunClock
from app.bus.config import BusConfig
from app.bus.driver import Cooperative, run_alone
from app.bus.service import Inputs, ServiceShell
from app.bus.session import open_session

A = m.ControlAction
KEY = RunKey.generate()
CLOCK = RunClock(dt=0.004, steps=100, realtime=False, window_ticks=4)


def _control(action: m.ControlAction) -> m.Control:
    return m.Control(tick=0, t_s=0.0, stamp_ns=time.time_ns(), action=action, source="test")


@pytest.fixture
def session():
    s = open_session(BusConfig(run="driver-test"))
    yield s
    s.close()


def _sender(shell: ServiceShell, actions: list[m.ControlAction], log: list) -> Inputs:
    shell.ready()
    for action in actions:
        log.append(("send", action, threading.get_ident()))
        shell.publish(_control(action))
        yield 0.0  # give the others their turn


def _receiver(shell: ServiceShell, until: m.ControlAction, log: list) -> Inputs:
    shell.subscribe(m.Control)
    shell.ready()
    while True:
        msg = yield 5.0
        assert msg is not None, "the wait ran out: a published message never came"
        log.append(("got", msg.action, threading.get_ident()))
        if msg.action is until:
            return


def test_cooperative_loops_take_turns_in_one_thread_and_hand_over_each_message(session) -> None:
    bus = BusConfig(run="driver-test")
    group = Cooperative()
    log: list = []
    receiver = ServiceShell("receiver", session, bus, KEY, CLOCK, queue=group.queue)
    sender = ServiceShell("sender", session, bus, KEY, CLOCK, queue=group.queue)
    group.add(receiver, _receiver(receiver, A.STOP, log))
    group.add(sender, _sender(sender, [A.PAUSE, A.RESUME, A.STOP], log))
    group.run()
    sent = [e[1] for e in log if e[0] == "send"]
    got = [e[1] for e in log if e[0] == "got"]
    assert sent == got == [A.PAUSE, A.RESUME, A.STOP]
    assert len({e[2] for e in log}) == 1  # one thread ran both loops


def test_a_wait_that_runs_out_sends_none_after_its_timeout(session) -> None:
    group = Cooperative()
    shell = ServiceShell(
        "waiter", session, BusConfig(run="driver-test"), KEY, CLOCK, queue=group.queue
    )
    got: list = []

    def waiter() -> Inputs:
        shell.subscribe(m.Control)
        t0 = time.monotonic()
        got.append((yield 0.05))
        got.append(time.monotonic() - t0)

    group.add(shell, waiter())
    group.run()
    assert got[0] is None
    assert 0.05 <= got[1] < 0.5


def test_stop_arrives_keeps_what_came_before_the_stop_for_the_loop(session) -> None:
    """A loop that waits for a stop message (a peer vanished) sees every message received
    meanwhile afterwards, in order; the wait ends at the stop, not at its timeout."""
    bus = BusConfig(run="driver-test")
    shell = ServiceShell("waiter", session, bus, KEY, CLOCK)
    shell.subscribe(m.Control)
    publisher = ServiceShell("publisher", session, bus, KEY, CLOCK)
    seen: list = []

    def waiter() -> Inputs:
        t0 = time.monotonic()
        stopped = yield from shell.stop_arrives(5.0)
        seen.append((stopped, time.monotonic() - t0 < 4.0))
        while (msg := (yield 0.0)) is not None:
            seen.append(msg.action)

    for action in (A.PAUSE, A.RESUME, A.STOP):
        publisher.publish(_control(action))
    run_alone(shell, waiter())
    assert seen == [(True, True), A.PAUSE, A.RESUME, A.STOP]
