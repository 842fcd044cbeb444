"""Headless CI scenarios: the paper's Figs. 6–8 and the aerobatic catalogue on real runs.

Thresholds of the specific-force RMS error and correlation are set just beyond what the runs
achieved when they were written (docs/fidelity.md lists the measured values), so a regression of
the washout, planner or plant fails here. No run may have a gross false cue (the delivered
specific force more than 90° off the aircraft's, docs/fidelity.md): the paper's scenarios and
the catalogue — `sequence` flies the loop, barrel roll, Immelmann, split S and
four-point roll in one flight, `cuban_eight` the sixth figure — as written, and the split S
entered 15 % slower and the four-point roll 15 % faster, on other headings (docs/fidelity.md
lists the wider sweep these were taken from, with the entries that still fail).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import read_metrics

from app.report.metrics import cell_roll_pitch_tilt_deg
from app.report.run_data import load_run

WITHOUT_COMPENSATION = "washout.negative_g_compensation=false"
SCENARIOS = (("lateral_step",), ("dive",), ("dive", WITHOUT_COMPENSATION), ("overhead",))
CATALOGUE = (
    ("sequence",),
    ("cuban_eight",),
    ("split_s", "aircraft.initial.airspeed_kt=212.5", "aircraft.initial.heading_deg=90"),
    ("four_point_roll", "aircraft.initial.airspeed_kt=437", "aircraft.initial.heading_deg=225"),
)
"""Runs that must be free of gross false cues besides SCENARIOS' (the uncompensated dive shows
its push by turning over, the trade the compensation exists to avoid: it is not checked). The
roll is checked for limits only: it still has one of 0.32 s (docs/fidelity.md)."""

# scenario: {channel: (max RMS error m/s², min Pearson correlation or None)}, measured values in
# the docs. The compensated dive holds the cell's f_z near +1 g by design (the paper's trade): its
# f_z is checked for the size of the error only.
FIDELITY_LIMITS = {
    "lateral_step": {"f_y": (0.40, 0.85)},
    "dive": {"f_x": (0.7, 0.65), "f_z": (13.6, None)},
    "overhead": {"f_y": (2.5, 0.45), "f_z": (2.0, 0.97)},
}
SPECIFIC_FORCE_RMS_LIMIT = {"lateral_step": 0.45, "dive": 13.6, "overhead": 3.3}
TOTAL_ERROR_LIMIT = {"lateral_step": 1.2, "dive": 14.0, "overhead": 12.0}
"""perception.total_error, just beyond the measured values."""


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


@pytest.mark.parametrize("args", SCENARIOS + CATALOGUE + (("roll",),), ids=lambda a: "-".join(a))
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
        if min_correlation is not None:
            assert block["correlation"] > min_correlation, (channel, block)
    assert metrics["perception"]["total_error"] < TOTAL_ERROR_LIMIT[scenario]


@pytest.mark.parametrize(
    "args", [a for a in SCENARIOS if WITHOUT_COMPENSATION not in a] + list(CATALOGUE),
    ids=lambda a: "-".join(a),
)  # fmt: skip
def test_no_gross_false_cues(headless_run, args: tuple[str, ...]) -> None:
    gross = read_metrics(headless_run(*args))["fidelity"]["gross_false_cues"]
    assert gross == {"count": 0, "total_s": 0.0, "longest_s": 0.0}, gross


def test_no_false_cue_at_the_start(headless_run) -> None:
    """Issue 24: the T-38 trimmed 3.4° nose up flies steadily for 3 s before the dive's push:
    the cell leans back as much from the first tick, no ramp of f_x, no pitch rate."""
    run = load_run(headless_run("dive"))
    first = run.state.tick <= round(1.0 / run.sample_time_s)
    ticks = run.state.tick[first]
    f_x = run.state["f_H"][first, 0]
    np.testing.assert_allclose(f_x[1:], run.cue.at(ticks[1:], "f_A")[:, 0], atol=0.1)
    assert np.degrees(np.abs(run.state["omega_H"][first][1:, 1])).max() < 1.0
