"""Flight core on the real JSBSim: the shipped scenarios fly what their files say."""

import math
from pathlib import Path

import numpy as np
import pytest

from app.constants import G0
from app.flight.core import JSBSimCueSource, make_cue_source
from app.flight.synthetic import SyntheticCueSource
from app.scenario import ScenarioError, load

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def fly(name: str, overrides: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Run a scenario's cue source to its end; channels stacked over ticks."""
    scenario = load(SCENARIOS / f"{name}.toml", list(overrides))
    source = make_cue_source(scenario)
    samples = [source.step() for _ in range(scenario.steps)]
    out = {
        key: np.array([getattr(s, key) for s in samples])
        for key in (
            "f_A",
            "omega_A",
            "omega_dot_A",
            "q_LA",
            "euler_rad",
            "euler_rate_rad_s",
            "altitude_m",
            "airspeed_mps",
            "load_factor",
            "phase",
        )
    }
    out["t_s"] = scenario.sample_time_s * np.arange(1, scenario.steps + 1)
    return out


@pytest.fixture(scope="module")
def overhead():
    return fly("overhead")


def longest_run(mask: np.ndarray, dt_s: float) -> tuple[float, int]:
    """Duration (s) and first index of the longest run of True in `mask`."""
    best, best_start, start = 0, -1, None
    for i, m in enumerate(np.append(mask, False)):
        if m and start is None:
            start = i
        elif not m and start is not None:
            if i - start > best:
                best, best_start = i - start, start
            start = None
    return best * dt_s, best_start


def test_level_flight_specific_force_is_one_g_up(overhead):
    level = overhead["t_s"] < 20.0
    f, theta = overhead["f_A"][level], overhead["euler_rad"][level, 1]
    # f_A = (g sin θ, 0, g cos θ): the trim attitude (θ ≈ α ≈ 3.4°) tilts gravity into f_x
    expected = G0 * np.stack([np.sin(theta), 0.0 * theta, np.cos(theta)], axis=1)
    assert np.abs(f - expected).max() < 0.2, np.abs(f - expected).max(axis=0)
    assert np.abs(f[:, 1:] - [0.0, G0]).max() < 0.2
    assert np.abs(np.linalg.norm(f, axis=1) - G0).max() < 0.2


def test_overhead_holds_inverted_from_25_s_then_rolls_back(overhead):
    bank = np.degrees(overhead["euler_rad"][:, 0])
    inverted = np.abs(np.abs(bank) - 180.0) < 15.0
    held_s, start = longest_run(inverted, 0.004)
    assert held_s >= 4.0, f"inverted for {held_s:.2f} s, expected >= 4 s"
    assert abs(overhead["t_s"][start] - 25.0) < 1.0, f"inverted from {overhead['t_s'][start]} s"
    f_z = overhead["f_A"][start : start + 1000, 2]
    assert np.abs(f_z + G0).max() < 0.5 * G0, "inverted: the pilot hangs in the straps"
    assert np.abs(bank[-250:]).max() < 10.0, "back upright at the end"


def test_dive_pushes_below_minus_half_g_without_rolling():
    dive = fly("dive")
    negative_s, _ = longest_run(dive["load_factor"] <= -0.5, 0.004)
    assert negative_s >= 1.0, f"n <= -0.5 g for {negative_s:.2f} s, expected >= 1 s"
    assert np.degrees(np.abs(dive["euler_rad"][:, 0])).max() < 10.0
    assert dive["load_factor"].max() > 2.5, "pulls out"
    assert abs(np.degrees(dive["euler_rad"][-1, 1])) < 10.0, "nose back near the horizon"


def test_roll_goes_once_round_and_back_to_wings_level():
    roll = fly("roll")
    bank = np.unwrap(roll["euler_rad"][:, 0])
    assert math.degrees(bank.max() - bank[0]) == pytest.approx(360.0, abs=20.0)
    assert abs(math.degrees(bank[-1] - bank[0]) - 360.0) < 5.0, "ends wings level"
    assert np.ptp(roll["altitude_m"]) < 300.0
    assert np.degrees(roll["omega_A"][:, 0]).max() > 150.0, "rolls at the commanded rate"


def test_two_runs_give_identical_cues():
    shortened = ("segments.0.duration_s=1", "segments.1.duration_s=2", "duration_s=4")
    first, second = fly("dive", shortened), fly("dive", shortened)
    for key in first:
        assert np.array_equal(first[key], second[key]), key


def test_phase_names_follow_the_segments(overhead):
    t, phase = overhead["t_s"], overhead["phase"]
    assert set(phase[t < 24.4]) == {"level"}
    assert set(phase[(t > 24.6) & (t < 31.9)]) == {"inverted"}
    assert set(phase[t > 32.1]) == {"roll back"}


def test_trim_failure_is_a_scenario_error_naming_aircraft_and_condition():
    scenario = load(
        SCENARIOS / "roll.toml",
        ["aircraft.initial.altitude_ft=40000", "aircraft.initial.airspeed_kt=150"],
    )
    with pytest.raises(ScenarioError, match=r"'t38' \(T38\) does not trim at 40000 ft, 150 kt"):
        JSBSimCueSource(scenario)


def test_cue_source_follows_the_scenario():
    assert isinstance(make_cue_source(load(SCENARIOS / "lateral_step.toml")), SyntheticCueSource)
    assert isinstance(
        make_cue_source(load(SCENARIOS / "roll.toml", ["duration_s=1"])), JSBSimCueSource
    )
