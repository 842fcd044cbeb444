"""A real-time run with `plant.kind = "rsi"` against the emulator process over UDP loopback:
an overhead flight (roll into inverted flight, hold, roll back) completes with no late answer,
the emulator's axes following the planner's commands; a robot standing off the start pose is
driven there first, or refused; a controller that falls silent fails the run."""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np

from tests.rsi_peers import EmulatorOnceBound
from tests.runs import run_pipeline

SHORT_OVERHEAD = ("duration_s=14.0", "segments.0.duration_s=1.5", "segments.1.duration_s=3.5")


def _udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _run(tmp_path: Path, *emulator_args: str, overrides: tuple[str, ...] = ()):
    port = _udp_port()
    trace = tmp_path / "trace.npz"
    emulator = EmulatorOnceBound(port, "--trace", str(trace), *emulator_args)
    sets = (*SHORT_OVERHEAD, 'plant.kind="rsi"', f'plant.rsi.listen="127.0.0.1:{port}"',
            *overrides)  # fmt: skip
    try:
        run = run_pipeline(tmp_path / "run", "overhead", sets, realtime=True, layout="processes")
        status, summary = emulator.finish()
    finally:
        emulator.kill()
    return run, status, summary, np.load(trace)


def test_an_overhead_flight_through_rsi_completes_with_no_late_answer(tmp_path: Path) -> None:
    run, status, summary, trace = _run(tmp_path)
    assert run.result.completed, run.result.failures
    assert status == 0 and summary["status"] == "stopped", summary  # the stop flag at the end
    assert summary["late"] == 0 and summary["lost"] == 0, summary
    rsi = run.metrics["plant"]["rsi"]
    assert rsi["cycles"] >= summary["cycles"] - 1 and rsi["controller_delay"] == 0, rsi
    assert not [key for key in rsi if key.startswith("refused_")], rsi
    # the emulator's axes made the planner's travel on every arm axis (A6 rolled the cell over
    # 90° here) and stood where it ended (the run ends in level flight: the last commands are
    # slow, the brake for the stop flag is short)
    commanded = np.degrees(run.data.command["q"][:, 1:])
    actual = trace["actual"][:, 1:]
    assert np.ptp(commanded[:, 5]) > 90.0
    np.testing.assert_allclose(actual.min(axis=0), commanded.min(axis=0), atol=0.5)
    np.testing.assert_allclose(actual.max(axis=0), commanded.max(axis=0), atol=0.5)
    np.testing.assert_allclose(actual[-1], commanded[-1], atol=0.5)
    assert rsi["repeated_corrections"] + rsi["skipped_commands"] < 0.01 * rsi["cycles"], rsi
