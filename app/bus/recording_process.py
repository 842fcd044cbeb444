"""The recording written by a process of its own: the recorder's MCAP writing off its interpreter.

The MCAP library writes each record in Python (≈ 7 µs a message here: the recorder's largest
cost), and in the inline layout the recorder shares one interpreter with the pipeline. So the
recorder only checks and decodes what arrives (its shell, as before) and makes each message into
its record fields (`recording.encoded`: JSON and stamps); `RecordingProcess` sends those in one
batch per wake-up (`flush`, msgpack, length-prefixed) down a pipe to a child process (this module
run as a script) that writes them with `RecordingWriter`, in order. `close` sends the end and
waits until the child has finished the file. The child ignores SIGINT (a Ctrl-C reaches the
whole process group; the launcher stops the run, the recorder closes the file) and finishes the
file when its pipe closes (a recorder that died).
"""

from __future__ import annotations

import signal
import struct
import subprocess
import sys
from pathlib import Path

import msgspec

from app import messages as m
from app.bus.recording import RecordingWriter, encoded
from app.errors import RecordingError

_FRAME = struct.Struct("<I")
"""Each batch: its length in bytes (little-endian uint32), then a msgpack array of records."""


class RecordingProcess:
    """`RecordingWriter`'s `write`, `count` and `close`, with the writing in a child process.

    Args:
        path: The MCAP file to write.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._proc = subprocess.Popen(
            [sys.executable, "-m", __name__, str(self.path)],
            stdin=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self._batch: list[tuple[str, int, bytes, int]] = []
        self._encoder = msgspec.msgpack.Encoder()
        self.count = 0

    def write(self, msg: m.Header) -> None:
        """Queue `msg` for the next `flush`."""
        self._batch.append(encoded(msg))
        self.count += 1

    def flush(self) -> None:
        """Send the queued messages to the writer (one pipe write)."""
        if not self._batch:
            return
        data = self._encoder.encode(self._batch)
        self._batch.clear()
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(_FRAME.pack(len(data)) + data)
            self._proc.stdin.flush()
        except BrokenPipeError:
            self._fail()

    def close(self) -> None:
        """Flush, end the stream, wait until the file is complete."""
        self.flush()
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


def _write(path: str) -> None:
    """The child: batches from stdin into the MCAP file until the stream ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    decoder = msgspec.msgpack.Decoder(list[tuple[str, int, bytes, int]])
    writer = RecordingWriter(path)
    stream = sys.stdin.buffer
    try:
        while len(head := stream.read(_FRAME.size)) == _FRAME.size:
            for record in decoder.decode(stream.read(_FRAME.unpack(head)[0])):
                writer.write_encoded(*record)
    finally:
        writer.close()


if __name__ == "__main__":
    _write(sys.argv[1])
