"""Poisoned and random payloads on the real keys of a running pipeline: refused, counted, unused.

A poisoner session holding the run key (an insider: a faulty service of the run, so the tags
pass and the checks behind them are what is tried) publishes every hostile variant
(app.bus.faults.POISON_KINDS) of a valid message, and the same message with a tick far ahead, on
the cue, reference, command and state keys once the run is under way; each receiving service
refuses every one (`invalid`; the far tick also `implausible`), none moves a tick guard (no
tick counted as `dropped`), reaches a core or the recording, and the run completes within the
limits. Outside peers, whose samples are foreign, are tests/test_security.py's.
"""

from __future__ import annotations

import numpy as np
from runs import ZERO_VIOLATIONS, poisoner_and_overrides, run_pipeline

from app import messages as m
from app.bus.faults import POISON_KINDS, Poisoner, hostile_messages, poisoned_payloads
from app.runtime import RunMonitor

POISON_AT_S = 2.0
RECEIVERS = {m.Cue: "washout", m.Reference: "planner", m.Command: "plant", m.PlantState: "flight"}


def test_every_poison_kind_is_refused_by_decode_or_tick_guard():
    msg = m.Reference(
        tick=5,
        t_s=0.02,
        stamp_ns=1,
        p_WH=(1.0, 0.0, 2.0),
        q_WH=(1.0, 0, 0, 0),
        v_WH=(0.0, 0.0, 0.0),
        omega_WH=(0.0, 0.0, 0.0),
        f_H=(0.0, 0.0, 9.81),
    )
    payloads = poisoned_payloads(msg)
    assert set(payloads) == set(POISON_KINDS)
    for kind, payload in payloads.items():
        guard = m.TickGuard()
        guard.last_tick = msg.tick - 1
        try:
            guard.check(m.decode(m.Reference, payload))
        except m.InvalidMessage:
            continue
        raise AssertionError(f"{kind} payload accepted")


class _PoisonOnce(RunMonitor):
    """Once the run is under way, every hostile variant of the newest cue, command and state (and
    of a reference) on their keys, and an empty cue sample; `sent` counts them by type."""

    def __init__(self, poisoner: Poisoner) -> None:
        self.poisoner = poisoner
        self.latest: dict[type, m.Header] = {}
        self.sent: dict[type, int] = {}

    def seen(self, msg: m.Header) -> None:
        if isinstance(msg, m.Control):
            return
        self.latest[type(msg)] = msg
        if self.sent or msg.t_s < POISON_AT_S or len(self.latest) < 3:
            return
        ref = m.Reference(tick=msg.tick, t_s=msg.t_s, stamp_ns=msg.stamp_ns,
                          p_WH=(1.0, 0.0, 2.0), q_WH=(1.0, 0.0, 0.0, 0.0), v_WH=(0.0, 0.0, 0.0),
                          omega_WH=(0.0, 0.0, 0.0), f_H=(0.0, 0.0, 9.81))  # fmt: skip
        latest = self.latest
        for template in (latest[m.Cue], ref, latest[m.Command], latest[m.PlantState]):
            self.sent[type(template)] = self.poisoner.poison(template)
            self.poisoner.publish(hostile_messages(template)["far_future"])
        self.poisoner.put("aircraft/cue", b"")  # an empty sample too


def test_poisoned_messages_are_dropped_counted_and_the_run_goes_on(tmp_path):
    poisoner, overrides = poisoner_and_overrides("poison")
    monitor = _PoisonOnce(poisoner)
    try:
        run = run_pipeline(tmp_path, "overhead", ("duration_s=5", *overrides), monitor=monitor,
                           key=poisoner.key)  # fmt: skip
    finally:
        poisoner.close()
    sent = monitor.sent
    sent[m.Cue] += 1
    assert run.result.completed and not run.result.failures, run.result.failures
    stats = run.data.stats
    for cls, service in RECEIVERS.items():
        assert stats[service].invalid == sent[cls] + 1, (service, stats[service])
        assert stats[service].implausible == 1, (service, stats[service])
        assert stats[service].dropped == 0 and stats[service].foreign == 0, stats[service]
    recorder = stats["recorder"]
    assert recorder.invalid == sum(sent.values()) + len(RECEIVERS), recorder
    assert (recorder.implausible, recorder.dropped, recorder.foreign) == (len(RECEIVERS), 0, 0)
    # nothing hostile reached the recording or the cores' outputs
    for series in (run.data.cue, run.data.reference, run.data.command, run.data.state):
        assert np.all(np.diff(series.tick) == 1)
        for name, values in series.fields.items():
            if name == "stamp_ns":
                continue
            assert np.all(np.isfinite(values)) and np.all(np.abs(values) < 1e9)
    assert run.metrics["limit_violations"]["plant"] == ZERO_VIOLATIONS
    assert run.metrics["limit_violations"]["planner"] == ZERO_VIOLATIONS
