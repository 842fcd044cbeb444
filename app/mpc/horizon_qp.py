"""The MPC's quadratic program over the horizon, sparse, one PIQP solve per update.

Nodes `t_{k+1} = t_k + h_k`, k = 0 … N−1 (fine steps first, then coarse ones: the far future
needs less resolution); over step k the joint acceleration `a_k` is held. The QP is the sum of
its terms, each a module of app/mpc/terms/ with its derivation (`horizon_terms` lists them;
their layout, and how they make the QP together: app/mpc/terms/base.py):

- the model, equality rows: the joints' double integrator (`joint_dynamics`) and the perception
  state ξ driven by the linearised head cue's error to the aircraft cue (`perception_dynamics`);
- the cost, a time integral over the horizon:

      Σ_k h_k [ ξ_{k+1}ᵀ Cᵀ W_p C ξ_{k+1} + |q_{k+1} − q_n|²_{W_q} + |v_{k+1}|²_{W_v}
                + |a_k|²_{W_a} + w_R (1 + γ ρ_k) |e_R(q_{k+1})|² ]
      + Σ_k h̄_k |(a_k − a_{k−1}) / h̄_k|²_{W_j}
      + ξ_Nᵀ P_∞ ξ_N + T (|q_N − q_n|²_{W_q} + |v_N|²_{W_v} + |K (y_{N−1} − r_{N−1})|²_{W_p})

  the perceived error (`perceived_error_cost`), the posture, speed and acceleration
  (`regularisation`, with the terminal T of the posture and the speed), the jerk (`jerk`), the
  prior toward the washout's attitude weighed up near a gross false cue (`attitude_prior`), the
  perceived error's cost-to-go after the horizon (`cost_to_go`) and the last step's error felt
  as if it lasted (`sustained_error`);
- the limits at every node: joint position, speed and acceleration (`boxes`), the motor torque
  linearised in q, q̇ and q̈ about the predicted state (`torque`) and a braking row inside the
  hardware-stop parabola (`braking`).

The pattern is fixed; each update refills the values (app/mpc/sparse.py) and PIQP is updated,
not set up again. The variables are stage by stage, so the equality rows couple neighbouring
stages only: a banded KKT system for PIQP's multistage backend (`sparse_multistage`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import piqp

from app.mpc.config import MpcConfig
from app.mpc.cue_sensitivity import CueSensitivity
from app.mpc.perceived_error import PerceivedError
from app.mpc.terms.attitude_prior import AttitudePrior
from app.mpc.terms.base import Horizon, Linearisation, Qp, QpLimits, Term, Update
from app.mpc.terms.boxes import Boxes
from app.mpc.terms.braking import BrakingLimit
from app.mpc.terms.cost_to_go import CostToGo
from app.mpc.terms.jerk import JerkCost
from app.mpc.terms.joint_dynamics import JointDynamics
from app.mpc.terms.perceived_error_cost import PerceivedErrorCost
from app.mpc.terms.perception_dynamics import PerceptionDynamics
from app.mpc.terms.regularisation import JointRegularisation
from app.mpc.terms.sustained_error import SustainedError
from app.mpc.terms.torque import TorqueLimit


def horizon_terms(config: MpcConfig, horizon: Horizon, limits: QpLimits,
                  q_posture: np.ndarray, perception: PerceivedError) -> list[Term]:  # fmt: skip
    """The QP's terms with the config's weights (module docstring), in the order their shared
    entries add up (app/mpc/terms/base.py)."""
    hz, w, T = horizon, config, config.terminal_weight
    return [
        JointDynamics(hz),
        PerceptionDynamics(hz, perception),
        PerceivedErrorCost(hz, perception),
        CostToGo(hz, perception),
        JointRegularisation(
            "posture",
            hz,
            hz.q,
            w.workspace_weight,
            limits.half_range,
            T,
            np.asarray(q_posture, float),
        ),  # fmt: skip
        JointRegularisation("speed", hz, hz.v, w.speed_weight, limits.qd_max, T),
        JointRegularisation("acceleration", hz, hz.a, w.acceleration_weight, limits.qdd_max),
        JerkCost(hz, w.jerk_weight, limits.qdd_max),
        AttitudePrior(hz, w.attitude_weight, w.false_cue_weight),
        SustainedError(hz, perception, T),
        Boxes(hz, limits),
        TorqueLimit(hz, limits.tau_max),
        BrakingLimit(hz, limits),
    ]


@dataclass
class QpSolution:
    a: np.ndarray
    """(N, 7) accelerations per step."""
    q: np.ndarray
    """(N+1, 7) node positions, q[0] the initial state."""
    v: np.ndarray
    """(N+1, 7) node speeds."""
    xi: np.ndarray
    """(N+1, 15) perception states."""
    perceived_rms: np.ndarray
    """(6,) RMS over the horizon of the perceived error the plan predicts, per channel."""
    iterations: int
    solve_time_us: float
    cue_answer: np.ndarray | None = None
    """(N, 7, 6) ∂a_k/∂d, each step's acceleration per offset of the aircraft cue
    (app/mpc/cue_sensitivity.py), if asked for (`MpcConfig.answer_fresh_cue`)."""


class HorizonQp:
    """The sparse QP of one robot and one horizon (module docstring).

    Args:
        config: horizon, step and weights.
        dt: base period ΔT, s.
        limits: the joint limits the plan keeps.
        q_posture: the posture the workspace term pulls toward, (7,).
    """

    def __init__(
        self, config: MpcConfig, dt: float, limits: QpLimits, q_posture: np.ndarray
    ) -> None:
        self.perception = pe = PerceivedError()
        self.limits = limits
        self.horizon = hz = Horizon(tuple(config.horizon_step_ticks()), dt, limits, pe.n_states)
        self.qp = Qp(hz, horizon_terms(config, hz, limits, q_posture, pe))
        self.channel_weights = np.array(config.perceived_weights) / pe.thresholds**2
        """W_p,c before reweighting, 1/threshold² (app/mpc/terms/perceived_error_cost.py)."""
        self._solver = piqp.SparseSolver()
        s = self._solver.settings
        s.verbose = False
        s.max_iter = config.max_iter
        s.eps_abs = s.eps_rel = config.eps_abs
        s.kkt_solver = piqp.KKTSolver.sparse_multistage  # banded stages: O(N) per iteration
        self._set_up = False
        self.status = piqp.PIQP_UNSOLVED
        self._sensitivity = (CueSensitivity(self.qp, pe.thresholds) if config.answer_fresh_cue
                             else None)  # fmt: skip

    def solve(
        self,
        q0: np.ndarray,
        w0: np.ndarray,
        xi0: np.ndarray,
        a_prev: np.ndarray,
        lin: Linearisation,
        r: np.ndarray,
        channel_scale: np.ndarray,
    ) -> QpSolution | None:
        """The plan from the position `q0` reached with the mean speed `w0` over the last tick
        (the per-tick planner's state, app/planner/core.py) and the perception state `xi0`
        (15,); the plan's node speed is `v_0 = w0 + a_0 ΔT/2`, so that its first step extended
        one tick back passes through the planner's previous position (no jump where plans
        meet, app/mpc/plan.py). `a_prev` is the acceleration before it, about `lin`, toward
        the aircraft cue `r` (N, 6); each channel's perceived-error weight times
        `channel_scale` (6,); None if PIQP did not return SOLVED."""
        t0 = time.perf_counter()
        qp, hz = self.qp, self.horizon
        update = Update(q0, w0, xi0, a_prev, lin, r, self.channel_weights * channel_scale)
        qp.fill(update)
        hessian, equality = qp.hessian.matrix(), qp.equality.matrix()
        inequality, gradient = qp.inequality.matrix(), qp.scaled_gradient()
        solver = self._solver
        if self._set_up:  # the boxes are constant
            solver.update(P=hessian, c=gradient, A=equality, b=qp.b_eq, G=inequality,
                          h_l=qp.lower, h_u=qp.upper)  # fmt: skip
        else:
            solver.setup(hessian, gradient, equality, qp.b_eq, inequality, qp.lower, qp.upper,
                         *qp.scaled_boxes())  # fmt: skip
            self._set_up = True
        self.status = solver.solve()
        result = solver.result
        x = result.x * hz.scale
        if self.status != piqp.PIQP_SOLVED or not np.all(np.isfinite(x)):
            return None
        stage = x.reshape(hz.N, hz.stage)
        a = stage[:, hz.a : hz.q]
        q = np.vstack([q0, stage[:, hz.q : hz.v]])
        v = np.vstack([w0 + hz.v0_per_a0 * a[0], stage[:, hz.v : hz.xi]])
        xi = np.vstack([xi0, stage[:, hz.xi :]])
        perceived = xi[1:] @ self.perception.C.T
        answer = None
        if self._sensitivity is not None:
            dx = self._sensitivity.solve(result.x, result, update)
            answer = dx.reshape(hz.N, hz.stage, -1)[:, hz.a : hz.q]
        return QpSolution(
            a=a.copy(),
            q=q,
            v=v,
            xi=xi,
            perceived_rms=np.sqrt(hz.h @ perceived**2 / hz.h.sum()),
            iterations=int(result.info.iter),
            solve_time_us=(time.perf_counter() - t0) * 1e6,
            cue_answer=answer,
        )
