"""Positions near a start point from geodetic coordinates (JSBSim's and FGNetFDM's latitude,
longitude and altitude), in local NED, m.

Flat earth about the start: north = Δφ (R_M + h), east = Δλ (R_N + h) cos φ₀, down = h₀ − h, with
the WGS84 meridian and normal radii of curvature at the start, R_M = a (1 − e²) / w³ and
R_N = a / w, w = √(1 − e² sin² φ₀). Within the few kilometres of an aerobatic sequence the error
is below a metre: the flight-path trail of the viewer and the figures' plots need no more.
"""

from __future__ import annotations

import math

from app.flight.geometry import Vec

WGS84_A_M = 6378137.0
"""WGS84 semi-major axis, m (JSBSim's default planet)."""
WGS84_E2 = 6.69437999014e-3
"""WGS84 first eccentricity squared."""


class LocalNED:
    """NED offsets from the start point (`latitude_rad`, `longitude_rad`, `altitude_m`)."""

    def __init__(self, latitude_rad: float, longitude_rad: float, altitude_m: float) -> None:
        w = math.sqrt(1.0 - WGS84_E2 * math.sin(latitude_rad) ** 2)
        self.start = (latitude_rad, longitude_rad, altitude_m)
        self._meridian_m = WGS84_A_M * (1.0 - WGS84_E2) / w**3
        self._normal_m = WGS84_A_M / w
        self._cos_lat0 = math.cos(latitude_rad)

    def offset(self, latitude_rad: float, longitude_rad: float, altitude_m: float) -> Vec:
        """The point's position relative to the start, NED, m."""
        lat0, lon0, h0 = self.start
        dlon = (longitude_rad - lon0 + math.pi) % (2.0 * math.pi) - math.pi
        return (
            (latitude_rad - lat0) * (self._meridian_m + altitude_m),
            dlon * (self._normal_m + altitude_m) * self._cos_lat0,
            h0 - altitude_m,
        )
