"""The roll fold: the cell rolls with the aircraft up to upside down, then back (docs/washout.md).

The cell rolls on the robot's wrist, which cannot turn a full turn: a cell that followed an
aileron roll through 360° would wind A4 and A6 to their stops and stay there, tilted. But the
specific force of a coordinated roll depends on the bank φ through cos φ only, which is even and
2π-periodic, so a cell rolling by fold(φ) = φ up to π and 2π − φ beyond feels the same seat-ward
force at every moment and never winds up. The rotational channel's roll rate is multiplied by

    d fold / dφ = 1 within a quarter turn of upright, −1 within a quarter turn of the fold's
                  far side, linear in between (period 4π)

of the roll φ the channel has seen (unwrapped), so that the cell eases into inverted flight as
the aircraft does and rolls back, not over, when the aircraft rolls on. φ starts again at the
cell's bank once the roll has settled (|φ̇| < `SETTLED_RAD_S`) near upright (|bank| < `UPRIGHT`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from app.washout import quaternion as quat

SETTLED_RAD_S = math.radians(10.0)
"""Roll rate below which a roll has settled, rad/s."""
UPRIGHT = math.radians(60.0)
"""|bank| within which a settled cell unfolds, rad."""


def fold_slope(roll: float) -> float:
    """d fold / d roll at the unwrapped roll (rad): 1, then linear to −1 over [π/2, 3π/2], −1,
    then linear back to 1 over [5π/2, 7π/2]."""
    b = (roll + 0.5 * math.pi) % (4.0 * math.pi) - 0.5 * math.pi  # in [−π/2, 7π/2)
    if b <= 0.5 * math.pi:
        return 1.0
    if b <= 1.5 * math.pi:
        return (math.pi - b) / (0.5 * math.pi)
    if b <= 2.5 * math.pi:
        return -1.0
    return (b - 3.0 * math.pi) / (0.5 * math.pi)


class RollFold:
    """The roll the channel has seen and the cell's own bank, both unwrapped (rad)."""

    def __init__(self, q: Sequence[float] = quat.IDENTITY) -> None:
        self.bank = quat.bank(q)
        """The cell's bank, unwrapped, rad: beyond ±π it has wound past upside down."""
        self.roll = self.bank
        """The aircraft's roll as the channel has seen it, unwrapped, rad."""

    def rate(self, roll_step: float, dt: float) -> float:
        """The cell's roll step (rad) for the aircraft's roll step `roll_step` (rad) of one tick
        of `dt` s."""
        if abs(roll_step) < SETTLED_RAD_S * dt and abs(self.bank) < UPRIGHT:
            self.roll = self.bank
        slope = fold_slope(self.roll)
        self.roll += roll_step
        return slope * roll_step

    def moved(self, q_before: Sequence[float], q_after: Sequence[float]) -> None:
        """Carry the cell's unwrapped bank over one tick's motion."""
        d = quat.bank(q_after) - quat.bank(q_before)
        self.bank += (d + math.pi) % (2.0 * math.pi) - math.pi
