"""Replay: a recording in the recorder's format is read by type and time; the replay clock plays,
pauses, seeks and stops at the end."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from msgspec.structs import replace
from viewer_helpers import loop_position, messages_at, write_recording

from app.messages import Cue, PlantState
from app.robot import load_robot
from app.viewer.replay import Recording, ReplayViewer
from app.viewer.scene import TRAIL_SAMPLES

DT_S = 0.04


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def recording_path(robot, tmp_path_factory):
    """2 s of a run: the linear axis travels 0 → 2 m."""
    messages = []
    for k in range(51):
        q = np.asarray(robot.q_home, float) + [2.0 * k / 50, 0, 0, 0, 0, 0, 0]
        messages += messages_at(robot, q, tick=k, dt_s=DT_S)
    return write_recording(tmp_path_factory.mktemp("run") / "run.mcap", messages)


def test_recording_is_read_by_type_and_time(recording_path):
    rec = Recording(recording_path.parent)  # a run directory works too
    assert (rec.start_s, rec.end_s) == pytest.approx((0.0, 2.0))
    assert len(rec.messages[PlantState]) == 51 and rec.dropped == 0
    newest = {type(m): m for m in rec.at(1.01)}
    assert set(newest) == {Cue, PlantState, *map(type, rec.at(0.0))}
    assert newest[PlantState].tick == 25
    assert rec.at(-1.0) == []


def test_malformed_messages_are_dropped_and_counted(tmp_path, robot):
    cue, *others = messages_at(robot, robot.q_home, tick=0)
    bad = replace(cue, f_A=(math.nan, 0.0, 9.81))  # JSON null where a number must be
    rec = Recording(write_recording(tmp_path / "run.mcap", [bad, *others]))
    assert rec.dropped == 1 and Cue not in rec.messages


def test_replay_plays_seeks_and_stops_at_the_end(recording_path, robot):
    viewer = ReplayViewer(recording_path, port=0, robot=robot)
    try:
        viewer.speed = 4.0  # 2 s of recording in 0.5 s
        time.sleep(0.3)
        assert 0.0 < viewer.t_s < 2.0 and viewer.playing
        deadline = time.monotonic() + 3.0
        while viewer.playing and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not viewer.playing and viewer.t_s == pytest.approx(2.0)
        time.sleep(0.1)
        np.testing.assert_allclose(viewer.core.links.frames[1].position[0], 2.0, atol=1e-9)
        viewer.seek(0.5)
        time.sleep(0.15)
        assert viewer.core.latest[PlantState].tick == round(0.5 / DT_S)
        assert viewer.core.frames > 10, "the draw loop runs at its own rate"
        viewer.toggle()  # play again from 0.5 s
        assert viewer.playing and viewer.play_button.label == "Pause"
    finally:
        viewer.close()


def test_replay_trail_shows_the_recorded_path_after_a_seek(recording_path, robot):
    """The trail holds the recorded cues up to the replay time, one per trail period, not only
    the frames drawn: after a jump to 1.6 s it holds the path from 0 to (within a period) 1.6 s."""
    viewer = ReplayViewer(recording_path, port=0, robot=robot)
    try:
        viewer.toggle()  # pause
        viewer.seek(1.6)
        time.sleep(0.2)
        trail = viewer.core.trail
        order = np.arange(trail.count) % TRAIL_SAMPLES
        points = trail.points_L[order]
        recorded = {round(k * DT_S, 6): loop_position(k * DT_S) for k in range(51)}
        times = []
        for point in points:
            t = [t for t, p in recorded.items() if np.allclose(p, point, atol=1e-6)]
            assert t, f"{point} is no recorded position"
            times.append(t[0])
        assert 1.6 - trail.period_s < times[-1] <= 1.6 and times[0] == pytest.approx(0.0)
        spacing = np.diff(times)
        assert spacing.min() >= trail.period_s - DT_S - 1e-9, spacing
        assert spacing.max() <= trail.period_s + DT_S + 1e-9, spacing
    finally:
        viewer.close()
