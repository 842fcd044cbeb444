"""Fidelity metrics: Pearson correlation, false cues, the per-channel block of metrics.json."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.report.metrics import (
    CHANNELS,
    compute_metrics,
    false_cue_intervals,
    fidelity,
    pearson,
)
from app.report.run_data import RunData, Series
from app.robot import load_robot

DT = 0.004


def _run(f_A: np.ndarray, f_H: np.ndarray) -> RunData:
    """A run of n ticks whose cue and head IMU differ only in specific force."""
    n = len(f_A)
    tick = np.arange(1, n + 1)
    cue = Series(tick, {"t_s": tick * DT, "f_A": f_A, "omega_A": np.zeros((n, 3))}, {})
    state = Series(tick, {"f_H": f_H, "omega_H": np.zeros((n, 3))}, {})
    empty = Series(np.zeros(0, dtype=np.int64), {}, {})
    return RunData(cue=cue, reference=empty, command=empty, state=state)


def test_pearson_of_scaled_shifted_and_inverted_signals() -> None:
    a = np.sin(np.linspace(0.0, 6.0, 200))
    assert pearson(a, 3.0 * a + 1.0) == pytest.approx(1.0)
    assert pearson(a, -a) == pytest.approx(-1.0)
    assert math.isnan(pearson(a, np.full_like(a, 2.0)))


def test_false_cue_needs_opposite_sign_threshold_and_duration() -> None:
    aircraft = np.ones(100)
    delivered = np.ones(100)
    delivered[10:40] = -0.5  # 30 ticks = 0.12 s: a false cue
    delivered[50:80] = -0.1  # opposite, but under the threshold
    delivered[85:95] = -0.5  # 10 ticks = 0.04 s: too short
    assert false_cue_intervals(aircraft, delivered, 0.17, DT, 0.1) == [(10, 40)]
    assert false_cue_intervals(aircraft, delivered, 0.05, DT, 0.1) == [(10, 40), (50, 80)]
    assert false_cue_intervals(aircraft, delivered, 0.17, DT, 0.01) == [(10, 40), (85, 95)]


def test_fidelity_per_channel() -> None:
    n = 500
    f_A = np.zeros((n, 3))
    f_A[:, 1] = np.sin(np.arange(n) * 0.02)
    f_A[:, 2] = 9.81
    f_H = f_A.copy()
    f_H[:, 1] = -0.5 * f_A[:, 1]  # inverted and scaled: the whole positive half-wave is false
    block = fidelity(_run(f_A, f_H), 0.17, math.radians(3.0), 0.1)
    assert set(CHANNELS) <= set(block)
    assert block["f_y"]["correlation"] == pytest.approx(-1.0)
    assert block["f_y"]["rms_error"] == pytest.approx(1.5 * np.sqrt(np.mean(f_A[:, 1] ** 2)))
    assert block["f_y"]["false_cues"]["count"] >= 1
    assert block["f_z"]["rms_error"] == pytest.approx(0.0)
    assert block["f_x"]["false_cues"]["count"] == 0


def test_metrics_of_a_run_have_the_design_keys_and_fidelity(headless_run) -> None:
    from app.report.run_data import load_run

    run = load_run(headless_run("lateral_step"))
    metrics = compute_metrics(run, load_robot().limits, "lateral_step", 1.0)
    for key in (
        "scenario",
        "steps",
        "sample_time_s",
        "wall_time_s",
        "limit_violations",
        "cue",
        "tracking",
        "cell",
        "solver",
        "bus",
        "aircraft",
        "perception",
    ):
        assert key in metrics
    assert set(metrics["cell"]) == {"max_abs_roll_deg", "max_abs_pitch_deg", "max_tilt_deg"}
    assert metrics["fidelity"]["gross_false_cues"]["count"] == 0
    assert 0.0 < metrics["perception"]["total_error"] < 10.0
    f_y = metrics["fidelity"]["f_y"]
    assert f_y["correlation"] > 0.5
    strict = compute_metrics(
        run, load_robot().limits, "lateral_step", 1.0, force_threshold_mps2=100.0
    )
    assert strict["fidelity"]["f_y"]["false_cues"]["count"] == 0
    assert strict["fidelity"]["thresholds"]["force_mps2"] == 100.0


def test_perception_block_and_total_error() -> None:
    """A sustained lateral offset c is perceived as K c on f_y (the otoliths' DC gain) from the
    first tick, nothing else differs: total_error = (K c / threshold_y) / 6."""
    from app.report.metrics import perception
    from app.report.perception import OTOLITH, THRESHOLDS

    n, c = 1000, 0.3
    f_A = np.tile([0.0, 0.0, 9.81], (n, 1))
    f_H = f_A + [0.0, c, 0.0]
    block = perception(_run(f_A, f_H), 0.1)
    assert block["f_y"]["rms_error"] == pytest.approx(OTOLITH.gain * c, rel=1e-9)
    assert block["f_y"]["threshold"] == THRESHOLDS[1]
    for name in ("f_x", "f_z", "omega_x", "omega_y", "omega_z"):
        assert block[name]["rms_error"] == pytest.approx(0.0, abs=1e-9), name
    assert block["total_error"] == pytest.approx(OTOLITH.gain * c / THRESHOLDS[1] / 6, rel=1e-9)
    assert block["f_y"]["false_cues"]["count"] == 0, "the aircraft's f_y is 0: no opposite sign"
    same = perception(_run(f_A, f_A), 0.1)
    assert same["total_error"] == pytest.approx(0.0, abs=1e-12)


def _until(s: Series, tick: int) -> Series:
    keep = s.tick <= tick
    index = np.flatnonzero(keep)
    return Series(s.tick[keep], {k: v[keep] for k, v in s.fields.items()},
                  {k: [v[i] for i in index] for k, v in s.text.items()})  # fmt: skip


def test_coverage_says_how_much_of_the_intended_run_the_recording_holds(headless_run) -> None:
    from app.report.run_data import load_run

    run = load_run(headless_run("lateral_step"))
    steps = int(run.state.tick[-1])
    whole = compute_metrics(run, load_robot().limits, "lateral_step", 1.0, steps=steps)
    assert whole["steps"] == steps and whole["coverage"]["share"] == 1.0
    assert set(whole["coverage"]["topics"].values()) == {1.0}
    cut = steps // 4  # the run ended a quarter of the way in
    part = RunData(*(_until(s, cut) for s in (run.cue, run.reference, run.command, run.state)),
                   stats=run.stats)  # fmt: skip
    metrics = compute_metrics(part, load_robot().limits, "lateral_step", 1.0, steps=steps)
    covered = metrics["coverage"]
    assert metrics["steps"] == steps
    assert covered["share"] == pytest.approx(cut / steps)
    assert covered["covered_s"] == pytest.approx(cut * run.sample_time_s)
    assert covered["duration_s"] == pytest.approx(steps * run.sample_time_s)
    assert metrics["speed_factor"] == pytest.approx(covered["covered_s"])  # over 1 s of wall


def test_violations_of_each_kind_in_a_recording_are_counted_tick_by_tick(tmp_path) -> None:
    """A recording (the recorder's own writer) of 30 quiet ticks at home, with known violations
    written into some: the counts are exactly those ticks. The plant's torque is judged by its
    controllers' demand: an applied torque at the limit with a demand beyond it is a saturated
    tick; a demand within the limit is none, whatever the applied torque reads."""
    import msgspec
    from viewer_helpers import messages_at

    from app import messages as m
    from app.bus.recording import RecordingWriter
    from app.report.run_data import load_run

    robot = load_robot()
    lim = robot.limits
    over = {
        m.Command: {
            5: ("q", 1, lim.q_max[1] + 0.01),  # position
            7: ("qd", 2, -1.01 * lim.qd_max[2]),  # velocity
            9: ("qdd", 3, 1.01 * lim.qdd_max[3]),  # acceleration
            11: ("tau", 4, 1.02 * lim.tau_max[4]),  # beyond the planner's 1 % torque tolerance
            12: ("tau", 4, 1.005 * lim.tau_max[4]),  # within it: not counted
        },
        m.PlantState: {
            4: ("q", 0, lim.q_min[0] - 0.01),  # position
            6: ("qd", 5, 1.01 * lim.qd_max[5]),  # velocity (and, from 0.5 to it and back,
            # the finite-difference acceleration of ticks 6 and 7 if beyond 1.1 q̈_max)
            13: ("tau_demand", 6, 1.5 * lim.tau_max[6]),  # a saturated motor
            14: ("tau", 6, lim.tau_max[6]),  # applied at the limit, the demand within: none
        },
    }
    path = tmp_path / "run.mcap"
    writer = RecordingWriter(path)
    for tick in range(1, 31):
        for msg in messages_at(robot, robot.q_home, tick):
            change = over.get(type(msg), {}).get(tick)
            if change is not None:
                name, joint, value = change
                values = list(getattr(msg, name))
                values[joint] = float(value)
                msg = msgspec.structs.replace(msg, **{name: tuple(values)})
            writer.write(msg)
    writer.close()
    metrics = compute_metrics(load_run(path), lim, "known", 1.0)
    jump = abs(1.01 * lim.qd_max[5] - 0.5) / 0.004 > 1.1 * lim.qdd_max[5]
    assert metrics["limit_violations"] == {
        "planner": {"position": 1, "velocity": 1, "acceleration": 1, "torque": 1},
        "plant": {"position": 1, "velocity": 1, "acceleration": 2 if jump else 0, "torque": 1},
    }, metrics["limit_violations"]
    assert metrics["torque_saturation"]["ticks"] == 1
    assert metrics["torque_saturation"]["by_joint"] == [0, 0, 0, 0, 0, 0, 1]
    assert metrics["torque_saturation"]["max_demand_share"] == pytest.approx(1.5)
