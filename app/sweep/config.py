"""The sweep file (`rms sweep SWEEP.toml`): schema, loading, and its check against the scenarios.

A sweep file names one or more scenarios, the metrics.json key(s) to minimise, the scenario values
to vary and how to search them (docs/sweeps.md):

    scenario = "scenarios/overhead.toml"     # or a list: every trial runs each of them
    objective = "cue.specific_force_rms_error_mps2"   # or two keys: a Pareto front
    [parameters]                              # any --set key of the scenario
    "washout.k_acc" = [0.5, 1.0]              # a list: the values to try
    "washout.omega_hp_rad_s" = { low = 0.5, high = 3.0 }   # a range: sampled
    "duration_s" = 20.0                       # a plain value: the same in every trial
    [search]
    method = "grid"                           # grid | random | optuna
    trials = 8                                # random / optuna
    seed = 1

Every problem is one line naming the sweep file, the field and the bad value, as for scenarios
(`app.scenario.explain`): the parameter keys must be keys of every scenario, and each listed
value and each range's ends must give a valid scenario. The objective keys are only known once a
run has written its metrics.json: the sweep checks them on its first finished trial.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from app.config import Config
from app.scenario import (
    ScenarioError,
    apply_override,
    check_key,
    display,
    read_toml,
    validate,
    validate_model,
)

Scalar = bool | int | float | str
METRIC_KEY = r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$"


class Parameter(Config):
    """One scenario value the sweep varies: `values` to try, or a range `low` … `high` to sample.

    In the file a list is the values (`[0.5, 1.0]`), a plain value is one value (the same in every
    trial), and a table is a range (`{ low = 0.5, high = 3.0, log = true }`)."""

    values: list[Any] | None = None
    """The values to try, each a number, boolean or string, no two alike."""
    low: float | None = None
    """Lower end of the range, in the unit of the scenario field."""
    high: float | None = None
    """Upper end of the range (above `low`), in the unit of the scenario field."""
    log: bool = False
    """Sample the range log-uniformly (`low` must then be > 0)."""

    @model_validator(mode="before")
    @classmethod
    def _list_is_values(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return data
        return {"values": data if isinstance(data, list) else [data]}

    @field_validator("values")
    @classmethod
    def _scalars(cls, values: list[Any] | None) -> list[Any] | None:
        if values is None:
            return None
        if not values:
            raise ValueError("give at least one value")
        wrong = [v for v in values if not isinstance(v, Scalar)]
        if wrong:
            raise ValueError(f"a value must be a number, boolean or string, not {wrong[0]!r}")
        twice = [v for i, v in enumerate(values) if v in values[:i]]
        if twice:
            raise ValueError(f"{twice[0]!r} is listed twice")
        return values

    @model_validator(mode="after")
    def _values_or_range(self) -> Parameter:
        ends = (self.low, self.high)
        if self.values is not None:
            if ends != (None, None) or self.log:
                raise ValueError("give either a list of values or a range (low, high), not both")
            return self
        if None in ends:
            raise ValueError("a range needs both low and high")
        assert self.low is not None and self.high is not None
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g})")
        if self.log and self.low <= 0.0:
            raise ValueError(f"a log range needs low > 0 (low = {self.low:g})")
        return self

    @property
    def is_range(self) -> bool:
        return self.values is None

    @property
    def fixed(self) -> bool:
        """One value only: set in every trial, not searched."""
        return self.values is not None and len(self.values) == 1


class Search(Config):
    """How the trials' parameter values are chosen (`[search]` table)."""

    method: Literal["grid", "random", "optuna"] = "grid"
    """grid: every combination of the listed values, in order; random: `trials` independent
    draws; optuna: `trials` proposals of Optuna's TPE sampler, which learns from the results."""
    trials: int | None = Field(None, ge=1, le=100_000)
    """Number of trials (random and optuna; a grid has one per combination)."""
    seed: int = Field(0, ge=0)
    """Seed of the random draws and of TPE: the same sweep file gives the same trials."""
    batch: int = Field(4, ge=1, le=1024)
    """optuna: trials proposed at a time. They run in parallel; the next batch is proposed once
    all of them are told, in trial order, so the table depends on `batch`, never on how many
    workers ran it."""


class SweepConfig(Config):
    """A sweep file (module docstring)."""

    scenario: list[str] = Field(min_length=1)
    """Scenario file(s), relative to the working directory, no two with the same file name (the
    trial's run directory has one subdirectory per file stem); every trial runs each of them."""
    objective: list[str] = Field(min_length=1, max_length=2)
    """Dotted metrics.json key(s), minimised; with several scenarios their mean. Two keys: a
    Pareto front (both minimised), the best being the lowest first key."""
    parameters: dict[str, Parameter] = Field(min_length=1)
    """Scenario key (as for `--set`) → the values to try or the range to sample."""
    search: Search = Search()
    timeout_s: float | None = Field(None, gt=0.0)
    """Wall time after which a trial still running is killed and recorded as timed out, s
    (default: no limit)."""

    @field_validator("scenario", "objective", mode="before")
    @classmethod
    def _one_is_a_list(cls, value: Any, info: ValidationInfo) -> Any:
        if isinstance(value, str):
            return [value]
        if not isinstance(value, list):
            what = "a scenario file" if info.field_name == "scenario" else "a metrics.json key"
            raise ValueError(f"expected {what} or a list of them")
        return value

    @field_validator("scenario")
    @classmethod
    def _distinct_stems(cls, paths: list[str]) -> list[str]:
        stems = [Path(p).stem for p in paths]
        twice = [s for i, s in enumerate(stems) if s in stems[:i]]
        if twice:
            raise ValueError(f"two scenarios named {twice[0]!r}: give each its own file name")
        return paths

    @field_validator("objective")
    @classmethod
    def _metric_keys(cls, keys: list[str]) -> list[str]:
        for key in keys:
            if not re.match(METRIC_KEY, key):
                raise ValueError(
                    f"{key!r} is not a dotted metrics.json key (e.g. "
                    "'cue.specific_force_rms_error_mps2')"
                )
        if len(set(keys)) < len(keys):
            raise ValueError("the two objectives are the same key")
        return keys

    @model_validator(mode="after")
    def _search_fits_the_parameters(self) -> SweepConfig:
        search = self.search
        if search.method == "grid":
            ranges = [k for k, p in self.parameters.items() if p.is_range]
            if ranges:
                raise ValueError(
                    f"parameters.{ranges[0]!r}: a range cannot be gridded; list its values or "
                    "use search.method 'random' or 'optuna'"
                )
            if search.trials is not None:
                raise ValueError(
                    f"search.trials = {search.trials}: a grid runs every combination "
                    f"({self.grid_size}); leave trials out"
                )
        elif search.trials is None:
            raise ValueError(f"search.trials: required for search.method {search.method!r}")
        if "batch" in search.model_fields_set and search.method != "optuna":
            raise ValueError(f"search.batch: only for method 'optuna', not {search.method!r}")
        return self

    @property
    def grid_size(self) -> int:
        return math.prod(len(p.values or ()) for p in self.parameters.values())

    @property
    def trials(self) -> int:
        """How many trials the sweep runs."""
        return self.grid_size if self.search.method == "grid" else int(self.search.trials or 0)


@dataclass(frozen=True)
class SweepScenario:
    """A scenario of the sweep as the trials get it: parsed, not yet overridden (a worker on
    another machine needs only the installed project, not the file)."""

    path: str
    """As the user wrote it (relative to the working directory)."""
    name: str
    data: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    """A loaded, checked sweep file."""

    path: str
    """The sweep file, as displayed in messages."""
    config: SweepConfig
    scenarios: tuple[SweepScenario, ...]


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file; raise ScenarioError, one line per problem, naming it."""
    where = display(Path(path))
    config = validate_model(SweepConfig, read_toml(path, "sweep"), where)
    scenarios = tuple(_load_scenario(where, p) for p in config.scenario)
    for key, parameter in config.parameters.items():
        _check_parameter(where, key, parameter, scenarios)
    return Sweep(where, config, scenarios)


def _load_scenario(where: str, path: str) -> SweepScenario:
    try:
        data = read_toml(path)
        scenario = validate(copy.deepcopy(data), display(Path(path)))
    except ScenarioError as err:
        lines = [f"{where}: {line}" for line in str(err).splitlines()]
        raise ScenarioError("\n".join(lines)) from None
    return SweepScenario(path, scenario.name, data)


def _check_parameter(
    where: str, key: str, parameter: Parameter, scenarios: tuple[SweepScenario, ...]
) -> None:
    """`key` must name a scenario field, and every value (a range: both ends) must give a valid
    scenario, in each of the sweep's scenarios."""
    label = f"{where}: parameters.{key!r}"
    check_key(key, label)
    values = parameter.values if parameter.values is not None else [parameter.low, parameter.high]
    for scenario in scenarios:
        for value in values:
            data = copy.deepcopy(scenario.data)
            try:
                apply_override(data, f"{key}={override_value(value)}", scenario.path)
                validate(data, display(Path(scenario.path)))
            except ScenarioError as err:
                raise ScenarioError(f"{label} = {value!r}: {str(err).splitlines()[0]}") from None


def override_value(value: Scalar) -> str:
    """`value` as the VALUE of a `--set KEY=VALUE` (TOML: strings quoted, booleans lower case)."""
    import tomlkit

    return tomlkit.item(value).as_string()
