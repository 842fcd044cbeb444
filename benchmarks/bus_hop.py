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

    .venv/bin/python benchmarks/bus_hop.py [--hops N] [--quick]
"""

from __future__ import annotations

import time

import numpy as np
from _common import figure, header, parser, percentiles

from app import messages as m
from app.bus.config import BusConfig
from app.bus.service import ServiceShell
from app.bus.session import free_port, open_session

WARMUP = 100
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

    First publishes until one message comes through (the peers' subscriptions are exchanged
    asynchronously), then times WARMUP + n hops and returns the last n."""
    receiver.subscribe(m.Command)
    tick = 0
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while True:
        tick += 1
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


def in_process(n: int) -> np.ndarray:
    bus = BusConfig(run="bench-hop-local")
    session = open_session(bus)
    sender, receiver = ServiceShell("tx", session, bus), ServiceShell("rx", session, bus)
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
    sender, receiver = ServiceShell("tx", a, listen_bus), ServiceShell("rx", b, connect_bus)
    try:
        return hops_us(sender, receiver, n)
    finally:
        sender.close()
        receiver.close()
        b.close()
        a.close()


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--hops", type=int, default=10_000)
    args = p.parse_args()
    n = 50 if args.quick else args.hops
    header(f"bus hop: Command publish -> receive (decoded), {n} hops after {WARMUP} warm-up")
    percentiles("bus hop in-process", in_process(n))
    percentiles("bus hop TCP loopback", tcp_loopback(n))
    figure("bus hop Command size", len(m.encode(command(1))), "bytes", fmt=".0f")


if __name__ == "__main__":
    main()
