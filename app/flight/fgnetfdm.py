"""FlightGear's native FDM protocol, FGNetFDM version 24: the packet layout and its decoder.

One UDP datagram is one `FGNetFDM` struct of 408 bytes, every field in network byte order
(big-endian), doubles and floats IEEE 754. The layout is FlightGear's `src/Network/net_fdm.hxx`
(`FG_NET_FDM_VERSION = 24` up to the release/2020.3 branch), which JSBSim ships as
`src/input_output/net_fdm.hxx` and fills in `FGOutputFG::SocketDataFill`
(`src/input_output/FGOutputFG.cpp`; jsbsim 1.3.3 sends version 24). Version 25 (FlightGear's
`next` branch since October 2020) inserts 144 bytes of tank data after `fuel_quantity`: 552
bytes, refused here.

`decode` checks one datagram on its own: its length, its version, that every field the cue reads
is finite and physically plausible. It never raises: a datagram is either a `Packet` (SI units,
JSBSim's body axes FRD over local NED) or a `Refusal`. What needs the packet before it (sender,
rate, the attitude's change) is app/flight/live.py's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from app.constants import FT, G0, KT

VERSION = 24
VERSION_25 = 25
SIZE_25 = 552
"""Bytes of a version 25 packet."""
_ENGINES, _WHEELS, _TANKS = 4, 3, 4  # FGNetFDM::FG_MAX_ENGINES, FG_MAX_WHEELS, FG_MAX_TANKS
_F, _D, _U, _I = ">f4", ">f8", ">u4", ">i4"

LAYOUT = np.dtype(
    [
        ("version", _U),  # increment when data values change
        ("padding", _U),
        ("longitude", _D),  # geodetic, rad
        ("latitude", _D),  # geodetic, rad
        ("altitude", _D),  # above sea level, m
        ("agl", _F),  # above ground level, m
        ("phi", _F),  # roll, rad
        ("theta", _F),  # pitch, rad
        ("psi", _F),  # yaw or true heading, rad
        ("alpha", _F),  # angle of attack, rad
        ("beta", _F),  # side slip angle, rad
        ("phidot", _F),  # Euler angle rates, rad/s
        ("thetadot", _F),
        ("psidot", _F),
        ("vcas", _F),  # calibrated airspeed, kt (FlightGear velocities/airspeed-kt, JSBSim vc-kts)
        ("climb_rate", _F),  # ft/s
        ("v_north", _F),  # velocity in local NED, ft/s
        ("v_east", _F),
        ("v_down", _F),
        ("v_body_u", _F),  # ECEF velocity in body axes, ft/s
        ("v_body_v", _F),
        ("v_body_w", _F),
        ("A_X_pilot", _F),  # specific force at the pilot's station, body FRD, ft/s²
        ("A_Y_pilot", _F),
        ("A_Z_pilot", _F),
        ("stall_warning", _F),  # 0..1
        ("slip_deg", _F),  # slip ball deflection
        ("num_engines", _U),
        ("eng_state", _U, _ENGINES),  # off, cranking, running
        ("rpm", _F, _ENGINES),
        ("fuel_flow", _F, _ENGINES),  # gal/h
        ("fuel_px", _F, _ENGINES),  # psi
        ("egt", _F, _ENGINES),  # °F
        ("cht", _F, _ENGINES),  # °F
        ("mp_osi", _F, _ENGINES),  # manifold pressure
        ("tit", _F, _ENGINES),  # turbine inlet temperature
        ("oil_temp", _F, _ENGINES),  # °F
        ("oil_px", _F, _ENGINES),  # psi
        ("num_tanks", _U),
        ("fuel_quantity", _F, _TANKS),
        ("num_wheels", _U),
        ("wow", _U, _WHEELS),
        ("gear_pos", _F, _WHEELS),
        ("gear_steer", _F, _WHEELS),
        ("gear_compression", _F, _WHEELS),
        ("cur_time", _U),  # unix time, s (JSBSim: a constant unless <time type="simulation">)
        ("warp", _I),  # offset to unix time, s
        ("visibility", _F),  # m
        ("elevator", _F),  # control surface positions, normalised
        ("elevator_trim_tab", _F),
        ("left_flap", _F),
        ("right_flap", _F),
        ("left_aileron", _F),
        ("right_aileron", _F),
        ("rudder", _F),
        ("nose_wheel", _F),
        ("speedbrake", _F),
        ("spoilers", _F),
    ]
)
SIZE = LAYOUT.itemsize
"""Bytes of a version 24 packet (408)."""

ALTITUDE_RANGE_M = (-1000.0, 47000.0)
"""Plausible altitudes above sea level (the standard atmosphere of app/flight/atmosphere.py)."""
VCAS_MAX_KT = 2000.0
"""Plausible calibrated airspeeds are 0 … this, kt."""
A_PILOT_MAX = 30.0 * G0 / FT
"""Plausible specific force per axis at the pilot's station, ft/s² (30 g)."""
_ANGLE_SLACK = 1e-3
"""Float32 rounding of ±π, 2π, rad."""
_READ = ("latitude", "longitude", "altitude", "phi", "theta", "psi", "vcas",
         "A_X_pilot", "A_Y_pilot", "A_Z_pilot")  # fmt: skip


class Refusal(StrEnum):
    """Why a datagram is not a packet of the stream (the counters' names)."""

    LENGTH = "length"
    """Neither 408 nor 552 bytes (or 552 bytes not of version 25)."""
    VERSION = "version"
    """408 bytes, version not 24."""
    VERSION_25 = "version_25"
    """A version 25 packet (552 bytes)."""
    NON_FINITE = "non_finite"
    """NaN or ±inf in a field the cue reads."""
    IMPLAUSIBLE = "implausible"
    """A field out of its physical range, or an attitude change faster than any aircraft."""
    OTHER_SENDER = "other_sender"
    """From another address than the stream's first valid packet."""
    FLOOD = "flood"
    """Beyond 1 kHz from the stream's sender, sustained (after a burst of 16)."""
    BURST = "burst"
    """Less than half the stream's period after its previous packet: a sender catching up on a
    stall sends its late packets back to back; their arrival times are not their times."""


@dataclass(frozen=True)
class Packet:
    """The fields of one valid packet the cue reads, in SI (values as sent, float32 widened)."""

    latitude_rad: float
    longitude_rad: float
    altitude_m: float
    """Above sea level."""
    euler_rad: tuple[float, float, float]
    """Roll φ, pitch θ, heading ψ: the ZYX angles of body FRD in local NED."""
    vcas_mps: float
    """Calibrated airspeed."""
    a_pilot_frd_mps2: tuple[float, float, float]
    """Specific force at the pilot's station, body FRD (level flight: z ≈ −g)."""


def decode(datagram: bytes) -> Packet | Refusal:
    """The packet in `datagram`, or why it is refused. Never raises."""
    size = len(datagram)
    if size not in (SIZE, SIZE_25):
        return Refusal.LENGTH
    version = int.from_bytes(datagram[:4], "big")
    if size == SIZE_25:
        return Refusal.VERSION_25 if version == VERSION_25 else Refusal.LENGTH
    if version != VERSION:
        return Refusal.VERSION
    record = np.frombuffer(datagram, LAYOUT, count=1)[0]
    values = tuple(float(record[name]) for name in _READ)
    if not all(math.isfinite(v) for v in values):
        return Refusal.NON_FINITE
    lat, lon, alt, phi, theta, psi, vcas, ax, ay, az = values
    plausible = (
        abs(lat) <= 0.5 * math.pi + _ANGLE_SLACK
        and abs(lon) <= 2.0 * math.pi + _ANGLE_SLACK
        and ALTITUDE_RANGE_M[0] <= alt <= ALTITUDE_RANGE_M[1]
        and abs(phi) <= 2.0 * math.pi + _ANGLE_SLACK
        and abs(theta) <= 0.5 * math.pi + _ANGLE_SLACK
        and abs(psi) <= 2.0 * math.pi + _ANGLE_SLACK
        and 0.0 <= vcas <= VCAS_MAX_KT
        and max(abs(ax), abs(ay), abs(az)) <= A_PILOT_MAX
    )
    if not plausible:
        return Refusal.IMPLAUSIBLE
    return Packet(
        latitude_rad=lat,
        longitude_rad=lon,
        altitude_m=alt,
        euler_rad=(phi, theta, psi),
        vcas_mps=vcas * KT,
        a_pilot_frd_mps2=(ax * FT, ay * FT, az * FT),
    )
