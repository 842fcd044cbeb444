"""The sweep's table: one row per trial, `results.csv`, the best trial and `best.toml`.

A trial's objective is the mean, over its scenarios, of the objective key in each run's
metrics.json (NaN when a run has no metrics); its limit violations are the sum of every
`limit_violations` count, planner and plant, of every run. It is *feasible* when every run
completed (no failure, no safe stop), nothing violated a limit and every objective is a number.
The best trial is the feasible one with the lowest objective (two objectives: the lowest first
one, then the lowest second; it is on the Pareto front), ties to the lower trial number.
"""

from __future__ import annotations

import csv
import difflib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.errors import UsageError
from app.sweep.config import Scalar, Sweep, override_value
from app.sweep.search import Trial
from app.sweep.trial import RunOutcome, TrialOutcome


@dataclass(frozen=True)
class TrialRow:
    index: int
    values: dict[str, Scalar]
    """Every parameter's value, in the sweep file's order."""
    objectives: tuple[float, ...]
    """One per objective key; NaN when unknown."""
    limit_violations: int
    completed: bool
    error: str
    """What went wrong ('' for none): a failed service, a safe stop, a refused start, a crash."""
    wall_time_s: float
    """The trial's wall time on its worker, s (NaN when the worker did not report)."""
    host: str
    run_dir: str

    @property
    def feasible(self) -> bool:
        return (
            self.completed
            and self.limit_violations == 0
            and all(math.isfinite(v) for v in self.objectives)
        )


def trial_row(sweep: Sweep, trial: Trial, outcome: TrialOutcome, run_dir: str) -> TrialRow:
    """The row of `trial` from what its worker reported; a UsageError when a completed run's
    metrics.json has no number under an objective key (the key is wrong, not the run)."""
    keys = sweep.config.objective
    runs = outcome.runs
    objectives = tuple(
        math.fsum(_objective(sweep, r, key) for r in runs) / len(runs)
        if runs and all(r.metrics is not None for r in runs)
        else math.nan
        for key in keys
    )
    violations = sum(
        count
        for r in runs
        if r.metrics is not None
        for block in r.metrics["limit_violations"].values()
        for count in block.values()
    )
    errors = [outcome.error] if outcome.error else []
    several = len(runs) > 1
    errors += [f"{r.scenario}: {r.error}" if several else r.error for r in runs if r.error]
    completed = bool(runs) and not errors
    return TrialRow(
        trial.index,
        trial.values,
        objectives,
        violations,
        completed,
        "; ".join(errors),
        outcome.wall_time_s,
        outcome.host,
        run_dir,
    )


def _objective(sweep: Sweep, run: RunOutcome, key: str) -> float:
    """The number under `key` in the run's metrics; NaN when a run that did not complete lacks
    it (a run cut short may have empty blocks), a UsageError when a completed one does."""
    node: Any = run.metrics
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    if isinstance(node, int | float) and not isinstance(node, bool):
        return float(node)
    if run.error:
        return math.nan
    near = difflib.get_close_matches(key, number_keys(run.metrics or {}), n=1, cutoff=0.4)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    raise UsageError(f"{sweep.path}: objective = {key!r}: not a number in metrics.json{hint}")


def number_keys(metrics: dict[str, Any], prefix: str = "") -> list[str]:
    """Every dotted key of `metrics` that holds a number."""
    keys = []
    for name, value in metrics.items():
        if isinstance(value, dict):
            keys += number_keys(value, f"{prefix}{name}.")
        elif isinstance(value, int | float) and not isinstance(value, bool):
            keys.append(f"{prefix}{name}")
    return keys


def best(rows: list[TrialRow]) -> TrialRow | None:
    feasible = [r for r in rows if r.feasible]
    return min(feasible, key=lambda r: (r.objectives, r.index), default=None)


def pareto_front(rows: list[TrialRow]) -> list[TrialRow]:
    """The feasible trials no other feasible trial beats in every objective, by first
    objective."""
    feasible = [r for r in rows if r.feasible]

    def dominated(r: TrialRow) -> bool:
        return any(
            all(a <= b for a, b in zip(o.objectives, r.objectives, strict=True))
            and o.objectives != r.objectives
            for o in feasible
        )

    return sorted((r for r in feasible if not dominated(r)), key=lambda r: r.objectives)


def scores(sweep: Sweep, row: TrialRow) -> str:
    """`key = value` of each objective of `row`."""
    keys = sweep.config.objective
    return ", ".join(f"{k} = {v:.6g}" for k, v in zip(keys, row.objectives, strict=True))


def write_results(path: Path, sweep: Sweep, rows: list[TrialRow]) -> Path:
    """`results.csv`: trial, each parameter, each objective key, limit_violations, completed,
    error, wall_time_s, host, run_dir; rows in trial order."""
    config = sweep.config
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "trial",
                *config.parameters,
                *config.objective,
                "limit_violations",
                "completed",
                "error",
                "wall_time_s",
                "host",
                "run_dir",
            ]  # fmt: skip
        )
        for r in sorted(rows, key=lambda r: r.index):
            writer.writerow(
                [
                    r.index,
                    *r.values.values(),
                    *r.objectives,
                    r.limit_violations,
                    r.completed,
                    r.error,
                    f"{r.wall_time_s:.3f}",
                    r.host,
                    r.run_dir,
                ]  # fmt: skip
            )
    return path


def write_best(sweep: Sweep, row: TrialRow, out: Path) -> list[Path]:
    """Each scenario with the best trial's values set, comments and layout kept: `best.toml`
    (one scenario) or `best-<file stem>.toml` (several)."""
    import tomlkit

    settings = ", ".join(f"{k}={override_value(v)}" for k, v in row.values.items())
    paths = []
    for scenario in sweep.scenarios:
        doc = tomlkit.parse(Path(scenario.path).read_text(encoding="utf-8"))
        for key, value in row.values.items():
            _set(doc, key, value)
        name = "best.toml" if len(sweep.scenarios) == 1 else f"best-{Path(scenario.path).stem}.toml"
        header = (
            f"# {scenario.path} with the best values of sweep {sweep.path} (trial {row.index}: "
            f"{scores(sweep, row)}):\n# {settings}\n"
        )
        (out / name).write_text(header + tomlkit.dumps(doc), encoding="utf-8")
        paths.append(out / name)
    return paths


def _set(doc: Any, dotted: str, value: Scalar) -> None:
    """Set a scenario key (as for `--set`) in a tomlkit document, adding missing tables."""
    import tomlkit

    *parents, last = dotted.split(".")
    node = doc
    for part in parents:
        if part.isdigit():
            node = node[int(part)]
        else:
            if part not in node:
                node[part] = tomlkit.table()
            node = node[part]
    node[int(last) if last.isdigit() else last] = value
