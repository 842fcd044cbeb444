"""The bridge's UDP shell against the emulator process on loopback: it follows commands fed at
4 ms with no late answer, refuses bad and foreign datagrams, survives lost and late cycles, and
fails on a silent or restarted controller with one line."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rsi_peers import Emulator
from runs import wait_for

from app.errors import StartupError
from app.host import raise_priority
from app.plant.rsi.bridge import BridgeCore, Phase
from app.plant.rsi.config import RsiConfig
from app.plant.rsi.ethernet import read_ethernet_config
from app.plant.rsi.link import RsiLink
from app.plant.rsi.protocol import format_rob
from app.plant.trajectory import CosineTrajectory
from app.robot import load_robot
from app.runtime import freeze_heap
from app.scenario import REPO

DT = 0.004
ROBOT = load_robot()
ETHERNET = read_ethernet_config(REPO / "robot/rsi/rsi_ethernet.xml")


def _link(config: RsiConfig | None = None) -> RsiLink:
    config = config or RsiConfig()
    core = BridgeCore(ROBOT, config, DT, ROBOT.q_home)
    link = RsiLink(
        core, ETHERNET, ("127.0.0.1", 0), "127.0.0.1", config.timeout_s, priority=config.priority
    )
    freeze_heap()  # as the runtime does once the cores are built: no full collection stalls
    link.start()
    return link


class Feed(threading.Thread):
    """The planner's commands of a trajectory, one every 4 ms of the wall clock."""

    def __init__(self, core: BridgeCore, trajectory: CosineTrajectory, seconds: float) -> None:
        super().__init__(daemon=True)
        self.core, self.trajectory, self.ticks = core, trajectory, round(seconds / DT)

    def run(self) -> None:
        raise_priority(RsiConfig().priority - 1)  # as the service's loop (app/plant/rsi/link.py)
        t0 = time.monotonic()
        for k in range(1, self.ticks + 1):
            time.sleep(max(0.0, t0 + k * DT - time.monotonic()))
            self.core.command(k, self.trajectory.sample(k * DT)[0])


def _fly(tmp_path: Path, *emulator_args: str, seconds: float = 3.0):
    link = _link()
    trace = tmp_path / "trace.npz"
    emulator = Emulator(link.address[1], "--trace", str(trace), *emulator_args)
    try:
        wait_for(lambda: link.core.phase is Phase.READY, 10.0)
        amplitude = 0.05 * np.array([1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 1.0])
        feed = Feed(link.core, CosineTrajectory(ROBOT.q_home, amplitude, np.full(7, 3.0)),
                    seconds)  # fmt: skip
        feed.start()
        feed.join()
        link.core.stop()
        status, summary = emulator.finish()
    finally:
        emulator.kill()
        link.close()
    return link, status, summary, np.load(trace)


@pytest.mark.alone  # no late answer in 750 cycles: a loaded machine misses 1–3 in 4000 (rsi.md)
def test_a_flight_is_followed_with_no_late_answer(tmp_path: Path) -> None:
    link, status, summary, trace = _fly(tmp_path)
    assert status == 0 and summary["status"] == "stopped", summary
    assert summary["late"] == 0 and summary["delay"] == 0, (summary, link.latency_us())
    assert not link.refused and not link.failure
    assert link.answers == summary["cycles"]
    latency = link.latency_us()
    assert 0 < latency["p50"] <= latency["p99"] <= latency["max"] + 1
    # the axes follow the commanded pose through the controller's own 12 ms lag: within what a
    # first-order lag of 12 ms trails a motion of 3 rad/s·0.05 rad (A6, 0.15 rad/s ≈ 8.6 deg/s)
    lag = np.abs(trace["actual"] - trace["commanded"]).max(axis=0)
    assert np.all(lag[1:] < 8.6 * 0.012 * 1.5), lag
    moved = np.ptp(trace["commanded"], axis=0)
    assert np.all(moved[1:] > 2.0), moved  # the commands did move every arm axis (deg)


def test_lost_and_late_cycles_are_counted_and_the_flight_goes_on(tmp_path: Path) -> None:
    link, status, summary, _ = _fly(tmp_path, "--lose-every", "50", "--late-every", "37",
                                    seconds=2.0)  # fmt: skip
    assert status == 0 and summary["status"] == "stopped", summary
    assert summary["lost"] > 5 and summary["late_cycles"] > 5
    # the lost ones went unanswered, and any answer the bridge itself took most of a cycle for
    # (a loaded machine): nothing else is late
    slow = link.slower_than(0.9 * DT * 1e6)
    assert summary["lost"] <= summary["late"] <= summary["lost"] + slow, (summary, slow)
    # a lost datagram's cycle went by (the IPOC says so): its tick's command is dropped unplayed
    assert link.core.skipped > 0


def test_bad_and_foreign_datagrams_are_refused_and_counted() -> None:
    link = _link()
    good = format_rob(1000, ROBOT.q_home * 0.0, 0)
    bad = {
        b"<Rob Type='KUKA'><AIPos": "not_xml",
        good.replace(b'Type="KUKA"', b'Type="ImFree"'): "not_rob",
        good.replace(b'A3="0.000000"', b'A3="nan"'): "bad_values",
    }
    try:
        with (
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as local,
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as foreign,
        ):
            foreign.bind(("127.0.0.2", 0))
            foreign.sendto(good, link.address)
            for data in bad:
                local.sendto(data, link.address)
            wait_for(lambda: sum(link.refused.values()) == 4, 5.0)
            local.settimeout(0.2)
            with pytest.raises(TimeoutError):
                local.recv(4096)  # no answer to any of them
    finally:
        link.close()
    assert dict(link.refused) == {"foreign_address": 1, **{v: 1 for v in bad.values()}}
    assert link.core.cycles == 0


def test_a_silent_controller_fails_the_link_after_timeout_s(tmp_path: Path) -> None:
    link = _link(RsiConfig(timeout_s=0.3))
    emulator = Emulator(link.address[1], "--silent-after", "100", "--silent-for", "1.0")
    try:
        wait_for(lambda: link.failure != "", 10.0)
        silent_s = time.monotonic() - link.last_arrival
        status, summary = emulator.finish()
    finally:
        emulator.kill()
        link.close()
    assert "sent nothing for 0.3 s" in link.failure and "\n" not in link.failure
    assert 0.3 <= silent_s < 1.0
    assert summary["status"] == "silent" and summary["cycles"] == 100


def test_a_restart_stops_the_controller_and_fails_the_link() -> None:
    link = _link()
    emulator = Emulator(link.address[1], "--restart-at", "200")
    try:
        status, summary = emulator.finish()
    finally:
        emulator.kill()
        link.close()
    assert status == 0 and summary["status"] == "stopped" and summary["restarts"] == 1
    assert summary["cycles"] == 201
    assert "restarted RSI" in link.failure and link.core.restarts == 1


def test_the_listen_address_in_use_is_one_line() -> None:
    link = _link()
    try:
        with pytest.raises(StartupError) as err:
            RsiLink(link.core, ETHERNET, link.address, "127.0.0.1", 0.5)
    finally:
        link.close()
    assert "plant.rsi.listen" in str(err.value) and "\n" not in str(err.value)
