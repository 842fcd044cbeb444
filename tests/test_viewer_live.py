"""Live viewer over a real Zenoh bus: newest states drawn, bad payloads dropped and counted,
controls published on the run's control topic."""

from __future__ import annotations

import time
import uuid

import numpy as np
import pytest
from viewer_helpers import messages_at, write_recording

from app.bus.config import BusConfig
from app.bus.session import free_port, open_session
from app.messages import Control, ControlAction, PlantState, decode, encode, key
from app.robot import load_robot
from app.viewer.live import LiveViewer


def wait_for(condition, timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


@pytest.fixture
def bus():
    """A 'run' session listening on a free loopback port, and the viewer's BusConfig for it."""
    run = f"viewer{uuid.uuid4().hex[:8]}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    session = open_session(BusConfig(run=run, listen=[endpoint]))
    yield session, BusConfig(run=run, connect=[endpoint])
    session.close()


def test_live_viewer_draws_the_newest_state_and_drops_bad_payloads(bus):
    session, viewer_bus = bus
    robot = load_robot()
    viewer = LiveViewer(viewer_bus, port=0, robot=robot)
    try:
        publishers = {}
        q = np.asarray(robot.q_home, float) + [1.25, 0, 0, 0, 0, 0, 0]

        def publish(msgs):
            for msg in msgs:
                topic = key(viewer_bus.run, msg.topic)
                publishers.setdefault(topic, session.declare_publisher(topic)).put(encode(msg))

        assert wait_for(lambda: (publish(messages_at(robot, q, tick=1)),
                                 viewer.core.latest[PlantState])[1] is not None)  # fmt: skip
        assert wait_for(lambda: viewer.core.links.frames[1].position[0] == pytest.approx(1.25))
        time.sleep(0.1)
        dropped = viewer.dropped  # the repeats of tick 1 published while waiting
        publishers[key(viewer_bus.run, PlantState.topic)].put(b"\x93not a state")
        assert wait_for(lambda: viewer.dropped == dropped + 1), (dropped, viewer.dropped)
        publish(messages_at(robot, q, tick=1)[3:])  # tick not after the last one: dropped too
        assert wait_for(lambda: viewer.dropped == dropped + 2), (dropped, viewer.dropped)
        assert "dropped messages" in viewer.core.panels.status.content
    finally:
        viewer.close()


@pytest.mark.parametrize("allow_controls", [False, True])
def test_controls_publish_on_the_control_topic(bus, allow_controls):
    session, viewer_bus = bus
    received: list[Control] = []
    sub = session.declare_subscriber(
        key(viewer_bus.run, Control.topic),
        lambda sample: received.append(decode(Control, sample.payload.to_bytes())),
    )
    viewer = LiveViewer(viewer_bus, port=0, allow_controls=allow_controls, robot=load_robot())
    try:
        labels = {b.label for b in viewer.buttons}
        expected = {"Pause", "Resume"} | ({"Start", "Stop", "Emergency stop"} if allow_controls
                                          else set())  # fmt: skip
        assert labels == expected
        assert wait_for(lambda: (viewer.send(ControlAction.PAUSE), received)[1] != [])
        assert received[0].action is ControlAction.PAUSE and received[0].source == "viewer"
    finally:
        viewer.close()
        sub.undeclare()


def test_replay_takes_over_the_live_page_when_the_run_is_over(bus, tmp_path):
    session, viewer_bus = bus
    robot = load_robot()
    q = np.asarray(robot.q_home, float) + [0.5, 0, 0, 0, 0, 0, 0]
    recording = write_recording(tmp_path / "run.mcap", messages_at(robot, q, tick=3))
    viewer = LiveViewer(viewer_bus, port=0, robot=robot)
    try:
        url = viewer.url
        replay = viewer.replay(recording)
        assert viewer.replaying is replay and replay.server is viewer.server
        assert replay.url == url  # the same page: open tabs stay on it
        assert viewer.session.is_closed()  # no live feed any more
        assert wait_for(lambda: viewer.core.links.frames[1].position[0] == pytest.approx(0.5))
        assert "replay of" in viewer.core.panels.status.content
    finally:
        viewer.close()


def test_the_status_says_paused_whoever_paused_the_run(bus):
    session, viewer_bus = bus
    viewer = LiveViewer(viewer_bus, port=0, robot=load_robot())
    control = session.declare_publisher(key(viewer_bus.run, Control.topic))
    try:

        def publish(action: ControlAction) -> None:
            control.put(encode(Control(tick=0, t_s=0.0, stamp_ns=0, action=action, source="cli")))

        assert wait_for(lambda: (publish(ControlAction.PAUSE), viewer.paused)[1])
        assert wait_for(lambda: "paused" in viewer.core.panels.status.content)
        assert wait_for(lambda: (publish(ControlAction.RESUME), not viewer.paused)[1])
        assert wait_for(lambda: "paused" not in viewer.core.panels.status.content)
    finally:
        control.undeclare()
        viewer.close()
