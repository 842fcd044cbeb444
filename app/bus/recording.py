"""The run recording: every topic in one MCAP file (docs/conventions.md#command-line-and-outputs).

One channel per topic (channel topic = the topic string, e.g. "plant/state"), JSON message
encoding with a JSON Schema generated from the message struct (schema name = struct name), zstd
compressed chunks; log time = simulation time, publish time = the message's wall-clock stamp.
Foxglove Studio and the `mcap` CLI open it as is.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

from mcap.exceptions import EndOfFile, McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from app import messages as m
from app.errors import RecordingError


class RecordingWriter:
    def __init__(self, output: str | Path | IO[bytes]) -> None:
        self._file = open(output, "wb") if isinstance(output, str | Path) else output  # noqa: SIM115
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="rms")
        self._channels: dict[str, int] = {}
        self.count = 0
        for cls in m.MESSAGE_TYPES:
            schema = self._writer.register_schema(
                name=cls.__name__,
                encoding="jsonschema",
                data=json.dumps(m.json_schema(cls)).encode(),
            )
            self._channels[cls.topic] = self._writer.register_channel(
                topic=cls.topic, message_encoding="json", schema_id=schema
            )

    def write(self, msg: m.Header) -> None:
        """One message: log time its simulation time (ns), publish time its stamp, JSON."""
        self.count += 1
        self._writer.add_message(
            channel_id=self._channels[msg.topic],
            log_time=round(msg.t_s * 1e9),
            data=m.to_json(msg),
            publish_time=msg.stamp_ns,
            sequence=self.count,
        )

    def close(self) -> None:
        self._writer.finish()
        self._file.close()


def read_recording(
    path: str | Path, on_invalid: Callable[[str], None] | None = None
) -> Iterator[m.Header]:
    """Every valid message of a recording (a .mcap file or a run directory), in file order.

    A message that does not decode into its struct or fails its checks (`messages.decode_json`)
    is skipped and reported to `on_invalid` with the reason; a file that is not MCAP or is cut
    short raises RecordingError."""
    recording = find_recording(path)
    try:
        with open(recording, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
                cls = m.BY_TOPIC.get(channel.topic)
                if cls is None:
                    continue
                try:
                    yield m.decode_json(cls, message.data)
                except m.InvalidMessage as err:
                    if on_invalid is not None:
                        on_invalid(f"{channel.topic}: {err}")
    except (OSError, McapError) as err:
        if isinstance(err, OSError):
            why = err.strerror
        elif isinstance(err, EndOfFile):
            why = "empty or cut short"
        else:
            why = f"{type(err).__name__}: {err}"
        raise RecordingError(f"{recording}: not a readable MCAP recording ({why})") from None


def find_recording(path: str | Path) -> Path:
    """`path` itself if it is a file, else `path`/run.mcap."""
    path = Path(path)
    return path if path.is_file() else path / "run.mcap"
