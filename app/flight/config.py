"""Flight parameters: the aircraft, its initial condition and the maneuver segments (scenario
`[aircraft]` table and `[[segments]]` array), or a synthetic cue (`[synthetic]`)."""

from typing import Annotated, Literal

from pydantic import Field

from app.config import Config


class InitialCondition(Config):
    altitude_ft: float = Field(10000.0, ge=1000.0, le=40000.0)
    """Trim altitude above sea level, ft."""
    airspeed_kt: float = Field(350.0, ge=150.0, le=550.0)
    """Trim calibrated airspeed, kt."""
    heading_deg: float = Field(0.0, ge=0.0, lt=360.0)
    """Initial true heading, deg."""


class AircraftConfig(Config):
    model: str = "t38"
    """Name of an aircraft configuration under aircraft/ (aircraft/<model>.toml)."""
    initial: InitialCondition = InitialCondition()


class Segment(Config):
    name: str = Field(min_length=1)
    """Maneuver phase name, shown in the terminal and the viewer."""
    kind: Literal["level", "bank", "load_factor", "inverted"]
    """What the maneuver autopilot holds (see app/flight/autopilot.py)."""
    duration_s: float = Field(gt=0.0, le=3600.0)
    """Segment length, s."""
    bank_deg: float = Field(0.0, ge=-360.0, le=360.0)
    """Target bank angle (kind 'bank'), deg."""
    roll_rate_deg_s: float = Field(90.0, gt=0.0, le=360.0)
    """Roll rate used to reach the target bank, deg/s."""
    load_factor: float = Field(1.0, ge=-3.0, le=7.0)
    """Target load factor (kind 'load_factor'), g."""


class SyntheticSignal(Config):
    channel: Literal["f_x", "f_y", "f_z", "p", "q", "r"]
    """Cue channel in A: specific force (m/s²) or body rate p, q, r (rad/s)."""
    shape: Literal["step", "ramp", "sine"]
    amplitude: float = Field(allow_inf_nan=False)
    """Step height, ramp end value or sine amplitude, in the channel's unit."""
    start_s: float = Field(0.0, ge=0.0)
    """When the signal starts, s."""
    duration_s: float = Field(1.0, gt=0.0)
    """Ramp length or sine length, s (a step lasts to the end)."""
    frequency_rad_s: float = Field(1.0, gt=0.0)
    """Sine frequency, rad/s."""


class SyntheticConfig(Config):
    signals: Annotated[list[SyntheticSignal], Field(min_length=1)]
