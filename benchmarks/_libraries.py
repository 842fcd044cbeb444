"""The compiled libraries' own time inside the cores: a clock around each of their entry points.

`library_clock(flight_model)` patches, for the duration of a `with` block, the calls the four
cores make into compiled code, so that each adds its wall time to its library's total:

- JSBSim: `FGFDMExec.run` (the flight model's step), through a proxy of the flight core's
  `FGFDMExec` (the Cython type cannot be patched);
- MuJoCo: `mj_step1`, `mj_step2`, `mj_forward`;
- Pinocchio: the dynamics and kinematics the planner and the plant call (`rnea`, `crba`,
  `nonLinearEffects`, `computeJointJacobians`, `forwardKinematics`, `updateFramePlacement`,
  `getFrameJacobian`, `log3`);
- PIQP: `DenseSolver.setup`, `update`, `solve`.

What remains of a tick is the project's own Python. Each clocked call costs two `perf_counter`
reads more (≈ 0.1 µs), which lands on the library's side; time the tick without the clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import piqp

LIBRARIES = ("JSBSim", "MuJoCo", "Pinocchio", "PIQP")
_PATCHED = (
    ("MuJoCo", mujoco, ("mj_step1", "mj_step2", "mj_forward")),
    ("Pinocchio", pin, ("rnea", "crba", "nonLinearEffects", "computeJointJacobians",
                        "forwardKinematics", "updateFramePlacement", "getFrameJacobian", "log3")),
    ("PIQP", piqp.DenseSolver, ("setup", "update", "solve")),
)  # fmt: skip


class _Clocked:
    """Forwards everything to an `FGFDMExec`; its `run` is clocked."""

    def __init__(self, fdm: Any, run: Callable[[], Any]) -> None:
        object.__setattr__(self, "_fdm", fdm)
        object.__setattr__(self, "run", run)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._fdm, name)

    def __getitem__(self, key: str) -> float:
        return self._fdm[key]

    def __setitem__(self, key: str, value: float) -> None:
        self._fdm[key] = value


@contextmanager
def library_clock(flight_model: Any) -> Iterator[np.ndarray]:
    """Seconds spent in each of `LIBRARIES` (in that order) while the block runs; the flight
    core's `FlightModel` is `flight_model`."""
    spent = np.zeros(len(LIBRARIES))
    now = time.perf_counter

    def clocked(i: int, fn: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            t0 = now()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[i] += now() - t0

        return call

    saved = [(owner, name, getattr(owner, name)) for _, owner, names in _PATCHED for name in names]
    fdm = flight_model.fdm
    for library, owner, names in _PATCHED:
        for name in names:
            setattr(owner, name, clocked(LIBRARIES.index(library), getattr(owner, name)))
    flight_model.fdm = _Clocked(fdm, clocked(LIBRARIES.index("JSBSim"), fdm.run))
    try:
        yield spent
    finally:
        flight_model.fdm = fdm
        for owner, name, fn in saved:
            setattr(owner, name, fn)
