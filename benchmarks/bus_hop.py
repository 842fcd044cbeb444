"""Bus hop latency: one planner Command from `ServiceShell.publish` to `ServiceShell.receive`.

The hop is what a service sees: encode (msgpack), Zenoh put (express, reliable, blocking
congestion control, as every shell publishes), delivery, the subscriber callback's enqueue, the
receiving loop's wake-up, decode and validation (app.messages). Two layouts (app.runtime):

- in-process: publisher and subscriber on one shared Zenoh session (layout 'inline');
- TCP loopback: two sessions of this process, one listening on 127.0.0.1, the other connected
  to it (layout 'processes' puts each service in its own process on the same kind of link).

Messages are sent one at a time (the next after the previous arrived), so the figures are the
unloaded hop; the first `WARMUP` hops (routing, publisher set-up) are left out. Targets: p99
≤ 50 µs in one process, ≤ 300 µs over TCP loopback.

The hop includes the checks that make a run trust only its own services (docs/security.md):
the publisher tags the payload, the receiver checks the tag and the tick's plausibility. Those
checks are also timed alone, per message, on the same Command (mean of batches of `BATCH`):
`tag` (the publisher's), `tag check` (the receiver's), `tick plausibility`, and `decode` for
scale; every hop costs one tag and, per receiver, one tag check and one plausibility check.

    .venv/bin/python benchmarks/bus_hop.py [--hops N] [--quick]
"""

from __future__ import annotations

import time

import numpy as np
import zenoh
from _common import figure, header, parser, percentiles

from app import messages as m
from app.bus.auth import RunKey
from app.bus.clock import RunClock, TickExpectation
from app.bus.config import BusConfig
from app.bus.service import ServiceShell
from app.bus.session import free_port, open_session

WARMUP = 100
BATCH = 1000
RECEIVE_TIMEOUT_S = 2.0
CONNECT_TIMEOUT_S = 10.0


def command(tick: int) -> m.Command:
    """A real-sized planner command (7 joints, two active constraints)."""
    q = tuple(0.1 * i + 1e-4 * tick for i in range(m.N_JOINTS))
    return m.Command(
        tick=tick,
        t_s=0.004 * tick,
        stamp_ns=time.time_ns(),
        q=q,
        qd=q,
        qdd=q,
        tau=q,
        status=m.PlannerStatus.TRACKING,
        solve_time_us=120.0,
        active_constraints=("torque[2]", "stop[0]"),
    )


def hops_us(sender: ServiceShell, receiver: ServiceShell, n: int) -> np.ndarray:
    """µs from before `publish` to after `receive` returned the decoded message, n times.

    First publishes tick 1 until it comes through (the peers' subscriptions are exchanged
    asynchronously; the copies after the first are refused as not going forward), then times
    WARMUP + n hops and returns the last n."""
    receiver.subscribe(m.Command)
    tick = 1
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while True:
        sender.publish(command(tick))
        if receiver.receive(0.05) is not None:
            break
        if time.monotonic() > deadline:
            raise RuntimeError(f"no message came through within {CONNECT_TIMEOUT_S:g} s")
    while receiver.receive(0.05) is not None:  # drain the late ones of the handshake
        pass
    clock = time.perf_counter_ns
    out = np.empty(WARMUP + n)
    for k in range(WARMUP + n):
        tick += 1
        msg = command(tick)
        start = clock()
        sender.publish(msg)
        got = receiver.receive(RECEIVE_TIMEOUT_S)
        out[k] = (clock() - start) * 1e-3
        if got is None or got.tick != tick:
            raise RuntimeError(f"hop {tick}: message lost ({got!r})")
    return out[WARMUP:]


def _shells(
    tx: zenoh.Session, rx: zenoh.Session, tx_bus: BusConfig, rx_bus: BusConfig
) -> tuple[ServiceShell, ServiceShell]:
    """A sender and a receiver of one run (same key) in lockstep: each tick is the next one."""
    key = RunKey.generate()
    clock = RunClock(dt=0.004, steps=1 << 40, realtime=False, window_ticks=1)
    return ServiceShell("tx", tx, tx_bus, key, clock), ServiceShell("rx", rx, rx_bus, key, clock)


def in_process(n: int) -> np.ndarray:
    bus = BusConfig(run="bench-hop-local")
    session = open_session(bus)
    sender, receiver = _shells(session, session, bus, bus)
    try:
        return hops_us(sender, receiver, n)
    finally:
        sender.close()
        receiver.close()
        session.close()


def tcp_loopback(n: int) -> np.ndarray:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    listen_bus = BusConfig(run="bench-hop-tcp", listen=[endpoint])
    connect_bus = BusConfig(run="bench-hop-tcp", connect=[endpoint])
    a, b = open_session(listen_bus), open_session(connect_bus)
    sender, receiver = _shells(a, b, listen_bus, connect_bus)
    try:
        return hops_us(sender, receiver, n)
    finally:
        sender.close()
        receiver.close()
        b.close()
        a.close()


def checks_us(n: int) -> dict[str, np.ndarray]:
    """µs per message of each check alone, one value per batch of BATCH messages, n batches."""
    key = RunKey.generate()
    signer = key.signer("rms/bench/planner/command")
    msg = command(1)
    payload = m.encode(msg)
    tag = signer.tag(payload)
    expectation = TickExpectation(
        RunClock(dt=0.004, steps=1 << 40, realtime=True, window_ticks=4), now_ns=0
    )
    arrival_ns = 10**9
    steps = {
        "tag": lambda: signer.tag(payload),
        "tag check": lambda: signer.genuine(payload, tag),
        "tick plausibility": lambda: expectation.check(msg, arrival_ns),
        "decode": lambda: m.decode(m.Command, payload),
    }
    clock = time.perf_counter_ns
    out = {}
    for name, step in steps.items():
        batches = np.empty(n)
        for b in range(n):
            start = clock()
            for _ in range(BATCH):
                step()
            batches[b] = (clock() - start) * 1e-3 / BATCH
        out[name] = batches
    return out


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--hops", type=int, default=10_000)
    args = p.parse_args()
    n = 50 if args.quick else args.hops
    header(f"bus hop: Command publish -> receive (decoded), {n} hops after {WARMUP} warm-up")
    percentiles("bus hop in-process", in_process(n))
    percentiles("bus hop TCP loopback", tcp_loopback(n))
    figure("bus hop Command size", len(m.encode(command(1))), "bytes", fmt=".0f")
    checks = checks_us(5 if args.quick else 200)
    for name, per_message in checks.items():
        figure(f"bus {name} median", float(np.median(per_message)), "µs", fmt=".2f")
    added = sum(float(np.median(checks[k])) for k in ("tag", "tag check", "tick plausibility"))
    figure("bus checks added per hop median", added, "µs", fmt=".2f")


if __name__ == "__main__":
    main()
