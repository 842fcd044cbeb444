"""Compensation of negative G-forces (paper section V-E, eqs. 53–54).

In a push-over the low-passed aircraft acceleration points along gravity and cancels it; shown
by tilt coordination, the felt force would turn the cell over although the aircraft does not
roll (the paper's Fig. 7). Eq. 54 scales that acceleration down so that it cancels at most the
share η of g. Our sign: a = f + g, gravity g_A in A points down, so the cancelling share is
k = a · g_A / |g|² (the paper writes −a · T g with its opposite gravity sign).
"""

from __future__ import annotations

from collections.abc import Sequence

from app.constants import G0


def cancelled_share(a_lp: Sequence[float], g_A: Sequence[float]) -> float:
    """k of eq. 53: the share of g that the acceleration a_lp (m/s², in A) cancels."""
    return (a_lp[0] * g_A[0] + a_lp[1] * g_A[1] + a_lp[2] * g_A[2]) / (G0 * G0)


def compensate_negative_g(
    a_lp: Sequence[float], g_A: Sequence[float], eta: float
) -> tuple[float, float, float]:
    """Eq. 54: a_lp if k < η, else a_lp · η / k (m/s², in A); g_A is gravity in A (m/s²)."""
    k = cancelled_share(a_lp, g_A)
    if k < eta:
        return (a_lp[0], a_lp[1], a_lp[2])
    s = eta / k
    return (a_lp[0] * s, a_lp[1] * s, a_lp[2] * s)
