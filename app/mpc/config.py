"""MPC parameters (`[planner.mpc]` table of a scenario; used when `planner.kind = "mpc"`).

The horizon, its step and the update period are whole base periods ΔT, so every plan node and
every update falls on a tick (docs/planner.md#mpc). The cost weights are dimensionless: each
term is a time integral over the horizon of a quantity normalised by its natural scale (the
channel's perception threshold, the joint's half range, speed or acceleration limit), so a
weight of 1 makes one threshold of perceived error cost as much as half the joint range.
"""

from typing import Literal

from pydantic import Field, model_validator

from app.config import Config


class MpcConfig(Config):
    horizon_steps: int = Field(60, ge=5, le=200)
    """Nodes N of the horizon; its length is N · step_ticks · ΔT (60 × 48 ms = 2.88 s, as
    Katliar et al. 2018)."""
    step_ticks: int = Field(12, ge=1, le=100)
    """Length of one horizon step in base periods ΔT (12 × 4 ms = 48 ms)."""
    update_ticks: int = Field(12, ge=1, le=250)
    """A new plan every this many ticks (12 × 4 ms = 48 ms, 20.8 Hz); it is computed from the
    commanded state at its update tick and used from one update period later (the solve's
    budget), docs/planner.md#mpc."""
    preview: Literal["oracle", "constant"] = "oracle"
    """Future aircraft cue over the horizon: 'oracle' flies the scenario's cue source ahead of
    the run (scripted flights are deterministic), 'constant' holds the newest cue (live input)."""
    perceived_weights: tuple[float, float, float, float, float, float] = (1, 1, 1, 1, 1, 1)
    """Weight of the perceived cue error per channel (f_x, f_y, f_z, ω_x, ω_y, ω_z), each
    channel normalised by its perception threshold (app/report/perception.py); each in
    (0, 1e6], dimensionless."""
    workspace_weight: float = Field(0.05, ge=0.0, le=1e6)
    """Weight of each joint's distance from the preferred posture (`planner.q_posture`),
    normalised by half its range, dimensionless."""
    speed_weight: float = Field(0.05, ge=0.0, le=1e6)
    """Weight of each joint's speed, normalised by its speed limit, dimensionless."""
    acceleration_weight: float = Field(0.01, ge=0.0, le=1e6)
    """Weight of each joint's acceleration, normalised by its limit, dimensionless."""
    jerk_weight: float = Field(1.0, ge=0.0, le=1e6)
    """Weight of the change of acceleration from one step to the next, normalised by the
    acceleration limit per second, dimensionless."""
    terminal_weight: float = Field(10.0, ge=0.0, le=1e6)
    """The horizon's last node weighs its posture and speed terms this many seconds' worth
    (and its perceived error by the error's cost-to-go, docs/planner.md#mpc), s."""
    tracking_bandwidth_rad_s: float = Field(20.0, gt=0.0, le=100.0)
    """Bandwidth ω_t of the per-tick planner's joint tracking of the plan (critically damped),
    rad/s."""
    max_iter: int = Field(100, ge=5, le=1000)
    """PIQP iteration cap per solve; any status but SOLVED is a failed solve."""
    eps_abs: float = Field(1e-6, gt=0.0, le=1e-2)
    """PIQP absolute and relative tolerance, on the scaled problem."""

    @model_validator(mode="after")
    def _update_inside_horizon(self) -> "MpcConfig":
        bad = [w for w in self.perceived_weights if not 0.0 < w <= 1e6]
        if bad:
            raise ValueError(f"perceived_weights = {list(self.perceived_weights)}: each in (0, 1e6]")
        span = self.horizon_steps * self.step_ticks
        if 2 * self.update_ticks > span:
            raise ValueError(
                f"update_ticks = {self.update_ticks}: a plan is used up to two update periods "
                f"after it is computed, so it must be at most half the horizon "
                f"(horizon_steps × step_ticks = {span} ticks)"
            )
        return self
