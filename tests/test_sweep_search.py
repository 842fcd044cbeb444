"""The searches alone, told the value of a known function instead of a run: grid order, seeded
and bounded random draws, TPE that learns, and trials that do not depend on who ran them."""

from __future__ import annotations

import numpy as np

from app.sweep.config import SweepConfig
from app.sweep.search import make_search


def _config(method: str, parameters: dict, **search) -> SweepConfig:
    return SweepConfig.model_validate(
        {
            "scenario": "scenarios/lateral_step.toml",
            "objective": "cue.specific_force_rms_error_mps2",
            "parameters": parameters,
            "search": {"method": method, **search},
        }
    )


def _bowl(values: dict) -> float:
    """A function with its minimum 0 at x = 1, c = 'b'."""
    return (values["x"] - 1.0) ** 2 + (0.0 if values["c"] == "b" else 1.0)


SPACE = {"x": {"low": -3.0, "high": 3.0}, "c": ["a", "b"], "fixed": 2.5}


def _drive(config: SweepConfig) -> list[tuple[int, dict, float]]:
    search = make_search(config)
    seen = []
    while batch := search.ask():
        for trial in batch:
            value = _bowl(trial.values)
            seen.append((trial.index, trial.values, value))
            search.tell(trial.index, [value], 0)
    return seen


def test_grid_is_every_combination_last_parameter_fastest() -> None:
    config = _config("grid", {"a": [1, 2], "b": [0.5, 1.0, 2.0], "c": "x"})
    search = make_search(config)
    trials = search.ask()
    assert [t.index for t in trials] == list(range(6)) == list(range(config.trials))
    assert [(t.values["a"], t.values["b"]) for t in trials] == [
        (1, 0.5), (1, 1.0), (1, 2.0), (2, 0.5), (2, 1.0), (2, 2.0)
    ]  # fmt: skip
    assert all(t.values["c"] == "x" for t in trials)
    assert search.ask() == []


def test_random_draws_are_seeded_bounded_and_in_one_batch() -> None:
    space = {"x": {"low": 0.01, "high": 10.0, "log": True}, "c": ["a", "b"], "fixed": 2.5}
    config = _config("random", space, trials=200, seed=5)
    first = make_search(config).ask()
    assert len(first) == 200  # one batch: nothing to learn from
    again = make_search(config).ask()
    assert [t.values for t in first] == [t.values for t in again]
    other = make_search(_config("random", space, trials=200, seed=6)).ask()
    assert [t.values for t in other] != [t.values for t in first]
    x = np.array([t.values["x"] for t in first])
    assert np.all((x >= 0.01) & (x <= 10.0))
    # log-uniform: as many draws per decade, not most of them in the top one
    per_decade = np.histogram(np.log10(x), bins=[-2, -1, 0, 1])[0]
    assert per_decade.min() > 40, per_decade
    assert {t.values["c"] for t in first} == {"a", "b"}
    assert all(t.values["fixed"] == 2.5 and list(t.values) == ["x", "c", "fixed"] for t in first)


def test_optuna_is_seeded() -> None:
    config = _config("optuna", SPACE, trials=24, seed=3, batch=4)
    one = _drive(config)
    assert one == _drive(config)
    assert [i for i, _, _ in one] == list(range(24))
    other = _drive(_config("optuna", SPACE, trials=24, seed=4, batch=4))
    assert [v for _, v, _ in other] != [v for _, v, _ in one]


def test_optuna_batches_of_the_file_not_of_the_workers() -> None:
    config = _config("optuna", SPACE, trials=10, seed=3, batch=3)
    search = make_search(config)
    sizes = []
    while batch := search.ask():
        sizes.append(len(batch))
        for t in batch:
            search.tell(t.index, [_bowl(t.values)], 0)
    assert sizes == [3, 3, 3, 1]


def test_tpe_learns_from_what_it_is_told() -> None:
    config = _config("optuna", SPACE, trials=40, seed=1, batch=2)
    values = [f for _, _, f in _drive(config)]
    startup, learned = values[:10], values[-10:]  # TPE draws its first 10 trials at random
    assert np.median(learned) < 0.25 * np.median(startup), (startup, learned)
    assert min(values) < 0.05


def test_tpe_steers_away_from_failed_and_infeasible_trials() -> None:
    """The objective (x + 1)² has its minimum at x = −1; trials with x > 0 are told as violating
    a limit, with far better values (−10), those with x < −2 as failed (no value): after its
    random start TPE proposes mostly feasible trials near the feasible minimum."""
    config = _config("optuna", {"x": {"low": -3.0, "high": 3.0}, "c": ["a", "b"]}, trials=40,
                     seed=2, batch=2)  # fmt: skip
    search = make_search(config)
    xs = []
    while batch := search.ask():
        for t in batch:
            x = t.values["x"]
            xs.append(x)
            if x < -2.0:
                search.tell(t.index, None, 0)
            elif x > 0.0:
                search.tell(t.index, [-10.0], 5)
            else:
                search.tell(t.index, [(x + 1.0) ** 2], 0)
    late = np.array(xs[-15:])
    assert np.mean((late > 0) | (late < -2.0)) < 0.3, late
    assert abs(np.median(late) + 1.0) < 0.5, late
