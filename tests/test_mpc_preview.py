"""The MPC's preview: the oracle is the flown cue, bit for bit; the constant one holds."""

import numpy as np
import pytest

from app.chain import make_washout
from app.flight.core import make_cue_source
from app.mpc.preview import ConstantPreview, OraclePreview, cue_channels
from app.scenario import REPO, load


def oracle_of(loaded):
    return OraclePreview(make_cue_source(loaded), loaded.steps, make_washout(loaded.washout, 0.004))


@pytest.mark.parametrize(
    "scenario, seconds", [("overhead", 27.0), ("barrel_roll", 6.0), ("lateral_step", 3.0)]
)
def test_the_oracle_is_exactly_the_cue_the_flight_flies(scenario, seconds):
    """Through the roll into inverted flight (overhead 24.5 … 27 s), a barrel roll's entry, a
    synthetic step: JSBSim and the autopilot are deterministic, so the cue flown ahead at
    build time equals the cue flown in the run."""
    loaded = load(REPO / "scenarios" / f"{scenario}.toml", [f"duration_s={seconds}"])
    oracle = oracle_of(loaded)
    flown = make_cue_source(loaded)
    for tick in range(1, loaded.steps + 1):
        out = flown.step()
        oracle.observe(tick, cue_channels(out.f_A, out.omega_A))
    assert oracle.mismatches == 0
    assert np.ptp(oracle.cues[:, :3], axis=0).max() > 1.0  # the cue did change


def test_a_different_flight_is_seen_as_mismatches():
    loaded = load(REPO / "scenarios" / "lateral_step.toml", ["duration_s=3"])
    oracle = oracle_of(loaded)
    other = make_cue_source(
        load(
            REPO / "scenarios" / "lateral_step.toml",
            ["duration_s=3", "synthetic.signals.0.amplitude=1.5"],
        )
    )
    for tick in range(1, loaded.steps + 1):
        out = other.step()
        oracle.observe(tick, cue_channels(out.f_A, out.omega_A))
    assert oracle.mismatches == loaded.steps - round(1.0 / loaded.sample_time_s) + 1


def test_ticks_beyond_the_run_hold_its_last_cue():
    loaded = load(REPO / "scenarios" / "lateral_step.toml", ["duration_s=2"])
    oracle = oracle_of(loaded)
    np.testing.assert_array_equal(oracle.at(np.array([loaded.steps + 100])), oracle.cues[-1:])
    np.testing.assert_array_equal(oracle.at(np.array(0)), oracle.cues[1])


def test_constant_holds_the_cue_of_the_held_tick_over_any_horizon():
    preview = ConstantPreview(np.array([0, 0, 9.8, 0, 0, 0]))
    preview.observe(5, np.array([1.0, 2, 3, 4, 5, 6]))
    preview.observe(7, np.array([7.0, 7, 7, 7, 7, 7]))  # arrived ahead of the MPC's ticks
    assert preview.at(np.arange(10, 70).reshape(5, 12)).shape == (5, 12, 6)
    np.testing.assert_array_equal(preview.at(np.array([99]))[0], [0, 0, 9.8, 0, 0, 0])
    preview.hold_after(6)
    np.testing.assert_array_equal(preview.at(np.array([99]))[0], [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(preview.at(np.array([5, 4]))[1], [0, 0, 9.8, 0, 0, 0])
    preview.hold_after(7)
    np.testing.assert_array_equal(preview.at(np.array([99]))[0], [7, 7, 7, 7, 7, 7])
