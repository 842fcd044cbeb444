"""Fault injection over the real bus, for tests and soak runs (issue: reliability and security).

Two pieces:

- `ReceiveFaults`: what `ServiceShell.poll` applies when `[bus.faults]` names the service — a
  seeded share of the samples of the named topics is lost, and every `delay_every`-th sample
  starts a delay burst of `delay_s` during which nothing leaves the inbox (the network held it).
- `Poisoner`: its own Zenoh session on the run's keys, publishing hostile payloads — NaN, ±inf,
  1e9, a non-unit quaternion, a tick going backwards, the wrong message type, random bytes — and
  any raw bytes or message a test wants (out-of-limit commands for the plant's guard, a control
  action, a liveliness token it can drop to play a dying service). Given the run key it tags
  what it publishes, as a faulty service of the run would (an insider); without it, it is an
  outside peer, and everything it publishes is foreign to the run (app/bus/auth.py).

`poisoned_payloads(msg)` builds the hostile variants of one valid message; each must be refused
by `app.messages.decode` or by the receiver's `TickGuard`. `hostile_messages(msg)` builds
well-formed ones that would mislead a receiver that took them: a tick far ahead, and the next
tick with its first vector moved.
"""

from __future__ import annotations

import math
import os
import random
import time
import zlib
from dataclasses import dataclass

import msgspec
import zenoh

from app import messages as m
from app.bus.auth import RunKey
from app.bus.config import BusConfig, FaultConfig
from app.bus.session import open_session

POISON_KINDS = (
    "nan", "inf", "minus_inf", "huge", "non_unit_quaternion", "tick_backwards", "wrong_type",
    "random_bytes", "truncated",
)  # fmt: skip
HOSTILE_KINDS = ("far_future", "next_tick")
FAR_AHEAD_TICKS = 1_000_000
"""How far ahead `hostile_messages`' far-future tick is (an hour at ΔT = 4 ms)."""
MOVED_BY = 0.5
"""What `hostile_messages` adds to each entry of the first vector of its next-tick message (m,
rad, m/s² … as the field goes): well within the decoders' bounds, far from any genuine step."""


@dataclass
class Verdict:
    """What the network does to one sample: lose it, or hold it until `release_at` (monotonic)."""

    drop: bool
    release_at: float


class ReceiveFaults:
    """Seeded losses and delay bursts of one service's inputs (see `FaultConfig`).

    Args:
        config: The run's `[bus.faults]` table.
        service: The receiving service's name (selects whether it is faulted, seeds its draws).
    """

    def __init__(self, config: FaultConfig, service: str) -> None:
        self.config = config
        self.topics = frozenset(config.topics) if service in config.services else frozenset()
        self._rng = random.Random(config.seed ^ zlib.crc32(service.encode()))
        self._seen = 0
        self._release_at = 0.0
        self.dropped = 0
        self.bursts = 0

    def admit(self, topic: str) -> Verdict:
        """The fate of the next sample of `topic` arriving now."""
        if topic not in self.topics:
            return Verdict(False, self._release_at)
        self._seen += 1
        if self.config.drop_share > 0.0 and self._rng.random() < self.config.drop_share:
            self.dropped += 1
            return Verdict(True, 0.0)
        every = self.config.delay_every
        if every and self.config.delay_s > 0.0 and self._seen % every == 0:
            self.bursts += 1
            self._release_at = time.monotonic() + self.config.delay_s
        return Verdict(False, self._release_at)


def poisoned_payloads(msg: m.Header) -> dict[str, bytes]:
    """Hostile variants of the valid pipeline message `msg` (tick ≥ 2), by kind (POISON_KINDS).

    Numeric poison goes into the first float vector field; the tick of every variant but
    `tick_backwards` is `msg.tick`, so a receiver that has handled `msg.tick − 1` would take it."""
    vec = _first_vector(msg)
    plain = msgspec.to_builtins(msg)

    def with_value(value: float) -> bytes:
        bad = dict(plain)
        bad[vec] = [value, *plain[vec][1:]]
        return msgspec.msgpack.encode(bad)

    quat = next((n for n in ("q_WH", "q_LA") if n in plain), None)
    if quat is not None:
        bad_quat = msgspec.msgpack.encode({**plain, quat: [0.9, 0.9, 0.0, 0.0]})
    else:  # joint messages carry no quaternion: a Reference-shaped payload on the wrong key
        bad_quat = msgspec.msgpack.encode({**plain, "q_WH": [0.9, 0.9, 0.0, 0.0]})
    control = m.Control(tick=msg.tick, t_s=msg.t_s, stamp_ns=msg.stamp_ns,
                        action=m.ControlAction.STOP, source="poisoner")  # fmt: skip
    good = m.encode(msg)
    return {
        "nan": with_value(math.nan),
        "inf": with_value(math.inf),
        "minus_inf": with_value(-math.inf),
        "huge": with_value(1e9),
        "non_unit_quaternion": bad_quat,
        "tick_backwards": m.encode(msgspec.structs.replace(msg, tick=1)),
        "wrong_type": m.encode(control),
        "random_bytes": os.urandom(len(good)),
        "truncated": good[: len(good) // 2],
    }


def _first_vector(msg: m.Header) -> str:
    return next(n for n in msg.__struct_fields__ if isinstance(getattr(msg, n), tuple)
                and isinstance(getattr(msg, n)[0], float))  # fmt: skip


def hostile_messages(msg: m.Header) -> dict[str, m.Header]:
    """Well-formed variants of the pipeline message `msg`, by kind (HOSTILE_KINDS): its tick
    `FAR_AHEAD_TICKS` ahead, and the next tick with `MOVED_BY` added to its first vector."""
    dt = msg.t_s / msg.tick if msg.tick else 0.0
    vec = _first_vector(msg)
    moved = tuple(v + MOVED_BY for v in getattr(msg, vec))
    far = msg.tick + FAR_AHEAD_TICKS
    return {
        "far_future": msgspec.structs.replace(msg, tick=far, t_s=far * dt),
        "next_tick": msgspec.structs.replace(
            msg, tick=msg.tick + 1, t_s=(msg.tick + 1) * dt, **{vec: moved}
        ),
    }


class Poisoner:
    """A Zenoh session of its own on run `bus.run`, publishing whatever a test asks on real keys.

    Args:
        bus: The run's bus table; `listen`/`connect` say how this session meets the run
            (e.g. listen on a fixed loopback port that the run connects to).
        key: The run's key, to tag what it publishes (an insider); None: an outside peer.
    """

    def __init__(self, bus: BusConfig, key: RunKey | None = None) -> None:
        self.bus = bus
        self.key = key
        self.session = open_session(bus)
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._token: zenoh.LivelinessToken | None = None
        self.sent: dict[str, int] = {}
        """Payloads published so far, by topic."""

    def put(self, topic: str, payload: bytes, tag: bytes | None = None) -> None:
        """Publish raw bytes on `rms/<run>/<topic>`, with `tag` as its attachment (None: its
        tag under the poisoner's key, if it has one)."""
        key_expr = m.key(self.bus.run, topic)
        pub = self._publishers.get(topic)
        if pub is None:
            pub = self.session.declare_publisher(
                key_expr, congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE,
            )  # fmt: skip
            self._publishers[topic] = pub
        if tag is None and self.key is not None:
            tag = self.key.signer(key_expr).tag(payload)
        pub.put(payload, attachment=tag)
        self.sent[topic] = self.sent.get(topic, 0) + 1

    def publish(self, msg: m.Header) -> None:
        """Publish a (well-formed) message on its own topic."""
        self.put(msg.topic, m.encode(msg))

    def poison(self, msg: m.Header, kinds: tuple[str, ...] = POISON_KINDS) -> int:
        """Publish the hostile variants of `msg` on its topic; return how many."""
        payloads = poisoned_payloads(msg)
        for kind in kinds:
            self.put(msg.topic, payloads[kind])
        return len(kinds)

    def control(self, action: m.ControlAction, tick: int = 0, t_s: float = 0.0) -> None:
        self.publish(m.Control(tick=tick, t_s=t_s, stamp_ns=time.time_ns(), action=action,
                               source="poisoner"))  # fmt: skip

    def pretend_alive(self, service: str) -> None:
        """Declare `service`'s liveliness token, as if that service were up."""
        self._token = self.session.liveliness().declare_token(
            m.key(self.bus.run, f"alive/{service}")
        )

    def pretend_death(self) -> None:
        """Drop the token of `pretend_alive`: to every shell the service has vanished."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None

    def close(self) -> None:
        for pub in self._publishers.values():
            pub.undeclare()
        self.pretend_death()
        self.session.close()
