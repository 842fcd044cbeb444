"""Planner parameters (paper sections II–IV; `[planner]` table of a scenario)."""

from pydantic import Field

from app.config import Config


class PlannerConfig(Config):
    kp: float = Field(8.0, ge=0.0)
    """Proportional gain K_P of the Cartesian PID velocity law (eq. 31), 1/s."""
    kd: float = Field(2.0, ge=0.0)
    """Derivative gain K_D of eq. 31, dimensionless."""
    ki: float = Field(0.01, ge=0.0)
    """Integral gain K_I of eq. 31, 1/s²."""
    k1: float = Field(1.0, gt=0.0)
    """Weight K1 of the Cartesian tracking rows (eq. 35)."""
    k2: float = Field(0.05, ge=0.0)
    """Weight of the null-space damping of axis 1 (eq. 32, K2 = k2·diag[1, 0, …])."""
    k3: float = Field(0.01, ge=0.0)
    """Weight of the posture potential toward q_ref (eqs. 33–34)."""
    watchdog_s: float = Field(0.025, gt=0.0, le=1.0)
    """No fresh valid reference for this long: brake to standstill (safe_stop), s."""
