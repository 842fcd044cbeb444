"""What every service shell shares: its Zenoh session, liveliness token, inbox, counters, stats.

A shell subscribes to its input topics; every sample lands in a FIFO mailbox (a callback that
only enqueues; app/bus/mailbox.py), so the service's loop (`Inputs`) can wait on several topics
with a timeout (watchdogs). What arrives passes the checks of app/bus/checks.py (tag, decoding
and validation, tick or stamp) and is counted there; nothing that fails a check reaches the
core. A run's `[bus.faults]` table (app/bus/faults.py) may lose or hold samples before those
checks, as a faulty network would. Everything published carries its tag.
"""

from __future__ import annotations

import collections
import threading
import time
import zlib
from collections.abc import Callable, Generator
from queue import Empty

import zenoh

from app import messages as m
from app.bus.auth import RunKey
from app.bus.checks import InputChecks
from app.bus.clock import RunClock
from app.bus.config import BusConfig
from app.bus.faults import ReceiveFaults
from app.bus.mailbox import Mailbox

STATS_PERIOD_S = 1.0
STOP_RACE_S = 0.05
"""How long a service waits for a `stop` message after a peer's token vanished (see
ServiceShell.stop_arrives) before it treats the peer as lost."""
LIVELINESS_CHECK_S = 0.5
"""How long a shell asks around for a token whose vanishing it was told of (see
ServiceShell._confirm_vanished); a query every live peer answers ends sooner."""
_Arrival = tuple["type[m.Header] | None", bytes, bytes, int]
"""A sample as it arrived: its message type (None: a wake-up), payload, tag, arrival time
(monotonic ns)."""
Queue = Mailbox[tuple["ServiceShell", "type[m.Header] | None", bytes, bytes, int]]


Inputs = Generator[float | None, "m.Header | None", None]
"""A service's loop (docs/runtime.md#inputs-validation-counters): it yields how long it will
wait for its next input (s; None: forever; 0.0: only what has arrived) and is sent that input, or
None when the wait ran out or a service of its `wake_on` vanished. `app.bus.driver` runs it,
alone in a thread or with others in one thread."""

EMPTY = object()
"""`ServiceShell.poll`: nothing is ready."""


class ServiceShell:
    """Bus plumbing of one service; the service's loop receives through it and publishes.

    Args:
        name: The service's name (liveliness token, stats).
        session: The Zenoh session it uses.
        bus: The run's bus configuration.
        key: The run's key: what it publishes is tagged with it, what it receives checked.
        clock: The run's pacing, which bounds how far ahead a tick can be.
        queue: Where its subscriptions put what arrives, tagged with this shell. Its own by
            default; the services of a `driver.Cooperative` group share the group's.
    """

    def __init__(
        self,
        name: str,
        session: zenoh.Session,
        bus: BusConfig,
        key: RunKey,
        clock: RunClock,
        queue: Queue | None = None,
    ) -> None:
        self.name = name
        self.session = session
        self.bus = bus
        self.checks = InputChecks(name, bus.run, key, clock, time.monotonic_ns())
        self.expectation = self.checks.expectation
        self.counters = self.checks.counters
        self.queue: Queue = queue if queue is not None else Queue()
        self.arrived: collections.deque[_Arrival] = collections.deque()
        """What the queue delivered to this shell and nobody has looked at yet."""
        self._faults = ReceiveFaults(bus.faults, name) if bus.faults.active else None
        self._held: _Arrival | None = None
        self._pending: collections.deque[m.Header] = collections.deque()
        self._release_at = 0.0
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._subscribers: list[zenoh.Subscriber] = []
        self._last_stats = time.monotonic() - STATS_PERIOD_S * _stats_phase(name)
        self.last_tick = 0
        self.vanished: set[str] = set()
        """Services whose liveliness token disappeared (dead or disconnected)."""
        self.seen: set[str] = set()
        """Services whose liveliness token this shell has seen (they are subscribed and built,
        `ready`), those that vanished since taken out."""
        self.wake_on: frozenset[str] = frozenset()
        """Services whose vanishing ends a wait at once (the loop is sent None)."""
        self.extra_stats: Callable[[], dict[str, float]] = dict
        """Service-specific figures computed when stats are published (not per tick)."""
        self._token: zenoh.LivelinessToken | None = None
        self._alive_sub = session.liveliness().declare_subscriber(
            m.key(bus.run, "alive/*"), self._on_liveliness, history=True
        )

    # --- inputs -------------------------------------------------------------------------------
    def subscribe(self, cls: type[m.Header]) -> None:
        """Route `cls`'s topic into the queue."""
        put, shell, clock = self.queue.put, self, time.monotonic_ns

        def enqueue(sample: zenoh.Sample) -> None:
            tag = sample.attachment
            put((shell, cls, sample.payload.to_bytes(), tag.to_bytes() if tag else b"", clock()))

        self.checks.expect(cls)
        key = m.key(self.bus.run, cls.topic)
        self._subscribers.append(
            self.session.declare_subscriber(key, zenoh.handlers.Callback(enqueue, indirect=False))
        )

    def poll(self) -> m.Header | None | object:
        """The next valid input that is ready, None for a wake-up (a `wake_on` service vanished),
        or `EMPTY`. Never waits: a fault-delayed input stays held until `release_at`."""
        if self._pending:
            return self._pending.popleft()
        while True:
            arrival = self._next_arrival()
            if not isinstance(arrival, tuple):
                return arrival
            msg = self.checks.accept(*arrival)
            if msg is not None:
                return msg

    def _next_arrival(self) -> _Arrival | None | object:
        """The next sample past the faults, as it arrived; None for a wake-up, or `EMPTY`."""
        while True:
            if self._held is None:
                if not self.arrived:
                    return EMPTY
                self._held = self.arrived.popleft()
                cls = self._held[0]
                if cls is None:
                    self._held = None
                    return None
                if self._faults is not None:
                    verdict = self._faults.admit(cls.topic)
                    if verdict.drop:
                        self._held = None
                        continue
                    self._release_at = verdict.release_at
            if self._release_at > time.monotonic():
                return EMPTY
            arrival, self._held = self._held, None
            return arrival

    def held_until(self) -> float | None:
        """When a fault-delayed input becomes ready (monotonic s), if one is held."""
        return self._release_at if self._held is not None else None

    def receive(self, timeout_s: float | None) -> m.Header | None:
        """Next valid input, or None after `timeout_s` (None: wait forever) or on a wake-up.
        Blocks the calling thread: for a shell that has its queue to itself."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            deliver(self.queue)
            msg = self.poll()
            if msg is not EMPTY:
                return msg  # type: ignore[return-value]
            wake = _earliest(deadline, self.held_until())
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                return None
            deliver(self.queue, wait_s=None if wake is None else max(0.0, wake - now))

    def stop_arrives(self, within_s: float) -> Generator[float | None, m.Header | None, bool]:
        """Part of a service loop (`yield from`): True if a `stop` control message arrives within
        `within_s`.

        A peer's token vanishes when the run is stopped, too, and its vanishing can overtake the
        stop message: a service asks this before it treats a vanished peer as a fault. Messages
        received meanwhile are kept for the loop, in order."""
        return (yield from self.sleep_until(time.monotonic() + within_s, ends_on=_is_stop))

    def sleep_until(
        self, t_monotonic: float, ends_on: Callable[[m.Header], bool] | None = None
    ) -> Generator[float | None, m.Header | None, bool]:
        """Part of a service loop (`yield from`): wait until `t_monotonic`, or until a message
        for which `ends_on` is true has come (then return True), keeping what arrives meanwhile
        for the loop, in order."""
        kept: list[m.Header] = []
        ended = False
        while not ended and (left := t_monotonic - time.monotonic()) > 0.0:
            msg = yield left
            if msg is not None:
                ended = ends_on is not None and ends_on(msg)
                kept.append(msg)
        self._pending.extend(kept)
        return ended

    def drain(self) -> list[m.Header]:
        """Every valid input that has arrived, in order, without waiting.

        For an observer that need not wake per message (the launcher sleeps between drains; the
        recorder too, with `drain_unchecked`): a thread that sleeps while its inbox fills costs
        the pipeline nothing, one woken per message costs it an interpreter-lock hand-off each
        time."""
        deliver(self.queue)
        batch = []
        while isinstance(msg := self.poll(), m.Header):
            batch.append(msg)
        return batch

    def drain_unchecked(self) -> list[tuple[type[m.Header], bytes, bytes, int]]:
        """Every sample that has arrived (past the faults), in order, as it arrived and
        unchecked: for the recorder, whose writer process checks them (`checks.accept`)."""
        deliver(self.queue)
        batch = []
        while isinstance(arrival := self._next_arrival(), tuple):
            batch.append(arrival)
        return batch

    # --- outputs ------------------------------------------------------------------------------
    def publish(self, msg: m.Header) -> None:
        """Publish `msg`, tagged. Each topic from one thread: a thread other than the loop's may
        publish a topic of its own (the RSI link's states), declared first (`declare`)."""
        pub = self._publishers.get(msg.topic) or self._declare(msg.topic)
        payload = m.encode(msg)
        pub.put(payload, attachment=self.checks.signer(msg.topic).tag(payload))

    def declare(self, cls: type[m.Header]) -> None:
        """Declare `cls`'s publisher (and its tagger) ahead of its first message."""
        self._declare(cls.topic)
        self.checks.signer(cls.topic)

    def _declare(self, topic: str) -> zenoh.Publisher:
        pub = self._publishers.get(topic)
        if pub is None:
            pub = self.session.declare_publisher(
                m.key(self.bus.run, topic),
                express=True,
                congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE,
            )
            self._publishers[topic] = pub
        return pub

    def maybe_publish_stats(self, tick: int, t_s: float, force: bool = False) -> None:
        """Publish this service's counters about once a second (and when `force`)."""
        now = time.monotonic()
        if force or now - self._last_stats >= STATS_PERIOD_S:
            self._last_stats = now
            self.publish(self.stats(tick, t_s))

    def stats(self, tick: int, t_s: float) -> m.ServiceStats:
        return self.checks.stats(tick, t_s, self.extra_stats())

    # --- liveliness and shutdown ----------------------------------------------------------------
    def ready(self) -> None:
        """Declare the liveliness token: the service is subscribed and its core is built."""
        self._token = self.session.liveliness().declare_token(
            m.key(self.bus.run, f"alive/{self.name}")
        )

    def _on_liveliness(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:  # the tokens already there too (history)
            self.seen.add(str(sample.key_expr).rsplit("/", 1)[-1])
        elif sample.kind == zenoh.SampleKind.DELETE:  # confirmed away from Zenoh's thread
            key_expr = str(sample.key_expr)
            threading.Thread(target=self._confirm_vanished, args=(key_expr,), daemon=True).start()

    def _confirm_vanished(self, key_expr: str) -> None:
        """A service has vanished only if no token of its name answers any more.

        Zenoh reports a token's DELETE to this session also when a copy of a token held in this
        very session is dropped elsewhere: an outside peer could fake any co-located service's
        death that way. So the shell asks whether the token is still there before it believes
        the news; a fake one is counted (`forged_vanishings`) and changes nothing."""
        try:
            replies = self.session.liveliness().get(key_expr, timeout=LIVELINESS_CHECK_S)
            alive = any(r.ok is not None for r in replies)
        except zenoh.ZError:  # the session closed meanwhile: the run is over
            return
        if alive:
            extra = self.counters.extra
            extra["forged_vanishings"] = extra.get("forged_vanishings", 0.0) + 1.0
            return
        name = key_expr.rsplit("/", 1)[-1]
        self.vanished.add(name)
        self.seen.discard(name)
        if name in self.wake_on:
            self.queue.put((self, None, b"", b"", 0))

    def close(self) -> None:
        for sub in self._subscribers:
            sub.undeclare()
        for pub in self._publishers.values():
            pub.undeclare()
        self._alive_sub.undeclare()
        if self._token is not None:
            self._token.undeclare()


def _stats_phase(name: str) -> float:
    """Where in the stats period this service's stats fall, [0, 1), fixed by its name: the
    services of one process do not all make theirs (percentiles over 20,000 latencies, ≈ 0.3 ms
    each) in the same tick of the pipeline thread they share."""
    return (zlib.crc32(name.encode()) % 1000) / 1000.0


def _earliest(*times: float | None) -> float | None:
    known = [t for t in times if t is not None]
    return min(known) if known else None


def deliver(queue: Queue, wait_s: float | None = 0.0) -> None:
    """Hand everything `queue` holds to the shells it is tagged with; if it is empty, first wait
    up to `wait_s` (None: for ever) for something to arrive."""
    if wait_s != 0.0 and queue.empty():
        try:
            item = queue.get(timeout=wait_s)
        except Empty:
            return
        item[0].arrived.append(item[1:])
    while not queue.empty():
        item = queue.get_nowait()
        item[0].arrived.append(item[1:])


def _is_stop(msg: m.Header) -> bool:
    return isinstance(msg, m.Control) and msg.action is m.ControlAction.STOP
