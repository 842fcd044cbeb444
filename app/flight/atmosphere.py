"""True airspeed from calibrated airspeed in the standard atmosphere (ISA, ICAO 1993, to 47 km).

A sender that reports calibrated airspeed V_c (FGNetFDM's `vcas`) gives the impact pressure q_c
(what the pitot tube measured) through the sea-level relations; with the static pressure p and
temperature T of the altitude, q_c/p gives the Mach number and V_t = M·a(T):

- q_c/p₀ = (1 + 0.2 (V_c/a₀)²)^3.5 − 1 for V_c ≤ a₀, else Rayleigh's pitot formula
  q_c/p₀ = 166.92 (V_c/a₀)⁷ / (7 (V_c/a₀)² − 1)^2.5 − 1 (a normal shock ahead of the tube);
- M from q_c/p by the same two relations, the supersonic one by its fixed point
  M = 0.88128 √((q_c/p + 1)(1 − 1/(7M²))^2.5).

The atmosphere: temperature linear in geopotential altitude H = r h / (r + h) in each layer
(lapse rates −6.5, 0, +1, +2.8 K/km from 0, 11, 20, 32 km), hydrostatic pressure. In still air
the result is JSBSim's own true airspeed (tests/test_flight_atmosphere.py checks it).
"""

from __future__ import annotations

import math

from app.constants import G0

GAMMA = 1.4
R_AIR = 287.05287
"""Specific gas constant of dry air, J/(kg·K)."""
EARTH_RADIUS_M = 6356766.0
"""For geopotential altitude (ICAO)."""
T0, P0 = 288.15, 101325.0
A0 = math.sqrt(GAMMA * R_AIR * T0)
"""Speed of sound at sea level, m/s (340.29)."""
_LAYERS = ((0.0, -0.0065), (11000.0, 0.0), (20000.0, 0.001), (32000.0, 0.0028))
"""(base geopotential altitude, m; lapse rate, K/m); the last holds to 47 km."""
_RAYLEIGH = 7.2**3.5 / 6.0
"""Rayleigh's pitot formula for γ = 1.4: (q_c/p + 1) = 166.92 M⁷ / (7M² − 1)^2.5."""
_FIXED_POINT = math.sqrt(7.0**2.5 / _RAYLEIGH)
"""0.88128: its inverse written as M = c √((q_c/p + 1)(1 − 1/(7M²))^2.5)."""
_MACH_ONE_RATIO = 1.2**3.5
"""(q_c/p + 1) at Mach 1."""


def _layer_bases() -> list[tuple[float, float, float, float]]:
    """(H_b, lapse, T_b, p_b) of each layer, the bases computed up from sea level."""
    bases = []
    t, p = T0, P0
    for i, (h_b, lapse) in enumerate(_LAYERS):
        bases.append((h_b, lapse, t, p))
        if i + 1 < len(_LAYERS):
            t, p = _within(_LAYERS[i + 1][0], h_b, lapse, t, p)
    return bases


def _within(h: float, h_b: float, lapse: float, t_b: float, p_b: float) -> tuple[float, float]:
    t = t_b + lapse * (h - h_b)
    if lapse == 0.0:
        return t, p_b * math.exp(-G0 * (h - h_b) / (R_AIR * t_b))
    return t, p_b * (t / t_b) ** (-G0 / (R_AIR * lapse))


_BASES = _layer_bases()


def temperature_pressure(altitude_m: float) -> tuple[float, float]:
    """ISA temperature (K) and static pressure (Pa) at a geometric altitude above sea level."""
    h = EARTH_RADIUS_M * altitude_m / (EARTH_RADIUS_M + altitude_m)
    base = _BASES[0]
    for layer in _BASES[1:]:
        if h >= layer[0]:
            base = layer
    return _within(h, *base)


def _pitot_ratio(mach: float) -> float:
    """(q_c/p + 1) of a pitot tube at `mach`."""
    if mach <= 1.0:
        return (1.0 + 0.5 * (GAMMA - 1.0) * mach * mach) ** (GAMMA / (GAMMA - 1.0))
    return _RAYLEIGH * mach**7 / (7.0 * mach * mach - 1.0) ** 2.5


def _mach(ratio: float) -> float:
    """Mach number of a pitot ratio (q_c/p + 1), the inverse of `_pitot_ratio`."""
    if ratio <= _MACH_ONE_RATIO:
        return math.sqrt(5.0 * (ratio ** (1.0 / 3.5) - 1.0))
    mach = 1.0
    for _ in range(50):
        mach = _FIXED_POINT * math.sqrt(ratio * (1.0 - 1.0 / (7.0 * mach * mach)) ** 2.5)
    return mach


def true_airspeed(calibrated_mps: float, altitude_m: float) -> float:
    """True airspeed (m/s) of a calibrated airspeed (m/s, ≥ 0) at an altitude (m) in the ISA."""
    t, p = temperature_pressure(altitude_m)
    q_c = P0 * (_pitot_ratio(calibrated_mps / A0) - 1.0)
    return _mach(q_c / p + 1.0) * math.sqrt(GAMMA * R_AIR * t)
