"""The two planners compared by what the pilot perceives (the targets of docs/planner.md#mpc).

For one scenario flown with `planner.kind = "ls"` and with `"mpc"`, per perceived channel
(app/report/perception.py: f_x, f_y, f_z, ω_x, ω_y, ω_z) the ratio of the perceived RMS errors
`mpc / ls`; a channel where both errors are below its perception threshold has no ratio (there
is nothing to improve). Over scenarios, the mean of every ratio there is; per scenario, the
change of the total perceived error (the mean over channels of RMS error / threshold).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from app.report.perception import CHANNELS, THRESHOLDS, VestibularModel, total_error


def perceived_rms_errors(aircraft: np.ndarray, delivered: np.ndarray, dt: float) -> np.ndarray:
    """RMS error of the perceived delivered cue against the perceived aircraft cue, per channel
    (6,), in the channels' units; both (n, 6) signals sampled at `dt` (s)."""
    p_a, p_d = VestibularModel(dt).perceive_pair(aircraft, delivered)
    return np.sqrt(np.mean((p_d - p_a) ** 2, axis=0))


@dataclass(frozen=True)
class Comparison:
    """One scenario: perceived RMS errors per channel of each planner, and what follows."""

    scenario: str
    ls: np.ndarray
    """(6,) perceived RMS errors with the washout and per-tick planner."""
    mpc: np.ndarray
    """(6,) with the MPC."""

    @property
    def ratios(self) -> list[float | None]:
        """mpc / ls per channel; None where both are below the channel's threshold."""
        return [
            None if ls < t and mpc < t else float(mpc / max(ls, 1e-12))
            for ls, mpc, t in zip(self.ls, self.mpc, THRESHOLDS, strict=True)
        ]

    @property
    def total_error(self) -> tuple[float, float]:
        """(ls, mpc): mean over channels of RMS error / threshold, dimensionless."""
        return total_error(self.ls), total_error(self.mpc)

    @property
    def total_error_change(self) -> float:
        """mpc's total error relative to ls's, − 1 (−0.3: 30 % less perceived error)."""
        ls, mpc = self.total_error
        return mpc / ls - 1.0


def mean_ratio(comparisons: Iterable[Comparison]) -> float:
    """The mean of every scenario's and channel's ratio that exists (NaN if none)."""
    ratios = [r for c in comparisons for r in c.ratios if r is not None]
    return float(np.mean(ratios)) if ratios else float("nan")


__all__ = ["CHANNELS", "Comparison", "mean_ratio", "perceived_rms_errors"]
