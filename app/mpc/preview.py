"""The aircraft cue the MPC expects over its horizon (`planner.mpc.preview`).

- `OraclePreview`: a scripted flight is deterministic (JSBSim and the autopilot from the same
  scenario give the same cue, tick by tick, bit for bit: tests/test_mpc_preview.py), so the MPC
  flies its own copy of the scenario's cue source once, ahead of the run, and knows every future
  cue exactly.
- `ConstantPreview`: live input has no future; the newest cue is held over the horizon.

Both give the cue as the six channels the perception model compares, `(f_A, ω_A)` (m/s², rad/s,
A axes; app/report/perception.py), of tick k = 1 … steps; ticks beyond the run hold its last.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from app.flight.core import CueSource


def cue_channels(f_A: object, omega_A: object) -> np.ndarray:
    """The six channels `(f_A, ω_A)` of one cue, (6,)."""
    return np.concatenate([np.asarray(f_A, float), np.asarray(omega_A, float)])


class Preview(Protocol):
    def observe(self, tick: int, cue: np.ndarray) -> None:
        """The cue of `tick` as flown, (6,)."""

    def at(self, ticks: np.ndarray) -> np.ndarray:
        """The expected cue at `ticks` (any shape), (…, 6)."""
        ...


class OraclePreview:
    """Every tick's cue of a run, flown ahead by `source` (a fresh cue source of the scenario).

    `mismatches` counts observed cues that differ from the flown-ahead ones (zero when the flight
    is deterministic, as it is for every scripted scenario)."""

    def __init__(self, source: CueSource, steps: int) -> None:
        self.cues = np.zeros((steps + 1, 6))
        for k in range(1, steps + 1):
            out = source.step()
            self.cues[k] = cue_channels(out.f_A, out.omega_A)
        self.cues[0] = self.cues[min(1, steps)]
        self.steps = steps
        self.mismatches = 0

    def observe(self, tick: int, cue: np.ndarray) -> None:
        if 0 < tick <= self.steps and not np.array_equal(cue, self.cues[tick]):
            self.mismatches += 1

    def at(self, ticks: np.ndarray) -> np.ndarray:
        return self.cues[np.clip(ticks, 0, self.steps)]


class ConstantPreview:
    """The newest observed cue, held (`initial` before any: steady level flight)."""

    def __init__(self, initial: np.ndarray) -> None:
        self.latest = np.array(initial, dtype=float)

    def observe(self, tick: int, cue: np.ndarray) -> None:
        self.latest[:] = cue

    def at(self, ticks: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.latest, (*np.shape(ticks), 6))
