"""The recording written by a child process: what the recorder hands it is what the file holds,
in order, batch after batch; a writer that cannot write is a one-line RecordingError."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from app import messages as m
from app.bus.recording import read_recording
from app.bus.recording_process import RecordingProcess
from app.errors import RecordingError


def _cue(tick: int) -> m.Cue:
    return m.Cue(tick=tick, t_s=0.004 * tick, stamp_ns=time.time_ns(), f_A=(0.1 * tick, 0.0, 9.81),
                 omega_A=(0.0, 0.01, 0.0), omega_dot_A=(0.0, 0.0, 0.0), q_LA=(1.0, 0.0, 0.0, 0.0),
                 euler_rad=(0.0, 0.0, 0.0), euler_rate_rad_s=(0.0, 0.0, 0.0), altitude_m=1000.0,
                 airspeed_mps=150.0, load_factor=1.0, phase="loop: pull",
                 position_L=(float(tick), 0.0, 0.0))  # fmt: skip


def test_every_batch_lands_in_the_file_in_order(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    writer = RecordingProcess(path)
    sent: list[m.Header] = []
    for batch in range(3):
        for tick in range(1 + 50 * batch, 51 + 50 * batch):
            sent.append(_cue(tick))
            writer.write(sent[-1])
        writer.flush()
    stop = m.Control(tick=150, t_s=0.6, stamp_ns=time.time_ns(), action=m.ControlAction.STOP,
                     source="launcher")  # fmt: skip
    writer.write(stop)  # left for close to flush
    sent.append(stop)
    writer.close()
    assert writer.count == 151
    assert list(read_recording(path)) == sent


def test_a_writer_that_cannot_write_fails_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "missing" / "run.mcap"
    writer = RecordingProcess(path)
    writer.write(_cue(1))
    with pytest.raises(RecordingError) as err:
        writer.flush()
        writer.close()
    text = str(err.value)
    assert text.startswith(f"{path}: the recording's writer process ended with status 1 (")
    assert "\n" not in text and "No such file or directory" in text
