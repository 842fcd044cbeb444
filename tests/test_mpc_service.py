"""The MPC on the bus (`planner.kind = "mpc"`): a headless run is the bus-free chain's, tick for
tick; lockstep repeats itself in every layout; limits hold; a dead MPC is a safe stop; real time
never waits for a plan."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, read_metrics, run_headless

from app.chain import MpcChain
from app.flight.core import make_cue_source
from app.report.run_data import load_run
from app.runtime import RunOptions, run_scenario
from app.scenario import load

MPC = ("planner.kind=mpc", "duration_s=2.5")


def _trajectories(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    run = load_run(run_dir)
    return run.command["q"], run.state["q"]


def test_a_headless_run_keeps_every_limit_and_follows_every_plan(headless_run) -> None:
    metrics = read_metrics(headless_run("lateral_step", *MPC))
    assert metrics["completed"] and not metrics["safe_stop"], metrics
    for side in ("planner", "plant"):
        assert not any(metrics["limit_violations"][side].values()), metrics["limit_violations"]
    block = metrics["mpc"]
    updates = 2 + (625 - 1) // 12 - 1  # plans 0 and 1 before the run, one per update tick after
    assert block["solves"] == updates and block["plans_recorded"] == updates, block
    assert block["failures"] == block["late_plans"] == block["fallback_ticks"] == 0, block
    assert block["braking_ticks"] == 0 and block["preview_mismatches"] == 0, block
    assert 0.0 < block["solve_time_us"]["median"] <= block["solve_time_us"]["p99"], block
    assert metrics["bus"]["dropped_messages"] == 0, metrics["bus"]
    assert "mpc" in metrics["bus"]["services_reporting"]


def test_the_bus_free_chain_flies_the_same_run(headless_run) -> None:
    command, state = _trajectories(headless_run("lateral_step", *MPC))
    scenario = load(REPO / "scenarios" / "lateral_step.toml", MPC)
    chain, source = MpcChain(scenario), make_cue_source(scenario)
    ticks = [chain.step(source.step()) for _ in range(scenario.steps)]
    np.testing.assert_array_equal(command, [t.command.q for t in ticks])
    np.testing.assert_array_equal(state, [t.state.q for t in ticks])


def test_lockstep_repeats_itself_and_one_process_per_service_too(tmp_path, headless_run) -> None:
    first = _trajectories(headless_run("lateral_step", *MPC))
    again = _trajectories(run_headless(tmp_path / "again", "lateral_step", MPC))
    split = _trajectories(run_headless(tmp_path / "split", "lateral_step", MPC, layout="processes"))
    for other in (again, split):
        np.testing.assert_array_equal(first[0], other[0])
        np.testing.assert_array_equal(first[1], other[1])


def test_without_the_scenario_file_the_mpc_runs_inline_and_the_same(tmp_path, headless_run) -> None:
    """A sweep's run has no scenario file to start a process from: the MPC then takes its turns
    with the other services in one thread; lockstep gives the same trajectories."""
    first = _trajectories(headless_run("lateral_step", *MPC))
    scenario = load(REPO / "scenarios" / "lateral_step.toml", MPC)
    result = run_scenario(scenario, RunOptions(out_dir=tmp_path, overrides=MPC))
    assert result.completed and not result.failures, result
    inline = _trajectories(tmp_path)
    np.testing.assert_array_equal(first[0], inline[0])
    np.testing.assert_array_equal(first[1], inline[1])


def test_a_killed_mpc_brakes_the_robot_to_a_safe_stop(tmp_path: Path) -> None:
    path = REPO / "scenarios" / "lateral_step.toml"
    overrides = ("planner.kind=mpc", "duration_s=6")
    result = run_scenario(
        load(path, overrides),
        RunOptions(
            out_dir=tmp_path,
            scenario_path=path,  # inline: the mpc in a process of its own, which can be killed
            overrides=overrides,
            kill={"mpc": 2.0},
        ),
    )
    assert result.safe_stop and not result.completed, result
    run = load_run(tmp_path)
    status = run.command.text["status"]
    assert status[-1] == "safe_stop" and not np.any(run.command["qd"][-1])
    assert run.command.tick[-1] < 6 / 0.004


@pytest.mark.parametrize("preview", ["constant"])
def test_a_live_preview_holds_the_newest_cue_and_still_repeats(tmp_path, preview) -> None:
    overrides = (*MPC, f"planner.mpc.preview={preview}")
    first = _trajectories(run_headless(tmp_path / "a", "lateral_step", overrides))
    second = _trajectories(run_headless(tmp_path / "b", "lateral_step", overrides))
    np.testing.assert_array_equal(first[1], second[1])
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["completed"] and metrics["mpc"]["failures"] == 0, metrics["mpc"]
    assert not any(metrics["limit_violations"]["plant"].values())
