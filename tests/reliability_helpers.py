"""Shared by the reliability tests: a faulted run of the real pipeline and its recording checks."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app import messages as m
from app.bus.auth import RunKey
from app.bus.faults import Poisoner
from app.report.metrics import compute_metrics, run_metrics
from app.report.run_data import RunData, Series, load_run
from app.robot import Limits, load_robot
from app.runtime import RunMonitor, RunOptions, RunResult, free_port, run_scenario
from app.scenario import load

REPO = Path(__file__).resolve().parent.parent
ZERO_VIOLATIONS = {"position": 0, "velocity": 0, "acceleration": 0, "torque": 0}


@dataclass
class FaultedRun:
    result: RunResult
    data: RunData
    metrics: dict


def faulted_run(out: Path, scenario: str, overrides: tuple[str, ...] = (),
                layout: str = "inline", kill: dict[str, float] | None = None,
                monitor: RunMonitor | None = None, key: RunKey | None = None,
                realtime: bool = False) -> FaultedRun:  # fmt: skip
    """Run `scenarios/<scenario>.toml` with faults (headless lockstep unless `realtime`; `key`:
    the run key, None: a fresh one); the recording, metrics, result."""
    path = REPO / "scenarios" / f"{scenario}.toml"
    loaded = load(path, overrides)
    result = run_scenario(loaded, RunOptions(
        realtime=realtime, layout=layout, out_dir=out, overrides=overrides, scenario_path=path,
        kill=kill or {}, key=key,
    ), monitor)  # fmt: skip
    data = load_run(out)
    metrics = run_metrics(result, loaded.name, overrides, data)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return FaultedRun(result, data, metrics)


class OnceAt(RunMonitor):
    """Calls `action(state)` once, with the first plant state at or after `t_s` (simulated, s);
    that state is `done` afterwards."""

    def __init__(self, t_s: float, action: Callable[[m.PlantState], object]) -> None:
        self.t_s, self.action = t_s, action
        self.done: m.PlantState | None = None

    def seen(self, msg: m.Header) -> None:
        if self.done is None and isinstance(msg, m.PlantState) and msg.t_s >= self.t_s:
            self.done = msg
            self.action(msg)


def _from_tick(s: Series, tick: int) -> Series:
    keep = s.tick >= tick
    index = np.flatnonzero(keep)
    return Series(s.tick[keep], {k: v[keep] for k, v in s.fields.items()},
                  {k: [v[i] for i in index] for k, v in s.text.items()})  # fmt: skip


def violations_from(data: RunData, tick: int) -> dict:
    """`limit_violations` of the metrics over the ticks from `tick` on (the faulted part)."""
    part = RunData(data.cue, data.reference, _from_tick(data.command, tick),
                   _from_tick(data.state, tick), stats=data.stats)  # fmt: skip
    return compute_metrics(part, load_robot().limits, "part", 1.0)["limit_violations"]


def first_safe_stop_tick(data: RunData) -> int:
    status = np.array(data.command.text["status"])
    return int(data.command.tick[np.flatnonzero(status == "safe_stop")[0]])


def poisoner_and_overrides(run: str) -> tuple[Poisoner, tuple[str, ...]]:
    """A poisoner holding a fresh run key (an insider: pass `poisoner.key` to `faulted_run`)
    listening on a loopback port, and the overrides that connect run `run` to it."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    loaded = load(REPO / "scenarios" / "overhead.toml", (f"bus.run={run}",))
    poisoner = Poisoner(loaded.bus.model_copy(update={"listen": [endpoint]}), RunKey.generate())
    return poisoner, (f"bus.run={run}", f'bus.connect=["{endpoint}"]')


def braking_bound_s(qd: np.ndarray, limits: Limits, brake_share: float) -> float:
    """Time to brake speeds `qd` to rest at `brake_share`·q̈_max, joint by joint, s."""
    return float(np.max(np.abs(qd) / (brake_share * limits.qdd_max)))


def assert_braked_to_rest(data: RunData, limits: Limits, brake_share: float,
                          slack_s: float = 0.1) -> None:  # fmt: skip
    """The planner's safe_stop commands end at rest within the braking time, within limits."""
    status = np.array(data.command.text["status"])
    stop = np.flatnonzero(status == "safe_stop")
    assert len(stop), "no safe_stop command in the recording"
    first = stop[0]
    qd = data.command["qd"]
    assert np.all(qd[-1] == 0.0), f"last command not at rest: {qd[-1]}"
    before = qd[first - 1] if first else np.zeros(7)
    dt = data.sample_time_s
    braking_s = (len(qd) - first) * dt
    assert braking_s <= braking_bound_s(before, limits, brake_share) + slack_s, braking_s
    assert np.all(np.abs(qd[first:]) <= limits.qd_max)
    qdd = data.command["qdd"][first:]
    assert np.all(np.abs(qdd) <= limits.qdd_max * (1 + 1e-9))
    # braking never speeds a joint up
    speed = np.abs(qd[first - 1 :]) if first else np.abs(qd)
    assert np.all(np.diff(speed, axis=0) <= 1e-9)
