"""The aerobatic catalogue (issue 18), measured on the cue as the flight core records it.

Each figure is flown by the flight core alone (real JSBSim and the maneuver autopilot at 250 Hz,
no bus) from its file's entry and from entries the file does not have: 15 % slower and 15 %
faster (`aircraft.initial.airspeed_kt`) on other headings. What is measured comes from the cue:
body rates integrated over the figure (ω_A = (p, −q, −r)), attitude, altitude and airspeed; the
figure is the run of ticks whose phase names it (`"<figure>: <segment>"`). A few end-to-end runs
through the whole pipeline (headless lockstep) check that the cell stays within its limits.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from runs import read_metrics

from app.flight.config import load_aircraft
from app.flight.core import JSBSimCueSource
from app.flight.model import KT
from app.scenario import AIRCRAFT_DIR, load, validate

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ENTRIES = {"file": (1.0, None), "slow": (0.85, 137.0), "fast": (1.15, 290.0)}
"""Entry: airspeed factor on the file's value, heading (deg; None: the file's)."""
STALL_MARGIN = 1.2
HOLD_RATE_DEG_S = 10.0
"""|p| under which a roll is holding a point."""
ROLLING_DEG_S = 20.0
"""|p| above which the aircraft is rolling."""


@dataclass
class Flight:
    """One flight's cue, stacked over ticks (SI, degrees where the name says so)."""

    dt: float
    phase: np.ndarray
    p_deg_s: np.ndarray
    q_deg_s: np.ndarray
    roll_deg: np.ndarray
    heading_deg: np.ndarray
    altitude_m: np.ndarray
    airspeed_mps: np.ndarray
    load_factor: np.ndarray

    def window(self, figure: str) -> np.ndarray:
        """Indices of the ticks flying `figure`."""
        ticks = np.flatnonzero([str(p).startswith(f"{figure}: ") for p in self.phase])
        assert len(ticks), f"no phase of figure {figure!r} in {sorted(set(self.phase))}"
        assert np.all(np.diff(ticks) == 1), f"figure {figure!r} is flown in pieces"
        return ticks

    def rotation_deg(self, rate_deg_s: np.ndarray, ticks: np.ndarray) -> float:
        return float(rate_deg_s[ticks].sum() * self.dt)

    def heading_change_deg(self, ticks: np.ndarray) -> float:
        return _wrap_deg(self.heading_deg[ticks[-1]] - self.heading_deg[ticks[0]])

    def climb_m(self, ticks: np.ndarray) -> float:
        return float(self.altitude_m[ticks[-1]] - self.altitude_m[ticks[0]])

    def flight_path_deg(self) -> np.ndarray:
        """Flight-path angle from the altitude rate and the airspeed, deg."""
        climb_rate = np.gradient(self.altitude_m, self.dt)
        return np.degrees(np.arcsin(np.clip(climb_rate / self.airspeed_mps, -1.0, 1.0)))


def _wrap_deg(angle: float) -> float:
    return (angle + 180.0) % 360.0 - 180.0


def entry_overrides(name: str, entry: str) -> tuple[str, ...]:
    """`--set` overrides of an entry: the file's airspeed scaled, another heading."""
    factor, heading = ENTRIES[entry]
    if entry == "file":
        return ()
    airspeed = load(SCENARIOS / f"{name}.toml").aircraft.initial.airspeed_kt * factor
    return (
        f"aircraft.initial.airspeed_kt={airspeed:.1f}",
        f"aircraft.initial.heading_deg={heading}",
    )


@cache
def fly(name: str, overrides: tuple[str, ...] = ()) -> Flight:
    scenario = load(SCENARIOS / f"{name}.toml", list(overrides))
    source = JSBSimCueSource(scenario)
    cues = [source.step() for _ in range(scenario.steps)]
    omega = np.degrees([c.omega_A for c in cues])
    euler = np.degrees([c.euler_rad for c in cues])
    return Flight(
        dt=scenario.sample_time_s,
        phase=np.array([c.phase for c in cues]),
        p_deg_s=omega[:, 0],
        q_deg_s=-omega[:, 1],
        roll_deg=euler[:, 0],
        heading_deg=euler[:, 2],
        altitude_m=np.array([c.altitude_m for c in cues]),
        airspeed_mps=np.array([c.airspeed_mps for c in cues]),
        load_factor=np.array([c.load_factor for c in cues]),
    )


def equivalent_airspeed_kt(true_mps: np.ndarray, altitude_m: np.ndarray) -> np.ndarray:
    """Equivalent airspeed from true airspeed in the ISA troposphere (JSBSim's atmosphere)."""
    density_ratio = (1.0 - 2.25577e-5 * altitude_m) ** 4.2559
    return true_mps * np.sqrt(density_ratio) / KT


def stall_kt() -> float:
    return load_aircraft("t38", AIRCRAFT_DIR).stall_speed_keas


def check_above_stall(flight: Flight, ticks: np.ndarray) -> None:
    eas = equivalent_airspeed_kt(flight.airspeed_mps[ticks], flight.altitude_m[ticks])
    assert eas.min() > STALL_MARGIN * stall_kt(), f"slowest {eas.min():.0f} kt EAS"


def check_loop(flight: Flight, figure: str = "loop") -> None:
    ticks = flight.window(figure)
    pitch = flight.rotation_deg(flight.q_deg_s, ticks)
    roll = flight.rotation_deg(flight.p_deg_s, ticks)
    assert abs(pitch - 360.0) <= 30.0, f"pitched through {pitch:.0f}°"
    assert abs(roll) <= 30.0, f"rolled through {roll:.0f}°"
    assert abs(flight.heading_change_deg(ticks)) <= 15.0, flight.heading_change_deg(ticks)
    assert abs(flight.climb_m(ticks)) <= 300.0, f"exit {flight.climb_m(ticks):+.0f} m"
    check_above_stall(flight, ticks)


def _check_reversal(flight: Flight, figure: str) -> np.ndarray:
    ticks = flight.window(figure)
    turn = abs(flight.heading_change_deg(ticks))
    assert abs(turn - 180.0) <= 15.0, f"heading changed by {turn:.0f}°"
    assert abs(flight.roll_deg[ticks[-1]]) < 15.0, f"exit bank {flight.roll_deg[ticks[-1]]:.0f}°"
    check_above_stall(flight, ticks)
    return ticks


def check_immelmann(flight: Flight, figure: str = "immelmann") -> None:
    ticks = _check_reversal(flight, figure)
    assert flight.climb_m(ticks) > 500.0, f"climbed {flight.climb_m(ticks):.0f} m"


def check_split_s(flight: Flight, figure: str = "split-S") -> None:
    ticks = _check_reversal(flight, figure)
    assert flight.climb_m(ticks) < -500.0, f"climbed {flight.climb_m(ticks):.0f} m"


def roll_bursts(flight: Flight, ticks: np.ndarray) -> list[np.ndarray]:
    """The runs of ticks within `ticks` where the aircraft rolls faster than ROLLING_DEG_S."""
    rolling = np.abs(flight.p_deg_s[ticks]) > ROLLING_DEG_S
    edges = np.diff(np.concatenate([[0], rolling.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [ticks[a:b] for a, b in zip(starts, ends, strict=True)]


def check_cuban_eight(flight: Flight, figure: str = "cuban eight") -> None:
    ticks = flight.window(figure)
    bursts = roll_bursts(flight, ticks)
    assert len(bursts) == 2, f"{len(bursts)} rolls"
    gamma = flight.flight_path_deg()
    for burst in bursts:
        roll = flight.rotation_deg(flight.p_deg_s, burst)
        assert abs(abs(roll) - 180.0) <= 30.0, f"a half roll of {roll:.0f}°"
        line = gamma[burst]
        assert np.abs(line + 45.0).max() <= 10.0, f"on a {line.min():.0f}…{line.max():.0f}° line"
    assert abs(flight.heading_change_deg(ticks)) <= 20.0, flight.heading_change_deg(ticks)
    check_above_stall(flight, ticks)


def check_barrel_roll(flight: Flight, figure: str = "barrel roll") -> None:
    ticks = flight.window(figure)
    roll = flight.rotation_deg(flight.p_deg_s, ticks)
    assert abs(roll - 360.0) <= 40.0, f"rolled through {roll:.0f}°"
    assert flight.load_factor[ticks].min() > 0.0, f"n down to {flight.load_factor[ticks].min()}"
    assert abs(flight.heading_change_deg(ticks)) <= 20.0, flight.heading_change_deg(ticks)


def holds_s(flight: Flight, ticks: np.ndarray) -> list[float]:
    """Durations of the holds between the first and the last roll burst of `ticks`, s."""
    bursts = roll_bursts(flight, ticks)
    between = np.arange(bursts[0][-1] + 1, bursts[-1][0])
    still = np.abs(flight.p_deg_s[between]) < HOLD_RATE_DEG_S
    edges = np.diff(np.concatenate([[0], still.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(b - a) * flight.dt for a, b in zip(starts, ends, strict=True)]


def check_four_point_roll(flight: Flight, figure: str = "four-point roll") -> None:
    ticks = flight.window(figure)
    roll = flight.rotation_deg(flight.p_deg_s, ticks)
    assert abs(roll - 360.0) <= 30.0, f"rolled through {roll:.0f}°"
    holds = [h for h in holds_s(flight, ticks) if h >= 0.4]
    assert len(holds) >= 3, f"holds of {holds_s(flight, ticks)} s"


CHECKS = {
    "loop": check_loop,
    "immelmann": check_immelmann,
    "split_s": check_split_s,
    "cuban_eight": check_cuban_eight,
    "barrel_roll": check_barrel_roll,
    "four_point_roll": check_four_point_roll,
}


@pytest.mark.parametrize("entry", sorted(ENTRIES))
@pytest.mark.parametrize("name", sorted(CHECKS))
def test_figure_from_any_entry(name: str, entry: str) -> None:
    CHECKS[name](fly(name, entry_overrides(name, entry)))


@pytest.mark.parametrize("entry", ["file", "slow"])
def test_sequence_flies_five_figures(entry: str) -> None:
    flight = fly("sequence", entry_overrides("sequence", entry))
    figures = {str(p).split(": ")[0] for p in flight.phase if ": " in str(p)}
    assert figures == {"loop", "barrel roll", "immelmann", "split-S", "four-point roll"}
    check_loop(flight)
    check_barrel_roll(flight)
    check_immelmann(flight)
    check_split_s(flight)
    check_four_point_roll(flight)


def test_a_figure_that_is_not_flown_fails_its_check() -> None:
    """The checks can fail: a loop cut short by its longest duration is not a loop."""
    short = fly("loop", ("segments.2.duration_s=20", "segments.2.until=duration", "duration_s=40"))
    with pytest.raises(AssertionError, match="pitched through"):
        check_loop(short)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["four_point_roll", "barrel_roll"])
def test_figure_end_to_end_within_limits(headless_run, name: str) -> None:
    metrics = read_metrics(headless_run(name))
    assert metrics["completed"], metrics
    for side in ("planner", "plant"):
        assert metrics["limit_violations"][side] == dict.fromkeys(
            ("position", "velocity", "acceleration", "torque"), 0
        ), (side, metrics["limit_violations"])


def test_vertical_line_held_to_a_speed() -> None:
    """Pull to the vertical, hold the up-line until the airspeed has fallen to 200 kt, pull over
    the top to inverted: straight up for seconds (where Euler roll and heading are singular)
    without a roll, and the line ends at its speed."""
    line = {"figure": "up-line", "throttle": 1.0}
    data = {
        "name": "up_line",
        "duration_s": 40.0,
        "aircraft": {"initial": {"altitude_ft": 10000.0, "airspeed_kt": 450.0}},
        "segments": [
            {"name": "level", "kind": "level", "duration_s": 2.0},
            {
                **line,
                "name": "pull up",
                "kind": "pull",
                "angle_deg": 90.0,
                "load_factor": 5.0,
                "until": "done",
                "duration_s": 15.0,
            },
            {
                **line,
                "name": "vertical",
                "kind": "line",
                "until": "airspeed_below",
                "airspeed_kt": 200.0,
                "duration_s": 20.0,
            },
            {
                **line,
                "name": "over the top",
                "kind": "pull",
                "angle_deg": 90.0,
                "load_factor": 4.0,
                "until": "done",
                "duration_s": 15.0,
            },
            {"name": "level", "kind": "level", "duration_s": 5.0},
        ],
    }
    scenario = validate(data)
    source = JSBSimCueSource(scenario)
    cues = [source.step() for _ in range(scenario.steps)]
    phase = np.array([c.phase for c in cues])
    up = np.flatnonzero(phase == "up-line: vertical")
    assert len(up) * scenario.sample_time_s > 3.0, "seconds on the line"
    pitch = np.degrees([cues[i].euler_rad[1] for i in up])
    assert pitch.min() > 80.0, f"nose down to {pitch.min():.0f}° on the vertical line"
    roll = np.degrees(sum(cues[i].omega_A[0] for i in up) * scenario.sample_time_s)
    assert abs(roll) < 5.0, f"rolled {roll:.0f}° on the line"
    over = np.flatnonzero(phase == "up-line: over the top")
    start = cues[over[0]]
    eas = equivalent_airspeed_kt(np.array([start.airspeed_mps]), np.array([start.altitude_m]))[0]
    assert abs(eas - 200.0) < 10.0, f"left the line at {eas:.0f} kt EAS"
    bank = np.degrees(cues[over[-1]].euler_rad[0])
    assert abs(bank) > 165.0, f"bank {bank:.0f}° after the pull over the top: not inverted"


def test_five_g_pull_loops_without_rolling() -> None:
    """The issue's report: a long 5 g pull (kind load_factor) used to roll through 350° over
    the top; beyond 60° from the horizon it now holds the wings in the plane of the pull."""
    flight = fly(
        "barrel_roll",
        (
            "aircraft.initial.airspeed_kt=450",
            "segments.1.kind=load_factor",
            "segments.1.load_factor=5",
            "segments.1.until=duration",
            "segments.1.throttle=1",
            "segments.1.duration_s=30",
            "duration_s=33",
        ),
    )
    ticks = np.flatnonzero(flight.phase == "barrel roll: barrel roll")
    pitch = flight.rotation_deg(flight.q_deg_s, ticks)
    assert pitch > 300.0, f"pitched through {pitch:.0f}°: not round the loop"
    assert abs(flight.rotation_deg(flight.p_deg_s, ticks)) < 5.0
    assert abs(flight.heading_change_deg(ticks)) < 5.0
