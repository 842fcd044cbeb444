"""The recording written by a child process: what the recorder hands it, checked there as the
recorder's shell checks it, is what the file holds, in order, batch after batch, with the
recorder's stats last; a writer that cannot write is a one-line RecordingError."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from app import messages as m
from app.bus.auth import RunKey
from app.bus.checks import InputChecks
from app.bus.clock import RunClock
from app.bus.recording import read_recording
from app.bus.recording_process import RecordingProcess
from app.errors import RecordingError

RUN = "recorded"
CLOCK = RunClock(dt=0.004, steps=1000, realtime=False, window_ticks=16)


def _cue(tick: int) -> m.Cue:
    return m.Cue(tick=tick, t_s=0.004 * tick, stamp_ns=time.time_ns(), f_A=(0.1 * tick, 0.0, 9.81),
                 omega_A=(0.0, 0.01, 0.0), omega_dot_A=(0.0, 0.0, 0.0), q_LA=(1.0, 0.0, 0.0, 0.0),
                 euler_rad=(0.0, 0.0, 0.0), euler_rate_rad_s=(0.0, 0.0, 0.0), altitude_m=1000.0,
                 airspeed_mps=150.0, load_factor=1.0, phase="loop: pull",
                 position_L=(float(tick), 0.0, 0.0))  # fmt: skip


def _writer(path: Path, key: RunKey) -> RecordingProcess:
    return RecordingProcess(path, InputChecks("recorder", RUN, key, CLOCK, time.monotonic_ns()))


def _hand_on(writer: RecordingProcess, key: RunKey, msg: m.Header, tag: bytes | None = None):
    """Give the writer `msg` as the recorder's shell received it: its payload and tag."""
    payload = m.encode(msg)
    if tag is None:
        tag = key.signer(m.key(RUN, msg.topic)).tag(payload)
    writer.write(type(msg), payload, tag, time.monotonic_ns())


def test_every_genuine_sample_lands_in_the_file_in_order_with_the_stats_last(tmp_path: Path):
    path, key = tmp_path / "run.mcap", RunKey.generate()
    writer = _writer(path, key)
    sent: list[m.Header] = []
    for batch in range(3):
        for tick in range(1 + 5 * batch, 6 + 5 * batch):
            sent.append(_cue(tick))
            _hand_on(writer, key, sent[-1])
        writer.flush()
    stop = m.Control(tick=15, t_s=0.06, stamp_ns=time.time_ns(), action=m.ControlAction.STOP,
                     source="launcher")  # fmt: skip
    _hand_on(writer, key, stop)  # left for close to flush
    sent.append(stop)
    writer.close({"busy_s": 0.25, "forged_vanishings": 1.0})
    *recorded, stats = read_recording(path)
    assert recorded == sent
    assert isinstance(stats, m.ServiceStats) and stats.service == "recorder"
    assert (stats.tick, stats.received, stats.foreign, stats.invalid) == (15, 15, 0, 0)
    assert stats.counters == {"busy_s": 0.25, "forged_vanishings": 1.0, "recorded_messages": 16.0}


def test_the_writer_is_started_when_its_constructor_returns(tmp_path: Path):
    """Its start-up (imports, the file) is over before the recorder says it is ready, so that
    it does not take CPU beside the run's first ticks."""
    path, key = tmp_path / "run.mcap", RunKey.generate()
    writer = _writer(path, key)
    assert path.exists()
    writer.close({})


def test_what_fails_the_checks_is_counted_and_left_out(tmp_path: Path):
    path, key = tmp_path / "run.mcap", RunKey.generate()
    writer = _writer(path, key)
    _hand_on(writer, key, _cue(1))
    _hand_on(writer, RunKey.generate(), _cue(2), tag=b"\0" * 16)  # foreign: not the run's tag
    _hand_on(writer, key, _cue(1))  # a replay of tick 1
    _hand_on(writer, key, _cue(500))  # beyond the credit window of a run at its start
    _hand_on(writer, key, _cue(2))
    writer.close({})
    *recorded, stats = read_recording(path)
    assert [msg.tick for msg in recorded] == [1, 2]
    assert (stats.foreign, stats.invalid, stats.implausible, stats.dropped) == (1, 2, 1, 0)


def test_a_writer_that_cannot_write_fails_with_one_line(tmp_path: Path) -> None:
    path, key = tmp_path / "missing" / "run.mcap", RunKey.generate()
    with pytest.raises(RecordingError) as err:  # at once: the recorder is not ready
        _writer(path, key)
    text = str(err.value)
    assert text.startswith(f"{path}: the recording's writer process ended with status 1 (")
    assert "\n" not in text and "No such file or directory" in text
