"""Washout parameters (paper section V; `[washout]` table of a scenario)."""

from typing import Literal

from pydantic import Field

from app.config import Config


class WashoutConfig(Config):
    k_acc: float = Field(1.0, gt=0.0, le=10.0)
    """Acceleration scaling K_acc of the translational channel (paper: 1), dimensionless."""
    omega_hp_rad_s: float = Field(1.5, gt=0.0, le=50.0)
    """Edge frequency ω_HP of the high- and low-pass filters (paper: 1.5), rad/s."""
    negative_g_compensation: bool = True
    """Negative-G compensation (section V-E, eqs. 53–54) on the tilt-coordination input."""
    negative_g_eta: float = Field(0.0, ge=0.0, le=1.0)
    """Threshold η of eq. 54: the largest share of g that the low-passed acceleration may cancel."""
    tilt_method: Literal["quaternion", "euler"] = "quaternion"
    """Tilt coordination: 'quaternion' (eqs. 43–48) or 'euler' (eq. 42, for comparison)."""
