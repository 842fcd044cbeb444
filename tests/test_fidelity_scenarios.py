"""Headless CI scenarios (issue 10): the paper's Figs. 6–8 as assertions on real runs.

Thresholds of the specific-force RMS error and correlation are set just beyond what the runs
achieved when they were written (docs/fidelity.md lists the measured values), so a regression of
the washout, planner or plant fails here.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import read_metrics

from app.report.metrics import cell_roll_pitch_tilt_deg
from app.report.run_data import load_run

WITHOUT_COMPENSATION = "washout.negative_g_compensation=false"
SCENARIOS = (("lateral_step",), ("dive",), ("dive", WITHOUT_COMPENSATION), ("overhead",))

# scenario: {channel: (max RMS error m/s², min Pearson correlation)}, measured values in the docs
FIDELITY_LIMITS = {
    "lateral_step": {"f_y": (0.40, 0.85)},
    "dive": {"f_x": (2.2, 0.60), "f_z": (13.3, 0.32)},
    "overhead": {"f_y": (2.3, 0.38), "f_z": (3.8, 0.89)},
}
SPECIFIC_FORCE_RMS_LIMIT = {"lateral_step": 0.45, "dive": 13.6, "overhead": 4.6}


def _cell_roll(run) -> tuple[np.ndarray, np.ndarray]:
    return run.state["t_s"], cell_roll_pitch_tilt_deg(run.state["q_WH"])[0]


def _push_time(run) -> float:
    """The push: the first tick the aircraft's specific force f_A,z turns negative, s."""
    f_z = run.cue["f_A"][:, 2]
    assert np.any(f_z < 0.0), "the dive never reaches negative g"
    return float(run.cue["t_s"][np.argmax(f_z < 0.0)])


def test_dive_without_compensation_rolls_the_cell_over(headless_run) -> None:
    run = load_run(headless_run("dive", WITHOUT_COMPENSATION))
    t, roll = _cell_roll(run)
    push = _push_time(run)
    over = np.abs(roll) > 90.0
    assert np.any(over), f"max |cell roll| {np.abs(roll).max():.1f}°"
    assert t[np.argmax(over)] - push <= 1.5, (push, t[np.argmax(over)])


def test_dive_with_compensation_keeps_the_cell_upright(headless_run) -> None:
    run = load_run(headless_run("dive"))
    _, roll = _cell_roll(run)
    assert np.abs(roll).max() < 10.0


def test_overhead_cell_rolls_over_and_the_pilot_hangs_in_the_straps(headless_run) -> None:
    run = load_run(headless_run("overhead"))
    hold = np.abs(np.degrees(run.cue["euler_rad"][:, 0])) > 150.0  # the inverted hold
    assert hold.sum() * run.sample_time_s > 5.0
    ticks = run.cue.tick[hold]
    held = np.isin(run.state.tick, ticks)
    _, roll = _cell_roll(run)
    assert np.abs(roll[held]).max() > 150.0
    assert run.cue["f_A"][hold, 2].min() < 0.0
    assert run.state["f_H"][held, 2].min() < 0.0


@pytest.mark.parametrize("args", SCENARIOS, ids=lambda a: "-".join(a))
def test_no_limit_violations(headless_run, args: tuple[str, ...]) -> None:
    violations = read_metrics(headless_run(*args))["limit_violations"]
    assert violations == {
        side: dict.fromkeys(("position", "velocity", "acceleration", "torque"), 0)
        for side in ("planner", "plant")
    }


@pytest.mark.parametrize("scenario", sorted(FIDELITY_LIMITS))
def test_specific_force_fidelity(headless_run, scenario: str) -> None:
    metrics = read_metrics(headless_run(scenario))
    assert metrics["cue"]["specific_force_rms_error_mps2"] < SPECIFIC_FORCE_RMS_LIMIT[scenario]
    for channel, (max_rms, min_correlation) in FIDELITY_LIMITS[scenario].items():
        block = metrics["fidelity"][channel]
        assert block["rms_error"] < max_rms, (channel, block)
        assert block["correlation"] > min_correlation, (channel, block)
