"""∂a/∂d of the horizon QP (app/mpc/cue_sensitivity.py): the KKT solve against PIQP solving the
QP again with the cue moved, on an update of a pilot's flight where the plan touches its limits."""

from pathlib import Path

import numpy as np
import pytest

from app.chain import MpcChain
from app.flight.core import make_cue_source
from app.mpc.cue_sensitivity import CueSensitivity
from app.scenario import load

REPO = Path(__file__).resolve().parent.parent


def _an_update_in_the_roll(seconds: float):
    """The QP, its inputs and solution at the last update of `seconds` of the aggressive stick
    flight (rolls and pulls: limits active)."""
    scenario = load(REPO / "scenarios" / "free_flight.toml",
                    ['pilot.input="file:scenarios/sticks/aggressive.csv"', f"duration_s={seconds}",
                     "planner.mpc.answer_fresh_cue=true"])  # fmt: skip
    chain, source = MpcChain(scenario), make_cue_source(scenario)
    qp = chain.mpc.qp
    seen = {}
    solve = qp.solve

    def spy(*args):
        seen["args"], seen["solution"] = args, solve(*args)
        return seen["solution"]

    qp.solve = spy
    dt = scenario.sample_time_s
    for tick in range(1, scenario.steps + 1):
        chain.step(source.step(), source.said(tick, tick * dt))
    return qp, seen["args"], seen["solution"]


@pytest.mark.parametrize("seconds", [3.0, 4.5, 5.5])
def test_the_answer_is_the_derivative_of_the_plan_in_the_cue(seconds: float) -> None:
    """PIQP at 1e-10 solves the update again with each channel of the cue moved by 1 % of its
    threshold: the change of the first two steps' accelerations (those a plan answers with)
    over the move is the KKT answer to within 10 % in every channel: measured at most 0.7 %,
    0.07 % and 6 % (f_z at 5.5 s, the same with moves 1000 times smaller: not a kink of the
    active set, which stays the same; PIQP's interior point is not the exact QP solution), where
    counting weakly active limits as active gave 4-39 % and a limit near its bound 23 %. At the
    run's tolerance (1e-6) the answer is the same to within 10 % in every channel too: it was
    exact with the torque rows in `a` alone; with their q and q̇ parts (app/mpc/terms/torque.py)
    1 % overall at 3 s, 8.8 % in ω_x, a limit near its bound there classed otherwise, and exact
    at 4.5 and 5.5 s."""
    qp, args, solution = _an_update_in_the_roll(seconds)
    q0, w0, xi0, a_prev, lin, r, scale = args
    settings = qp._solver.settings
    settings.eps_abs = settings.eps_rel = 1e-10
    settings.max_iter = 500
    base = qp.solve(q0, w0, xi0, a_prev, lin, r, scale)
    duals = qp._solver.result
    assert max(np.sum(duals.z_bl > 1e-4), np.sum(duals.z_l > 1e-4)) > 0  # limits active
    step = 0.01 * qp.perception.thresholds
    for c in range(6):
        moved = r.copy()
        moved[:, c] += step[c]
        again = qp.solve(q0, w0, xi0, a_prev, lin, moved, scale)
        measured = (again.a[:2] - base.a[:2]) / step[c]
        answer = base.cue_answer[:2, :, c]
        error = np.linalg.norm(measured - answer) / np.linalg.norm(measured)
        assert error < 0.1, (c, error, measured, answer)
    at_run_tolerance = solution.cue_answer[:2] - base.cue_answer[:2]
    for c in range(6):
        error = np.linalg.norm(at_run_tolerance[..., c]) / np.linalg.norm(base.cue_answer[:2, :, c])
        assert error < 0.1, (c, error)


def test_thresholds_must_be_six_positive_numbers() -> None:
    qp, _, _ = _an_update_in_the_roll(0.2)
    with pytest.raises(ValueError, match="6 positive numbers"):
        CueSensitivity(qp.qp, np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]))
