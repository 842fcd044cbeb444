"""The project's own RSI controller emulator, per cycle: the model behind `rms rsi-emulator`.

Written from the protocol (docs/rsi.md), not from a controller's code. Each cycle of period T
(4 ms, `#IPO_FAST`):

1. `rob()`: the cycle's datagram fields: `IPOC` (ms, stepping by T), the actual axes (E1 mm,
   A1–A6 deg) and `Delay`, the late answers counted since RSI start;
2. `answer(sen)`: the answer that came in time for this cycle (None: none, or a late one, or one
   with another `IPOC`). A good answer sets the correction, absolute from the pose at RSI start
   (`RSI_ON(#ABSOLUTE)`); without one the last correction holds (`HOLDON="1"`), the late count
   and the run of consecutive late cycles go up, and past `timeout_cycles` consecutive late
   cycles RSI breaks off (`status = "broken_off"`). A stop flag ends RSI (`"stopped"`);
3. the axes respond to the commanded pose (start + correction) as first-order lags of time
   constant τ: x ← x + (x_cmd − x)·(1 − e^(−T/τ)).

`restart()` is RSI switched off and on again (a fault a site sees after an operator's stop):
the pose at RSI start becomes where the axes stand, the correction zero, the IPOC jumps.
"""

from __future__ import annotations

import math

import numpy as np

from app.plant.rsi.protocol import Sen


class EmulatedController:
    """One RSI session of the emulated controller.

    Args:
        axes: Where the axes stand at RSI start (7,), E1 mm then A1–A6 deg.
        dt: Interpolation cycle T, s.
        tau_s: The axes' first-order time constant τ, s.
        timeout_cycles: Consecutive late cycles after which RSI breaks off (`Timeout`).
        ipoc: The first cycle's stamp, ms.
    """

    def __init__(self, axes: np.ndarray, dt: float = 0.004, tau_s: float = 0.012,
                 timeout_cycles: int = 100, ipoc: int = 1_000_000) -> None:  # fmt: skip
        self.dt = dt
        self.timeout_cycles = timeout_cycles
        self._gain = 1.0 - math.exp(-dt / tau_s)
        self._step_ms = round(dt * 1000)
        self.axes = np.asarray(axes, dtype=float).copy()
        self.start = self.axes.copy()
        self.correction = np.zeros_like(self.axes)
        self.ipoc = ipoc
        self.delay = 0
        """Late (or missing) answers since RSI start, as `<Delay D>` reports them."""
        self.consecutive_late = 0
        self.late_total = 0
        self.status = "running"
        self.cycles = 0

    @property
    def commanded(self) -> np.ndarray:
        """The pose the correction commands (7,), E1 mm then A1–A6 deg."""
        return self.start + self.correction

    def answer(self, sen: Sen | None) -> None:
        """This cycle's answer (None: no answer in time); then the axes move one cycle."""
        if sen is None or sen.ipoc != self.ipoc:
            self.delay += 1
            self.late_total += 1
            self.consecutive_late += 1
            if self.consecutive_late > self.timeout_cycles:
                self.status = "broken_off"
        else:
            self.consecutive_late = 0
            self.correction = sen.correction.copy()
            if sen.stop:
                self.status = "stopped"
        self.axes += (self.commanded - self.axes) * self._gain
        self.ipoc += self._step_ms
        self.cycles += 1

    def restart(self) -> None:
        """RSI off and on: start where the axes stand, correction zero, IPOC moved on by 1 s."""
        self.start = self.axes.copy()
        self.correction[:] = 0.0
        self.delay = self.consecutive_late = 0
        self.ipoc += 1000
