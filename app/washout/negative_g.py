"""Compensation of negative G-forces (paper section V-E, eqs. 53–54), generalised to any attitude.

In a push-over the aircraft's acceleration pulls the pilot out of the seat; shown by tilt
coordination, the felt force would turn the cell over although the aircraft does not roll (the
paper's Fig. 7). Eq. 54 scales that acceleration down so that it removes at most the share η of
g from the seat-ward force.

The paper measures the share against the aircraft's gravity, k = −a · T g / g² (eq. 53), which
is the share along the pilot's seat axis only while the cell shows the aircraft's attitude. On
aerobatic figures the two part: over the top of a loop the aircraft is inverted but presses its
pilot into the seat, and the cell, showing that force, stays upright; eq. 53 would read the
loop's pull (along gravity, k ≈ 3) as a push and turn the cell upside down. What matters is the
cell: its own gravity is −g0 u, u the vertical it makes felt (W's up in H), so the acceleration it
has to show on top of it is a = f_A − g0 u and

    k = −a_z / g0 = u_z − f_z / g0          (eq. 53 generalised: the share of g by which the
                                             force falls short of the cell's gravity along the
                                             seat axis)
    f_tilt = f_A                 if k < η    (eq. 39 with the cell's gravity)
    f_tilt = a η / k + g0 u      else        (eq. 54)

For the upright cell (u = e_z) this is the paper's k = 1 − f_z/g0 of an upright aircraft in level
flight. A cell turned over with the aircraft (u = −e_z, the overhead flight of Fig. 8) shows its
−1 g as it is (k = 0), and so does a split S pulling out of inverted flight (k < 0); a cell that
stayed upright while the aircraft went inverted over a loop keeps upright when the aircraft then
pushes (the down line of a Cuban eight), as in the dive.
"""

from __future__ import annotations

from collections.abc import Sequence

from app.constants import G0


def cancelled_share(f_A: Sequence[float], u: Sequence[float]) -> float:
    """k: the share of g by which the specific force f_A (m/s², in A) falls short of the cell's
    gravity along the seat axis; u is the unit vertical the cell makes felt, in H."""
    return u[2] - f_A[2] / G0


def compensate_negative_g(
    f_A: Sequence[float], u: Sequence[float], eta: float
) -> tuple[tuple[float, float, float], bool]:
    """(f_tilt, compensated) of eq. 54 for the specific force f_A (m/s², in A) and the cell's
    felt vertical u (unit, in H)."""
    k = cancelled_share(f_A, u)
    if k < eta:
        return (f_A[0], f_A[1], f_A[2]), False
    s = eta / k
    return (s * f_A[0], s * f_A[1], s * (f_A[2] - G0) + G0), True


class NegativeGCompensation:
    """Eq. 54 with the decision for a push taken once, as the force turns out of the seat.

    While f_z ≥ 0 the share is that of the cell's present vertical u. When f_z turns negative
    the washout decides whether the cell follows the force over or shows the paper's trade: it
    follows if the vertical it is turning toward (`u_ahead`, the aircraft's rotation carried on
    for 1/ω_HP: a roll into inverted flight) leaves less than η to cancel; the decision holds
    until f_z is positive again (a cell halfway through the roll does not fall back upright when
    the roll stops).
    """

    def __init__(self, eta: float) -> None:
        self.eta = eta
        self.following: bool | None = None
        """While f_z < 0: whether the cell follows the force (no compensation); None above."""

    def reset(self) -> None:
        self.following = None

    def step(
        self, f_A: Sequence[float], u: Sequence[float], u_ahead: Sequence[float]
    ) -> tuple[tuple[float, float, float], bool]:
        """(f_tilt, compensated) for the specific force f_A (m/s², in A), the cell's vertical u
        and the vertical u_ahead it turns toward (unit, in H)."""
        if f_A[2] >= 0.0:
            self.following = None
        elif self.following is None:
            self.following = cancelled_share(f_A, u_ahead) < self.eta
        if self.following:
            return (f_A[0], f_A[1], f_A[2]), False
        return compensate_negative_g(f_A, u, self.eta)
