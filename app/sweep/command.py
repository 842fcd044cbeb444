"""`rms sweep SWEEP.toml --out DIR [--workers N] [--scheduler tcp://HOST:PORT]`.

Loads and checks the sweep file (any problem: one line, exit 2), runs the trials on the local
process pool or the Dask cluster with a progress bar (trials done, the best so far), then writes
`DIR/results.csv`, `DIR/best.toml` and `DIR/sweep.png` and prints a summary. Exit status 0 when
some trial was feasible, 1 when none was (the table says why).
"""

from __future__ import annotations

import math
import os
import sys
from concurrent.futures import Executor
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from app.errors import EXIT_FAILED, EXIT_OK
from app.out_dir import claim
from app.sweep.config import Sweep, load_sweep
from app.sweep.core import RESULTS_FILE, SweepResult, run_sweep
from app.sweep.executor import executor
from app.sweep.plot import sweep_plot
from app.sweep.results import TrialRow, best, scores, write_best


def sweep_command(path: Path, out: Path, workers: int | None, scheduler: str | None) -> int:
    sweep = load_sweep(path)
    out.mkdir(parents=True, exist_ok=True)  # a sweep file that cannot be used makes nothing
    claim(out)
    console = Console(stderr=True)
    where = (
        f"the Dask cluster at {scheduler}"
        if scheduler
        else f"{workers or os.cpu_count() or 1} local processes"
    )
    console.print(f"{sweep.path}: {sweep.config.trials} trials on {where}")
    with executor(workers, scheduler) as pool:
        result = _run_with_progress(sweep, out, pool, console)
    for p in write_outputs(sweep, result, out):
        print(p)
    top = best(result.rows)
    _summary(console, sweep, result, top)
    return EXIT_OK if top is not None else EXIT_FAILED


def write_outputs(sweep: Sweep, result: SweepResult, out: Path) -> list[Path]:
    """`sweep.png` and, when a trial was feasible, `best.toml` next to `results.csv` (written
    as the trials came in); every path."""
    paths = [out / RESULTS_FILE, sweep_plot(sweep, result.rows, out / "sweep.png")]
    top = best(result.rows)
    return paths + (write_best(sweep, top, out) if top is not None else [])


def _run_with_progress(sweep: Sweep, out: Path, pool: Executor, console: Console) -> SweepResult:
    key = sweep.config.objective[0]
    columns = (
        TextColumn("[bold]sweep"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("trials"),
        TextColumn(f"best {key}: {{task.fields[best]}}"),
        TextColumn("[yellow]{task.fields[failed]}"),
        TimeElapsedColumn(),
    )
    rows: list[TrialRow] = []
    with Progress(
        *columns, console=console, disable=not console.is_terminal and "pytest" in sys.modules
    ) as progress:
        task = progress.add_task("sweep", total=sweep.config.trials, best="–", failed="")

        def on_row(row: TrialRow) -> None:
            rows.append(row)
            top = best(rows)
            bad = sum(not r.feasible for r in rows)
            progress.update(
                task,
                advance=1,
                best=f"{top.objectives[0]:.4g} (trial {top.index})" if top else "–",
                failed=f"{bad} infeasible" if bad else "",
            )

        return run_sweep(sweep, out, pool, on_row)


def _summary(console: Console, sweep: Sweep, result: SweepResult, top: TrialRow | None) -> None:
    rows = result.rows
    violating = sum(r.completed and r.limit_violations > 0 for r in rows)
    failed = sum(not r.completed for r in rows)
    trial_time = math.fsum(r.wall_time_s for r in rows if math.isfinite(r.wall_time_s))
    console.print(
        f"{len(rows)} trials: {sum(r.feasible for r in rows)} feasible, {violating} with limit "
        f"violations, {failed} did not complete; {result.wall_time_s:.1f} s wall for "
        f"{trial_time:.1f} s of trials"
    )
    if top is None:
        console.print(f"[red]no feasible trial[/red]: see {RESULTS_FILE} (column error)")
        return
    values = ", ".join(f"{k} = {v!r}" for k, v in top.values.items())
    console.print(f"best: trial {top.index}: {scores(sweep, top)} with {values}")
