"""`python -m app.sweep.run`: one trial's runs, in the process `app.sweep.trial.run_trial` started.

Reads a `TrialSpec` (JSON) on standard input; for each scenario applies the trial's overrides,
runs it headless in lockstep through the project's run path (`run_headless`), and writes the
run's `run.mcap` and `metrics.json`; then writes `trial.json` (a list of `RunOutcome`) into the
trial's run directory. A scenario that the overrides make invalid, that refuses to start or whose
run raises is an outcome with an error (the traceback in `trial.log`), not a crash: the other
scenarios of the trial still run.
"""

from __future__ import annotations

import copy
import json
import sys
import traceback
from dataclasses import asdict
from pathlib import Path

from app import interrupt
from app.errors import EXIT_FAILED, ScenarioError, StartupError
from app.report.metrics import run_metrics
from app.runtime import RunOptions, run_scenario
from app.scenario import Scenario, apply_override, validate
from app.sweep.trial import RESULT_FILE, RunOutcome


def run_headless(
    scenario: Scenario, overrides: tuple[str, ...], out: Path
) -> tuple[dict, list[str]]:
    """Run `scenario` headless in lockstep into `out` (`run.mcap`, `metrics.json`), as
    `rms run --headless --out` does; its metrics and the failures of its services. Raises
    StartupError if it refuses to start."""
    result = run_scenario(scenario, RunOptions(out_dir=out, overrides=overrides))
    metrics = run_metrics(result, scenario.name, overrides)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics, result.failures


def run_one(path: str, data: dict, overrides: tuple[str, ...], out: Path) -> RunOutcome:
    try:
        data = copy.deepcopy(data)
        for item in overrides:
            apply_override(data, item, path)
        scenario = validate(data, path)
    except ScenarioError as err:
        return RunOutcome(path, str(out), None, f"invalid: {_one_line(err)}")
    try:
        metrics, problems = run_headless(scenario, overrides, out)
    except StartupError as err:
        return RunOutcome(path, str(out), None, f"refused to start: {_one_line(err)}")
    except Exception as err:  # noqa: BLE001 - the trial records it; the traceback goes to the log
        traceback.print_exc()
        return RunOutcome(path, str(out), None, f"{type(err).__name__}: {_one_line(err)}")
    if metrics["safe_stop"]:
        problems.append("safe stop")
    elif not metrics["completed"]:
        problems.append("did not complete")
    return RunOutcome(path, str(out), metrics, "; ".join(problems))


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


def main() -> int:
    spec = json.loads(sys.stdin.read())
    root = Path(spec["run_dir"])
    scenarios = spec["scenarios"]
    overrides = tuple(spec["overrides"])
    outcomes = []
    for path, data in scenarios:
        out = root / Path(path).stem if len(scenarios) > 1 else root
        outcomes.append(asdict(run_one(path, data, overrides, out)))
        if interrupt.requested():  # the sweep was stopped: its run ended early, no more
            return EXIT_FAILED
    (root / RESULT_FILE).write_text(json.dumps(outcomes))
    return 0


if __name__ == "__main__":
    interrupt.install_for_this_process()  # launched by the worker: ends when it is told or dies
    try:
        status = main()
    except KeyboardInterrupt:
        status = EXIT_FAILED
    raise SystemExit(status)
