"""The recording written by a process of its own: the recorder's work off the run's interpreter.

In the inline layout the recorder shares one interpreter with the pipeline, and what it does per
sample (check the tag, decode, make the JSON record, the MCAP library's Python writing) took the
pipeline about as much interpreter time as a core. So the recorder only hands the samples on as
they arrived (`ServiceShell.drain_unchecked`: topic, payload, tag, arrival time): one batch per
wake-up (`flush`, msgpack, length-prefixed) down a pipe to a child process (this module run as a
script, on the other core). The child checks every sample as the recorder's shell would
(`InputChecks` with the recorder's name, the run key from its environment, the run's pacing and
the shell's start), writes those that pass with `RecordingWriter`, in order, and at the end the
recorder's stats: its counters, `recorded_messages`, and what the recorder's shell counted
itself (`busy_s`, liveliness figures) that `close` hands it. The constructor returns once the
child has its file open (a byte on its stdout): the child's start-up (its imports, ≈ 0.3 s of
CPU) is over before the recorder says it is ready, not spent beside the run's first ticks.
`close` sends the end and waits until the child has finished the file. The child ignores SIGINT
and SIGTERM (a Ctrl-C reaches the whole process group; the launcher stops the run, the recorder
closes the file) and finishes the file when its pipe closes (a recorder that died, a launcher
that ended at its stop deadline: app/interrupt.py leaves the writers alone).
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import struct
import subprocess
import sys
from pathlib import Path

import msgspec

from app import messages as m
from app.bus.auth import given_key
from app.bus.checks import InputChecks
from app.bus.clock import RunClock
from app.bus.recording import RecordingWriter
from app.errors import RecordingError

_READY = b"r"
"""What the child writes to its stdout once its file is open."""
_FRAME = struct.Struct("<I")
"""Each batch: its length in bytes (little-endian uint32), then a msgpack (records, end) pair."""
_Record = tuple[str, bytes, bytes, int]
"""A sample as it arrived: topic, payload, tag, arrival time (monotonic ns)."""
_Batch = tuple[list[_Record], dict[str, float] | None]
"""Records, and at the end the recorder's own figures (its stats' counters), else None."""


class RecordingProcess:
    """The recording's writer process, fed the recorder's samples unchecked.

    Args:
        path: The MCAP file to write.
        checks: The recorder's shell's checks: the child checks with the same name, run, key,
            pacing and start.
    """

    def __init__(self, path: str | Path, checks: InputChecks) -> None:
        self.path = Path(path)
        spec = {
            "name": checks.name,
            "run": checks.run,
            "clock": dataclasses.asdict(checks.clock),
            "start_ns": checks.start_ns,
        }
        self._proc = subprocess.Popen(
            [sys.executable, "-m", __name__, str(self.path), json.dumps(spec)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env={**os.environ, **checks.key.environment()},
        )
        assert self._proc.stdout is not None
        if self._proc.stdout.read(len(_READY)) != _READY:
            self._fail()
        self._batch: list[_Record] = []
        self._encoder = msgspec.msgpack.Encoder()

    def write(self, cls: type[m.Header], payload: bytes, tag: bytes, received_ns: int) -> None:
        """Queue a sample of `cls` as it arrived for the next `flush`."""
        self._batch.append((cls.topic, payload, tag, received_ns))

    def flush(self, end: dict[str, float] | None = None) -> None:
        """Send the queued samples to the writer (one pipe write); `end`: the last batch, with
        the recorder's own figures."""
        if not self._batch and end is None:
            return
        data = self._encoder.encode((self._batch, end))
        self._batch.clear()
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(_FRAME.pack(len(data)) + data)
            self._proc.stdin.flush()
        except BrokenPipeError:
            self._fail()

    def close(self, counted: dict[str, float]) -> None:
        """Flush with the end, end the stream, wait until the file is complete; `counted`: what
        the recorder's shell counted itself (`busy_s`, s; its extra counters), for its stats."""
        self.flush(end=counted)
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.close()
        except BrokenPipeError:
            pass
        if self._proc.wait() != 0:
            self._fail()

    def _fail(self) -> None:
        self._proc.wait()
        assert self._proc.stderr is not None
        said = self._proc.stderr.read().decode(errors="replace").strip().splitlines()
        raise RecordingError(
            f"{self.path}: the recording's writer process ended with status "
            f"{self._proc.returncode} ({said[-1] if said else 'no message'})"
        )


def _write(path: str, spec_json: str) -> None:
    """The child: batches from stdin, checked, into the MCAP file until the stream ends."""
    for sig in (signal.SIGINT, signal.SIGTERM):  # sent to the group: the file is finished last
        signal.signal(sig, signal.SIG_IGN)
    spec = json.loads(spec_json)
    key = given_key(None)
    if key is None:
        raise RecordingError(f"{path}: the recording's writer was given no run key")
    clock = RunClock(**spec["clock"])
    checks = InputChecks(spec["name"], spec["run"], key, clock, spec["start_ns"])
    for cls in m.MESSAGE_TYPES:
        checks.expect(cls)
    decoder = msgspec.msgpack.Decoder(_Batch)
    writer = RecordingWriter(path)
    sys.stdout.buffer.write(_READY)
    sys.stdout.buffer.flush()
    stream = sys.stdin.buffer
    last_tick = 0
    try:
        while len(head := stream.read(_FRAME.size)) == _FRAME.size:
            records, end = decoder.decode(stream.read(_FRAME.unpack(head)[0]))
            for topic, payload, tag, received_ns in records:
                msg = checks.accept(m.BY_TOPIC[topic], payload, tag, received_ns)
                if msg is not None:
                    writer.write(msg)
                    last_tick = max(last_tick, msg.tick)
            if end is not None:
                checks.counters.busy_s = end.pop("busy_s", 0.0)
                end["recorded_messages"] = float(writer.count)
                writer.write(checks.stats(last_tick, clock.t_s(last_tick), end))
    finally:
        writer.close()


if __name__ == "__main__":
    _write(sys.argv[1], sys.argv[2])
