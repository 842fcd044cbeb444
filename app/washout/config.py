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
    """Edge frequency ω_HP (paper: 1.5), rad/s: −3 dB of the translational high-pass, and the
    crossover of the rotational channel, where the aircraft's rotation hands over to the tilt
    (high-passed rotation, low-passed tilt: docs/washout.md)."""
    negative_g_compensation: bool = True
    """Negative-G compensation (section V-E, eqs. 53–54) on the tilt-coordination input."""
    negative_g_eta: float = Field(0.5, gt=0.0, lt=1.0)
    """Threshold η of eq. 54, dimensionless: the largest share of g by which the specific force
    may fall short of the cell's gravity along the seat axis before it is scaled (negative_g.py).
    The paper gives no value; 0.5 keeps at least half a g of seat-ward force in the tilt input.
    The ends are excluded: η = 0 makes eq. 54 a 0/0, η = 1 lets the tilt input vanish."""
    tilt_method: Literal["quaternion", "euler"] = "quaternion"
    """Tilt coordination: 'quaternion' (eqs. 43–48) or 'euler' (eq. 42, for comparison)."""
    tilt_rate_limit_rad_s: float = Field(6.283185307179586, gt=0.0, le=20.0)
    """Largest rate at which the cell is drawn back to the tilt target, rad/s (ours: one turn
    per second); below it the draw-back is ω_HP · 2 tan(θ/2) at the angle θ to the target."""
    max_false_tilt_deg: float = Field(60.0, gt=0.0, le=180.0)
    """Largest angle, deg, by which the aircraft's rotation may turn the cell's felt vertical
    away from the tilt target's (the specific-force direction): beyond it the rotational
    channel passes only the rates that turn the cell back (docs/washout.md). 180 switches the
    bound off."""
    tilt_hold_below_mps2: float = Field(0.5, gt=0.0, le=5.0)
    """Below this magnitude of the tilt input (m/s²) its direction is noise: the tilt target
    holds its last orientation instead of following it."""
    max_excursion_m: float = Field(0.8, gt=0.0, le=3.0)
    """Radius of the ball around the neutral head position that the translational reference
    never leaves, m. The sigmoid limit of the acceleration is derived from it (docs/washout.md)."""
    k_rot: float = Field(1.0, gt=0.0, le=10.0)
    """Scaling K_rot of the aircraft's body rates in the rotational channel (section V-D),
    dimensionless."""
    rate_limit_rad_s: float = Field(6.283185307179586, gt=0.0, le=50.0)
    """Sigmoid limit of the scaled body-rate vector in the rotational channel, rad/s (ours:
    one turn per second, so a 180°/s roll loses 8 %)."""
