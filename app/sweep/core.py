"""A sweep: ask the search for trials, run them on the executor, record and tell the results.

    while the search has trials:
        submit each trial of the batch (`app.sweep.trial.run_trial`) to the executor
        as each finishes (any order): its row, results.csv rewritten, `on_row` (the progress)
        when the whole batch is in: tell the search every result, in trial order

A trial whose job raised (a worker lost, a cancelled task) still gets its row, with the error.
Trial i runs in `OUT/trials/<i>` (zero-padded), one subdirectory per scenario when there are
several. The rows, and so results.csv, are in trial order whatever order the trials finished in.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass
from pathlib import Path

from app.sweep.config import Sweep, override_value
from app.sweep.results import TrialRow, trial_row, write_results
from app.sweep.search import Trial, make_search
from app.sweep.trial import TrialOutcome, TrialSpec, run_trial

RESULTS_FILE = "results.csv"


@dataclass(frozen=True)
class SweepResult:
    rows: list[TrialRow]
    """In trial order."""
    wall_time_s: float
    """From the first trial's submission to the last one's result, s."""


def run_sweep(
    sweep: Sweep,
    out: Path,
    pool: Executor,
    on_row: Callable[[TrialRow], None] | None = None,
) -> SweepResult:
    """Run every trial of `sweep` on `pool`, writing `out/results.csv` as rows come in."""
    out.mkdir(parents=True, exist_ok=True)
    search = make_search(sweep.config)
    width = max(3, len(str(sweep.config.trials - 1)))
    rows: dict[int, TrialRow] = {}
    t0 = time.perf_counter()
    while trials := search.ask():
        futures: dict[Future, tuple[Trial, Path]] = {}
        for trial in trials:
            run_dir = out / "trials" / f"{trial.index:0{width}d}"
            futures[pool.submit(run_trial, _spec(sweep, trial, run_dir))] = (trial, run_dir)
        for future in as_completed(futures):
            trial, run_dir = futures[future]
            row = trial_row(sweep, trial, _outcome(future, trial), str(run_dir))
            rows[trial.index] = row
            write_results(out / RESULTS_FILE, sweep, list(rows.values()))
            if on_row is not None:
                on_row(row)
        for trial in trials:
            row = rows[trial.index]
            objectives = row.objectives if row.completed else None
            search.tell(trial.index, objectives, row.limit_violations)
    return SweepResult([rows[i] for i in sorted(rows)], time.perf_counter() - t0)


def _spec(sweep: Sweep, trial: Trial, run_dir: Path) -> TrialSpec:
    return TrialSpec(
        index=trial.index,
        overrides=tuple(f"{k}={override_value(v)}" for k, v in trial.values.items()),
        scenarios=tuple((s.path, s.data) for s in sweep.scenarios),
        run_dir=str(run_dir.resolve()),
        timeout_s=sweep.config.timeout_s,
    )


def _outcome(future: Future, trial: Trial) -> TrialOutcome:
    try:
        return future.result()
    except Exception as err:  # noqa: BLE001 - the job itself failed: recorded in its row
        return TrialOutcome(trial.index, (), float("nan"), "", f"{type(err).__name__}: {err}")
