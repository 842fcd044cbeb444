"""A signal known at irregular sample times, read at the run's ticks without steps.

Samples (tᵢ, xᵢ) come in time order; `at(t)`, for t that never decreases, is the straight line
between the samples around t. The output is continuous by construction:

- t between two samples: linear interpolation;
- t past the newest sample (the next one is late, an underrun): the newest value is held, and
  the hold becomes a sample at t, so the line to the next sample starts where the output is and
  no later sample can change what was already given;
- a sample not later than that hold (it came too late for its own time) is refused;
- t before the first sample: the first sample's value.

So between two reads the output moves by at most the steepest slope of the line times their
interval: with the playout delay D of app/flight/live.py, a sample arrives at least about D
ahead of its reading, and a hold is left along a ramp of about D.
"""

from __future__ import annotations

import collections

import numpy as np


class Resampler:
    """Piecewise-linear, continuous reading of a pushed signal (see the module docstring)."""

    def __init__(self) -> None:
        self._samples: collections.deque[tuple[float, np.ndarray]] = collections.deque()
        self.held = False
        """The last `at` was past the newest sample."""

    @property
    def newest_s(self) -> float | None:
        """Time of the newest sample (or hold), s."""
        return self._samples[-1][0] if self._samples else None

    def push(self, t_s: float, x: np.ndarray) -> bool:
        """Add the sample x at t_s; False (and nothing changes) unless t_s is after the newest."""
        if self._samples and t_s <= self._samples[-1][0]:
            return False
        self._samples.append((t_s, np.array(x, dtype=float)))
        return True

    def at(self, t_s: float) -> np.ndarray | None:
        """The signal at t_s (not before the previous call's), None before any sample."""
        samples = self._samples
        if not samples:
            return None
        while len(samples) >= 2 and samples[1][0] <= t_s:
            samples.popleft()
        t0, x0 = samples[0]
        self.held = len(samples) == 1 and t_s > t0
        if self.held:
            samples[0] = (t_s, x0)
        if len(samples) == 1 or t_s <= t0:
            return x0.copy()
        t1, x1 = samples[1]
        return x0 + (t_s - t0) / (t1 - t0) * (x1 - x0)
