"""Ctrl-C and SIGTERM end every command within 3 s, leave nothing of its process group, and exit
with a status that agrees with `metrics.json` (docs/conventions.md#exit-statuses).

The short version of `benchmarks/ctrl_c.py` (its `trial` checks each run): the signal at fixed
moments instead of random ones, one per phase of a 2 s flight in each mode (start-up, flight,
report and replay). Which phase a moment hits depends on the machine's speed; the rule holds in
every phase, so every moment must pass whichever it hits. Then the other commands: a sweep of
the catalogue (its pool, its trials' processes), a run waiting for its live sender, a paused run,
a replay, a service waiting for its run, and SIGTERM instead of SIGINT.
"""

from __future__ import annotations

import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from runs import REPO, later, read_metrics

from app import messages as m
from app.bus.auth import read_key_file
from app.bus.config import BusConfig
from app.bus.faults import Poisoner
from app.bus.session import free_port

sys.path.insert(0, str(REPO / "benchmarks"))

from ctrl_c import ENDS_WITHIN_S, START_S, interrupt_group, trial  # noqa: E402

FLIGHT = ("duration_s=2",)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "phase_s"),
    [
        ("viewer", 1.0),  # the viewer's process starting
        ("viewer", START_S["viewer"] + 1.0),  # the flight
        ("viewer", START_S["viewer"] + 2.0 + 1.5),  # the report, the replay
        ("lockstep", 1.5),
        ("processes", START_S["processes"] + 1.0),
    ],
)
def test_ctrl_c_ends_a_run_in_time_with_the_status_its_metrics_say(
    tmp_path: Path, mode: str, phase_s: float
) -> None:
    outcome = trial(mode, phase_s, "lateral_step", FLIGHT, tmp_path / "run")
    said = (tmp_path / "run.stderr").read_text()
    assert not outcome.broken, (outcome, said)
    assert "Traceback" not in said and "callback error" not in said, said


def _interrupt(cmd: list[str], at: float | threading.Event | str, sig: int = signal.SIGINT
               ) -> tuple[int, str]:  # fmt: skip
    """`cmd` in a process group of its own, sent `sig` at `at` (s after its start, once the event
    is set, or once its stderr has said the text): its status and stderr once it has ended
    within the rule's 3 s with nothing of its group left."""
    with tempfile.NamedTemporaryFile("w+") as err:
        if isinstance(at, str):
            at = _once_said(Path(err.name), at)
        status, exit_s, left = interrupt_group(cmd, at, err, sig)
        err.seek(0)
        said = err.read()
    assert status is not None and exit_s < ENDS_WITHIN_S, (exit_s, said)
    assert left == [], (left, said)
    return status, said


def _once_said(path: Path, text: str) -> threading.Event:
    """An event set once the file at `path` holds `text` (looked for every 50 ms, until the file
    is gone)."""
    said = threading.Event()

    def watch() -> None:
        while path.exists() and text not in path.read_text():
            time.sleep(0.05)
        said.set()

    threading.Thread(target=watch, daemon=True).start()
    return said


def _rms(*args: str) -> list[str]:
    return [sys.executable, "-m", "app", *args]


@pytest.mark.slow
def test_sigterm_ends_a_real_time_run_like_ctrl_c(tmp_path: Path) -> None:
    # sent 1 s into the flight (after its 100th plant state): by what the run did, not by a guess
    # at how long it takes to start on this machine (a loaded one took over 5 s)
    status, said, _ = _watched_flight(
        tmp_path, "sigterm", signal.SIGTERM, lambda _peer, interrupt: later(1.0, interrupt.set)
    )
    assert status == 1, said
    assert "interrupted by SIGTERM before the run's last tick" in said


@pytest.mark.slow
def test_ctrl_c_ends_a_catalogue_its_pool_and_its_trials(tmp_path: Path) -> None:
    status, said = _interrupt(_rms("catalogue", "--out", str(tmp_path), "--workers", "2"), 6.0)
    assert status == 1 and said.strip().splitlines()[-1] == "rms: interrupted by SIGINT", said
    assert "Traceback" not in said


@pytest.mark.slow
def test_ctrl_c_ends_a_qtg_in_its_real_time_run(tmp_path: Path) -> None:
    status, said = _interrupt(_rms("qtg", "--quick", "--out", str(tmp_path)),
                              START_S["realtime"] + 3.0)  # fmt: skip
    assert status == 1 and said.strip().splitlines()[-1] == "rms: interrupted by SIGINT", said
    assert "Traceback" not in said and not (tmp_path / "qtg.json").exists()


@pytest.mark.slow
def test_ctrl_c_ends_a_run_waiting_for_its_live_sender(tmp_path: Path) -> None:
    status, said = _interrupt(
        _rms("run", "scenarios/fgnetfdm.toml", "--headless", "--out", str(tmp_path), "--set",
             f"fgnetfdm.listen=127.0.0.1:{free_port()}", "--set", "fgnetfdm.wait_s=60"),
        START_S["realtime"] + 2.0,
    )  # fmt: skip
    assert status == 1 and "interrupted by SIGINT" in said and "Traceback" not in said, said


@pytest.mark.slow
def test_ctrl_c_ends_a_paused_run(tmp_path: Path) -> None:
    # paused 0.4 s into the flight, interrupted 2 s into the pause
    def pause_then_wait(peer: Poisoner, interrupt: threading.Event) -> None:
        peer.control(m.ControlAction.PAUSE)
        later(2.0, interrupt.set)

    status, said, metrics = _watched_flight(tmp_path, "paused", signal.SIGINT, pause_then_wait)
    assert status == 1 and metrics["pauses"]["count"] == 1, said
    assert not metrics["completed"] and "interrupted by SIGINT" in metrics["failure"]["why"]


def _watched_flight(tmp_path: Path, run: str, sig: int,
                    at_100th_state: Callable[[Poisoner, threading.Event], None],
                    ) -> tuple[int, str, dict]:  # fmt: skip
    """A real-time flight of lateral_step on the bus run `run`, watched by a peer, which calls
    `at_100th_state(peer, interrupt)` at the flight's 100th plant state (0.4 s in); `sig` is sent
    once `interrupt` is set. The run's status, its stderr and its metrics."""
    key = _key_file(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    peer = Poisoner(BusConfig(run=run, listen=[endpoint]), read_key_file(key))
    try:
        cmd = _rms("run", "scenarios/lateral_step.toml", "--headless", "--realtime", "--out",
                   str(tmp_path / "run"), "--set", f"bus.run={run}", "--set",
                   f"bus.key_file={key}", "--set", f'bus.connect=["{endpoint}"]')  # fmt: skip
        states, interrupt = [], threading.Event()

        def on_state(_sample: object) -> None:
            states.append(None)
            if len(states) == 100:
                later(0.0, at_100th_state, peer, interrupt)

        watch = peer.session.declare_subscriber(m.key(run, m.PlantState.topic), on_state)
        status, said = _interrupt(cmd, interrupt, sig)
        watch.undeclare()
    finally:
        peer.close()
    return status, said, read_metrics(tmp_path / "run")


def test_ctrl_c_ends_a_replay_with_status_0(headless_run) -> None:
    run_dir = headless_run("lateral_step")
    # once it has said it replays: the signal in its start-up would end it with status 1
    status, said = _interrupt(_rms("view", str(run_dir), "--port", "0"), "replaying ")
    assert status == 0 and "replaying" in said, said


def _key_file(tmp_path: Path) -> Path:
    key = tmp_path / "run.key"
    key.write_text(os.urandom(32).hex())
    key.chmod(0o600)
    return key


def test_ctrl_c_ends_a_service_waiting_for_its_run(tmp_path: Path) -> None:
    key = _key_file(tmp_path)
    status, said = _interrupt(
        _rms("service", "planner,plant", "scenarios/overhead.toml", "--set",
             f"bus.key_file={key}"),
        5.0,
    )  # fmt: skip
    assert status == 1 and said.strip().splitlines()[-1] == "rms: interrupted by SIGINT", said
