"""Washout parameters (paper section V; `[washout]` table of a scenario).

The paper gives ω_HP = 1.5 rad/s and K_acc = 1 (section VI); every other default is ours and is
explained in docs/washout.md. Bounds make a nonsensical value a validation error at load time.
"""

from typing import Literal

from pydantic import Field

from app.config import Config


class WashoutConfig(Config):
    k_acc: float = Field(1.0, gt=0.0, le=10.0)
    """Acceleration scaling K_acc of the translational channel (paper: 1), dimensionless."""
    omega_hp_rad_s: float = Field(1.5, gt=0.0, le=50.0)
    """Edge frequency ω_HP of the high- and low-pass filters (paper: 1.5), rad/s: the
    translational high-pass, the tilt low-pass and the rotational high-pass all have −3 dB here."""
    negative_g_compensation: bool = True
    """Negative-G compensation (section V-E, eqs. 53–54) on the tilt-coordination input."""
    negative_g_eta: float = Field(0.5, gt=0.0, lt=1.0)
    """Threshold η of eq. 54, dimensionless: the largest share of g that the low-passed aircraft
    acceleration may cancel before it is scaled down. The paper gives no value; 0.5 keeps at
    least half a g of seat-ward force in the tilt input. The ends are excluded: η = 0 makes
    eq. 54 a 0/0 for a horizontal acceleration, η = 1 lets the tilt input vanish."""
    tilt_method: Literal["quaternion", "euler"] = "quaternion"
    """Tilt coordination: 'quaternion' (eqs. 43–48) or 'euler' (eq. 42, for comparison)."""
    tilt_rate_limit_rad_s: float = Field(0.0, ge=0.0, le=20.0)
    """Largest rotation rate of the low-passed tilt Q_LP, rad/s; 0 switches the limit off (the
    paper has none)."""
    tilt_hold_below_mps2: float = Field(0.5, gt=0.0, le=5.0)
    """Below this magnitude of the low-passed specific force (m/s²) its direction is noise: the
    tilt holds its last orientation instead of following it."""
    max_excursion_m: float = Field(0.8, gt=0.0, le=3.0)
    """Radius of the ball around the neutral head position that the translational reference
    never leaves, m. The sigmoid limit of the acceleration is derived from it (docs/washout.md)."""
    k_rot: float = Field(1.0, gt=0.0, le=10.0)
    """Scaling of the Euler rates in the rotational channel (section V-D), dimensionless."""
    rate_limit_rad_s: float = Field(6.283185307179586, gt=0.0, le=50.0)
    """Sigmoid limit of the scaled Euler-rate vector in the rotational channel, rad/s (ours:
    one turn per second, so a 180°/s roll loses 8 %)."""
