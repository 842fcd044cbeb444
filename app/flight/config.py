"""Flight parameters: the aircraft, its initial condition and the maneuver segments (scenario
`[aircraft]` table and `[[segments]]` array), a synthetic cue (`[synthetic]`), and the aircraft
file `aircraft/<model>.toml` (JSBSim model name, limits and autopilot gains), and the live
input of an external flight simulator (`[fgnetfdm]`, app/flight/live.py).

A segment is one target the maneuver autopilot (app/flight/autopilot.py) holds, for
`duration_s` or until its `until` condition is met (then `duration_s` is the longest it may
last). Kinds:

- `level`: wings level (rolls there at `roll_rate_deg_s`), altitude hold.
- `bank`: roll to `bank_deg` at `roll_rate_deg_s`, hold it, altitude hold (a level turn).
- `inverted`: roll to ±180° (direction: sign of `bank_deg`, right if 0) and hold inverted flight
  with the altitude hold (load factor near −1 g).
- `roll`: roll through `roll_deg` (360 = one full aileron roll) at `roll_rate_deg_s`, then hold
  wings level; altitude hold throughout.
- `load_factor`: pull or push to `load_factor` g (negative: push) with the bank held at
  `bank_deg`; no altitude hold.
- `pitch`: fly to and hold the pitch attitude `pitch_deg` (wings level, for climbs and dives).
"""

import ipaddress
import tomllib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator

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
    """Maneuver phase name, shown in the terminal and the viewer (the cue's `phase`)."""
    kind: Literal["level", "bank", "inverted", "roll", "load_factor", "pitch"]
    """What the maneuver autopilot holds (see the module docstring)."""
    duration_s: float = Field(gt=0.0, le=3600.0)
    """Segment length, s; with an `until` condition, the longest it may last."""
    until: Literal["duration", "bank_reached", "pitch_above", "pitch_below"] = "duration"
    """End condition: the time is up, |bank - bank_deg| < 2°, pitch > or < `pitch_deg`."""
    bank_deg: float = Field(0.0, ge=-180.0, le=180.0)
    """Target bank angle (kinds 'bank', 'load_factor'; its sign picks the roll direction of
    'inverted'), deg, positive right wing down."""
    roll_deg: float = Field(360.0, ge=-1080.0, le=1080.0)
    """Angle to roll through (kind 'roll'), deg, positive to the right."""
    roll_rate_deg_s: float = Field(90.0, gt=0.0, le=360.0)
    """Roll rate used to reach the target bank, deg/s."""
    load_factor: float = Field(1.0, ge=-3.0, le=7.0)
    """Target load factor n_z (kind 'load_factor'), g; negative pushes."""
    pitch_deg: float = Field(0.0, ge=-89.0, le=89.0)
    """Target pitch (kind 'pitch') or threshold of `until = 'pitch_above'/'pitch_below'`, deg."""

    @field_validator("until")
    @classmethod
    def _condition_fits_kind(cls, until: str, info: ValidationInfo) -> str:
        kind = info.data.get("kind")
        if until == "bank_reached" and kind not in ("bank", "inverted", "level"):
            raise ValueError(f"needs kind 'bank', 'inverted' or 'level', not {kind!r}")
        return until


class SyntheticSignal(Config):
    channel: Literal["f_x", "f_y", "f_z", "p", "q", "r"]
    """Cue channel: specific force in A (m/s², FLU: f_y > 0 pushes the pilot to the left) or the
    aircraft body rate p (roll right), q (pitch up), r (yaw right), rad/s; ω_A = (p, -q, -r)."""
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
    """Signals added on top of steady level 1 g flight (f_A = (0, 0, g), no rotation); signals
    of the same channel add up."""
    altitude_m: float = Field(3048.0, ge=0.0, le=20000.0)
    """Constant altitude reported in the cue, m."""
    airspeed_mps: float = Field(180.0, ge=0.0, le=1000.0)
    """Constant airspeed reported in the cue, m/s."""


class AutopilotGains(Config):
    """Gains of the maneuver autopilot (app/flight/autopilot.py), SI units, stick units norm."""

    load_factor_kp: float = Field(ge=0.0)
    """Elevator per g of load-factor error, 1/g."""
    load_factor_ki: float = Field(ge=0.0)
    """Elevator per g·s of integrated load-factor error, 1/(g·s)."""
    pitch_rate_kd: float = Field(ge=0.0)
    """Pitch damping: elevator per rad/s of pitch rate, s/rad."""
    load_factor_rate_g_s: float = Field(gt=0.0)
    """Onset-rate limit of the load-factor command, g/s."""
    bank_kp: float = Field(gt=0.0)
    """Roll rate commanded per rad of bank error, 1/s."""
    roll_rate_kp: float = Field(ge=0.0)
    """Aileron per rad/s of roll-rate error, s/rad."""
    roll_rate_ki: float = Field(ge=0.0)
    """Aileron per rad of integrated roll-rate error, 1/rad."""
    sideslip_k: float = Field(ge=0.0)
    """Rudder per rad of sideslip, 1/rad."""
    altitude_kp: float = Field(ge=0.0)
    """Vertical acceleration commanded per m of altitude error, 1/s²."""
    altitude_kd: float = Field(ge=0.0)
    """Vertical acceleration commanded per m/s of climb rate, 1/s."""
    vertical_accel_max_mps2: float = Field(gt=0.0)
    """Bound of the altitude hold's vertical acceleration command, m/s²."""
    pitch_kp: float = Field(ge=0.0)
    """Pitch rate commanded per rad of pitch error (kind 'pitch'), 1/s."""
    airspeed_kp: float = Field(ge=0.0)
    """Throttle per m/s of airspeed error (added to the trim throttle), s/m."""


class AircraftFile(Config):
    """An aircraft configuration, `aircraft/<model>.toml`."""

    description: str = ""
    jsbsim_model: str = Field(min_length=1)
    """Model name under the JSBSim root shipped in the jsbsim wheel (aircraft/<name>/<name>.xml)."""
    load_factor_min: float = Field(lt=0.0)
    """Most negative load factor the autopilot commands, g."""
    load_factor_max: float = Field(gt=1.0)
    """Largest load factor the autopilot commands, g."""
    roll_rate_max_deg_s: float = Field(gt=0.0)
    """Largest roll rate the autopilot commands, deg/s."""
    autopilot: AutopilotGains


def load_aircraft(model: str, directory: Path) -> AircraftFile:
    """Read and validate `directory/<model>.toml`."""

    path = directory / f"{model}.toml"
    return AircraftFile.model_validate(tomllib.loads(path.read_text(encoding="utf-8")))


class FGNetFDMConfig(Config):
    """Live cues from an external flight simulator speaking FlightGear's native FDM protocol
    (FGNetFDM version 24) over UDP: `[fgnetfdm]`, for cue_source 'fgnetfdm' (docs/flight.md)."""

    listen: str = "127.0.0.1:5550"
    """UDP address the packets arrive on, HOST:PORT with HOST an IP address of this machine
    (loopback by default; `[::1]:5550` for IPv6, `0.0.0.0:5550` for every interface)."""
    timeout_s: float = Field(0.5, ge=0.05, le=10.0)
    """No valid packet for this long ends the cue stream: the planner brakes the robot to rest
    and the run ends with exit status 1, s."""
    wait_s: float = Field(30.0, gt=0.0, le=3600.0)
    """How long the run waits for the first packet after its start, s (then exit status 1)."""
    delay_s: float = Field(0.04, ge=0.005, le=0.5)
    """Playout delay: the cue of run time t is the sender's state interpolated at t − delay_s.
    It must cover two sender periods plus their arrival jitter (the angular acceleration needs
    the packet after next): 40 ms suits 60 Hz; a 30 Hz sender needs about 75 ms, s."""

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) of `listen`."""
        return udp_address(self.listen)

    @field_validator("listen")
    @classmethod
    def _host_and_port(cls, listen: str) -> str:
        udp_address(listen)
        return listen

    @field_validator("delay_s")
    @classmethod
    def _delay_within_timeout(cls, delay_s: float, info: ValidationInfo) -> float:
        timeout_s = info.data.get("timeout_s")
        if timeout_s is not None and delay_s >= timeout_s:
            raise ValueError(f"must be shorter than fgnetfdm.timeout_s = {timeout_s:g}")
        return delay_s


def udp_address(listen: str) -> tuple[str, int]:
    """(host, port) of a HOST:PORT text (`[v6]:PORT` for IPv6), or ValueError saying what is
    expected."""
    host, sep, port = listen.rpartition(":")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    expected = "expected HOST:PORT with an IP address and a port 1-65535, e.g. 127.0.0.1:5550"
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(expected) from None
    number = int(port) if port.isdigit() else 0
    if not sep or not 1 <= number <= 65535 or (address.version == 6) != listen.startswith("["):
        raise ValueError(expected)
    return str(address), number
