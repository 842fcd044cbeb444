"""What a service shell lets through, over a real Zenoh session, check by check in their order:
the tag (foreign), decoding, the tick (implausible, a replay), the stamp (a replayed control),
and which of them count as what; and which vanished tokens it believes (app/bus/service.py)."""

from __future__ import annotations

import time
import uuid

import msgspec
import pytest

from app import messages as m
from app.bus.auth import RunKey
from app.bus.clock import RunClock
from app.bus.config import BusConfig
from app.bus.faults import Poisoner
from app.bus.service import ServiceShell
from app.bus.session import open_session
from app.runtime import free_port

CLOCK = RunClock(dt=0.004, steps=1000, realtime=False, window_ticks=4)


def _reference(tick: int) -> m.Reference:
    return m.Reference(tick=tick, t_s=0.004 * tick, stamp_ns=time.time_ns(), p_WH=(1.0, 0.0, 2.0),
                       q_WH=(1.0, 0.0, 0.0, 0.0), v_WH=(0.0, 0.0, 0.0), omega_WH=(0.0, 0.0, 0.0),
                       f_H=(0.0, 0.0, 9.81))  # fmt: skip


@pytest.fixture
def bus():
    bus = BusConfig(run=f"shell{uuid.uuid4().hex[:8]}")
    session = open_session(bus)
    key = RunKey.generate()
    receiver = ServiceShell("receiver", session, bus, key, CLOCK)
    receiver.subscribe(m.Reference)
    receiver.subscribe(m.Control)
    publishers: dict[str, object] = {}

    def put(topic: str, payload: bytes, tag: bytes | None) -> m.Header | None:
        """Publish raw bytes with `tag` as attachment; what the receiver lets through."""
        expr = m.key(bus.run, topic)
        pub = publishers.setdefault(topic, session.declare_publisher(expr))
        pub.put(payload, attachment=tag)
        return receiver.receive(0.05)

    yield key, receiver, put
    receiver.close()
    session.close()


def _signed(key: RunKey, run: str, msg: m.Header, topic: str | None = None) -> tuple[bytes, bytes]:
    payload = m.encode(msg)
    return payload, key.signer(m.key(run, topic or msg.topic)).tag(payload)


def test_only_samples_tagged_for_this_run_and_key_expression_get_through(bus):
    key, receiver, put = bus
    run = receiver.bus.run
    payload, tag = _signed(key, run, _reference(1))
    assert put("washout/reference", payload, None) is None  # no tag
    assert put("washout/reference", payload, bytes(16)) is None  # a wrong one
    assert put("washout/reference", payload, tag[:8]) is None  # a truncated one
    other_run = _signed(key, "another-run", _reference(1))
    assert put("washout/reference", *other_run) is None  # same key, another run's key expr
    stranger = _signed(RunKey.generate(), run, _reference(1))
    assert put("washout/reference", *stranger) is None  # another run's key
    cue_tag = key.signer(m.key(run, "aircraft/cue")).tag(payload)
    assert put("washout/reference", payload, cue_tag) is None  # tagged for another topic
    assert receiver.counters.foreign == 6
    got = put("washout/reference", payload, tag)
    assert isinstance(got, m.Reference) and got.tick == 1
    c = receiver.counters
    assert (c.received, c.invalid, c.dropped, c.foreign) == (1, 0, 0, 6)


def test_a_genuine_tick_far_ahead_or_replayed_is_refused_and_moves_nothing(bus):
    key, receiver, put = bus
    run = receiver.bus.run
    first = _signed(key, run, _reference(1))
    assert put("washout/reference", *first).tick == 1
    assert put("washout/reference", *first) is None  # replayed: not after the last tick
    assert put("washout/reference", *_signed(key, run, _reference(1_000_001))) is None
    assert put("washout/reference", *_signed(key, run, _reference(6))) is None  # 5 ahead, W = 4
    c = receiver.counters
    assert (c.invalid, c.implausible, c.dropped) == (3, 2, 0)
    assert put("washout/reference", *_signed(key, run, _reference(2))).tick == 2
    assert put("washout/reference", *_signed(key, run, _reference(5))).tick == 5  # 3, 4 lost
    assert (c.received, c.invalid, c.implausible, c.dropped, c.foreign) == (3, 3, 2, 2, 0)


def test_a_genuine_control_replayed_later_is_refused(bus):
    key, receiver, put = bus
    run = receiver.bus.run
    resume = m.Control(tick=0, t_s=0.0, stamp_ns=time.time_ns(), action=m.ControlAction.RESUME,
                       source="viewer")  # fmt: skip
    pause = msgspec.structs.replace(resume, stamp_ns=resume.stamp_ns + 1,
                                    action=m.ControlAction.PAUSE)  # fmt: skip
    replay = _signed(key, run, resume)
    assert put("control", *replay).action is m.ControlAction.RESUME
    assert put("control", *_signed(key, run, pause)).action is m.ControlAction.PAUSE
    assert put("control", *replay) is None
    assert (receiver.counters.invalid, receiver.counters.foreign) == (1, 0)


def test_a_dropped_copy_of_a_token_is_no_death_and_a_dropped_token_is_one():
    """An outside peer declares a copy of the planner's token, held in the plant's own session,
    and drops it: Zenoh reports the token's DELETE to that session, the plant's shell asks and
    finds the planner's token still there. When the planner's goes, it has vanished."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    bus = BusConfig(run=f"alive{uuid.uuid4().hex[:8]}", listen=[endpoint])
    session = open_session(bus)
    key = RunKey.generate()
    planner = ServiceShell("planner", session, bus, key, CLOCK)
    plant = ServiceShell("plant", session, bus, key, CLOCK)
    plant.wake_on = frozenset({"planner"})
    outsider = Poisoner(bus.model_copy(update={"listen": [], "connect": [endpoint]}))
    try:
        planner.ready()
        outsider.pretend_alive("planner")
        time.sleep(0.3)
        outsider.pretend_death()
        deadline = time.monotonic() + 5.0
        while not plant.counters.extra.get("forged_vanishings") and time.monotonic() < deadline:
            time.sleep(0.02)
        assert plant.counters.extra.get("forged_vanishings") == 1.0
        assert plant.vanished == set() and plant.queue.empty()  # no wake-up either
        planner.close()
        t0 = time.monotonic()
        assert plant.receive(5.0) is None
        assert time.monotonic() - t0 < 4.0  # woken by the planner's vanishing, not the timeout
        assert plant.vanished == {"planner"}
    finally:
        outsider.close()
        plant.close()
        session.close()
