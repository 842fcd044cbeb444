"""Which parameter values the trials get: grid, random or Optuna's TPE, ask and tell.

A search hands out trials in batches (`ask`) and is told each trial's result (`tell`) in trial
order once its whole batch has run; the next batch is asked only then. So the trials depend on the
sweep file alone (the seed, and for optuna the batch size), never on how many workers ran them or
in which order they finished: the same sweep gives the same table.

- grid: every combination of the listed values, the last parameter varying fastest, one batch;
- random: Optuna's `RandomSampler` (uniform, log-uniform for `log` ranges, lists uniformly),
  all trials in one batch;
- optuna: Optuna's `TPESampler` (seeded; the constant liar for the trials of a batch still
  running), `batch` trials at a time. A trial with limit violations is infeasible (a constraint
  > 0); a failed one (no value, or it did not complete) is infeasible and told the worst value,
  +inf: Optuna would ignore a trial told as `FAIL` and keep proposing where trials fail.

Parameters with one value are the same in every trial and are not searched.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from app.sweep.config import Parameter, Scalar, SweepConfig

if TYPE_CHECKING:  # optuna is imported only by the searches that use it
    from optuna.distributions import BaseDistribution


@dataclass(frozen=True)
class Trial:
    """One trial: its number (from 0, the row of the table) and every parameter's value."""

    index: int
    values: dict[str, Scalar]


class Search(Protocol):
    def ask(self) -> list[Trial]:
        """The next batch of trials; empty when the search is over."""
        ...

    def tell(self, index: int, objectives: Sequence[float] | None, violations: int) -> None:
        """Trial `index` ran: its objective value(s) (None or NaN: it failed) and its number of
        limit violations."""
        ...


def make_search(config: SweepConfig) -> Search:
    if config.search.method == "grid":
        return GridSearch(config.parameters)
    return OptunaSearch(config)


class GridSearch:
    def __init__(self, parameters: dict[str, Parameter]) -> None:
        keys = list(parameters)
        combos = itertools.product(*(parameters[k].values or () for k in keys))
        self._trials = [Trial(i, dict(zip(keys, c, strict=True))) for i, c in enumerate(combos)]

    def ask(self) -> list[Trial]:
        trials, self._trials = self._trials, []
        return trials

    def tell(self, index: int, objectives: Sequence[float] | None, violations: int) -> None:
        return None  # a grid does not learn


class OptunaSearch:
    """random and optuna: an Optuna study in memory, driven by ask and tell."""

    def __init__(self, config: SweepConfig) -> None:
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        search = config.search
        sampler = (
            optuna.samplers.RandomSampler(seed=search.seed)
            if search.method == "random"
            else optuna.samplers.TPESampler(seed=search.seed, constant_liar=True)
        )
        self._study = optuna.create_study(
            directions=["minimize"] * len(config.objective), sampler=sampler
        )
        self._fixed = {k: p.values[0] for k, p in config.parameters.items() if p.fixed and p.values}
        self._space = {
            k: _distribution(p) for k, p in config.parameters.items() if k not in self._fixed
        }
        self._order = list(config.parameters)
        self._left = int(search.trials or 0)
        self._batch = self._left if search.method == "random" else search.batch
        self._running: dict[int, optuna.trial.Trial] = {}

    def ask(self) -> list[Trial]:
        n = min(self._batch, self._left)
        self._left -= n
        trials = []
        for _ in range(n):
            trial = self._study.ask(self._space)
            self._running[trial.number] = trial
            values = trial.params | self._fixed
            trials.append(Trial(trial.number, {k: values[k] for k in self._order}))
        return trials

    def tell(self, index: int, objectives: Sequence[float] | None, violations: int) -> None:
        trial = self._running.pop(index)
        failed = objectives is None or not all(math.isfinite(v) for v in objectives)
        # infeasible when > 0; a failed trial counts as the worst value, so TPE keeps away
        trial.set_constraint("limit_violations", violations)
        trial.set_constraint("failed", float(failed))
        worst = [math.inf] * len(self._study.directions)
        self._study.tell(trial, worst if failed else list(objectives or ()))


def _distribution(parameter: Parameter) -> BaseDistribution:
    from optuna.distributions import CategoricalDistribution, FloatDistribution

    if parameter.values is not None:
        return CategoricalDistribution(parameter.values)
    assert parameter.low is not None and parameter.high is not None
    return FloatDistribution(parameter.low, parameter.high, log=parameter.log)
