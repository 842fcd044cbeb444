"""The UDP socket a live cue stream arrives on: bound once, read without blocking, stamped by
the kernel.

Each datagram's arrival time is the kernel's receive stamp (SO_TIMESTAMPNS, Linux), not the
moment the flight service gets round to reading it (up to a base period later, more when its
process is busy): the interpolation of app/flight/live.py runs on these stamps. Without kernel
stamps (other systems) the read time stands in; so it does, in effect, for the first datagrams
after a machine's first socket asks for stamps (Linux turns stamping on a moment later: the
socket is bound when the run's cores are built, seconds before its first packet counts).
"""

from __future__ import annotations

import math
import socket
import struct
import sys
import time

MAX_DATAGRAM = 2048
"""Bytes read per datagram; a longer one is cut to this (and refused for its length)."""
MAX_PER_READ = 64
"""Datagrams taken per `read` (16,000 a second at 250 Hz): a flood cannot hold the flight's
tick; what is beyond waits in the kernel's buffer, which drops when full."""
DISCARD_READS = 64
"""`discard` reads at most this many batches (a flood never ends)."""
_SO_TIMESTAMPNS = 35
"""Linux <asm-generic/socket.h> SO_TIMESTAMPNS (= SCM_TIMESTAMPNS); Python does not name it."""
_TIMESPEC = struct.Struct("@qq")


class UdpReceiver:
    """A non-blocking UDP socket bound to (host, port).

    Raises:
        OSError: the address cannot be bound (in use, not an address of this machine).
    """

    def __init__(self, host: str, port: int) -> None:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._sock.setblocking(False)
            self.kernel_stamps = sys.platform == "linux"
            if self.kernel_stamps:
                self._sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
            self._sock.bind((host, port))
        except OSError:
            self._sock.close()
            raise

    def read(self, limit: int = MAX_PER_READ) -> list[tuple[bytes, object, float]]:
        """What has arrived (at most `limit` datagrams): (payload, sender address, arrival time
        on time.monotonic's clock, s)."""
        out: list[tuple[bytes, object, float]] = []
        wall_to_monotonic = None
        for _ in range(limit):
            try:
                data, ancillary, _flags, sender = self._sock.recvmsg(MAX_DATAGRAM, 64)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP errors surfacing on the socket: not a datagram
                continue
            arrival = time.monotonic()
            for level, kind, stamp in ancillary:
                if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS:
                    seconds, nanoseconds = _TIMESPEC.unpack(stamp[: _TIMESPEC.size])
                    if wall_to_monotonic is None:
                        wall_to_monotonic = _wall_to_monotonic()
                    arrival = seconds + nanoseconds * 1e-9 + wall_to_monotonic
            out.append((data, sender, arrival))
        return out

    def discard(self) -> int:
        """Empty the socket's buffer (datagrams from before the run started); how many."""
        count = 0
        for _ in range(DISCARD_READS):
            batch = self.read()
            count += len(batch)
            if len(batch) < MAX_PER_READ:
                break
        return count

    def close(self) -> None:
        self._sock.close()


def _wall_to_monotonic() -> float:
    """time.monotonic() − time.time(), s: the kernel stamps are wall clock. The tightest of a few
    readings (one read between two of the other clock): a preemption between two readings would
    shift every stamp of the batch by its length."""
    best_width, offset = math.inf, 0.0
    for _ in range(5):
        before = time.monotonic()
        wall = time.time()
        after = time.monotonic()
        if after - before < best_width:
            best_width, offset = after - before, 0.5 * (before + after) - wall
        if best_width < 2e-5:
            break
    return offset
