"""The RSI emulator as a process for the tests (`EmulatorProcess`, app/plant/rsi/emulator_process),
started at once (`Emulator`) or once the bridge has bound its port (`EmulatorOnceBound`)."""

from __future__ import annotations

import functools

from app.plant.rsi.emulator_process import EmulatorProcess
from app.scenario import REPO

Emulator = EmulatorProcess
EmulatorOnceBound = functools.partial(EmulatorProcess, once_bound=True)

__all__ = ["REPO", "Emulator", "EmulatorOnceBound"]
