"""The table's rules: objectives from metrics.json, feasibility, the best trial, the Pareto front,
results.csv and best.toml (the scenario file with the values set, comments kept)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from app.errors import UsageError
from app.scenario import load
from app.sweep.config import load_sweep
from app.sweep.results import TrialRow, best, pareto_front, trial_row, write_best, write_results
from app.sweep.search import Trial
from app.sweep.trial import RunOutcome, TrialOutcome

REPO = Path(__file__).resolve().parent.parent
NO_VIOLATIONS = {"position": 0, "velocity": 0, "acceleration": 0, "torque": 0}


def _sweep(tmp_path: Path, scenarios: list[str], objective: str = '"cue.a"', params: str = ""):
    path = tmp_path / "sweep.toml"
    names = ", ".join(f'"{REPO / "scenarios" / s}.toml"' for s in scenarios)
    path.write_text(
        f"scenario = [{names}]\nobjective = {objective}\n[parameters]\n"
        + (params or '"washout.k_acc" = [0.5, 1.0]\n')
    )
    return load_sweep(path)


def _metrics(a: float, b: float = 0.0, torque: int = 0, completed: bool = True) -> dict:
    return {
        "cue": {"a": a, "b": b},
        "completed": completed,
        "limit_violations": {"planner": NO_VIOLATIONS, "plant": NO_VIOLATIONS | {"torque": torque}},
    }


def _row(index: int, objectives: tuple[float, ...], violations: int = 0, completed: bool = True):
    return TrialRow(index, {"x": index}, objectives, violations, completed, "", 1.0, "h", "d")


def test_objective_is_the_mean_over_scenarios_and_violations_add_up(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, ["lateral_step", "roll"])
    runs = (RunOutcome("s1", "d1", _metrics(1.0, torque=2)), RunOutcome("s2", "d2", _metrics(3.0)))
    row = trial_row(sweep, Trial(4, {"washout.k_acc": 0.5}), TrialOutcome(4, runs, 2.5, "h"), "d")
    assert row.objectives == (2.0,) and row.limit_violations == 2
    assert row.completed and not row.feasible  # it completed, but outside a limit
    assert (row.index, row.wall_time_s, row.run_dir) == (4, 2.5, "d")


def test_a_run_that_did_not_start_leaves_the_trial_without_a_value(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, ["lateral_step", "roll"])
    runs = (
        RunOutcome("s1", "d1", _metrics(1.0)),
        RunOutcome("s2", "d2", None, "refused to start: no trim"),
    )
    row = trial_row(sweep, Trial(0, {}), TrialOutcome(0, runs, 1.0, "h"), "d")
    assert math.isnan(row.objectives[0]) and not row.completed and not row.feasible
    assert row.error == "s2: refused to start: no trim"


def test_a_crashed_trial_is_a_row_with_its_error(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, ["lateral_step"])
    outcome = TrialOutcome(1, (), math.nan, "", "trial process: exit status -11: no output")
    row = trial_row(sweep, Trial(1, {"washout.k_acc": 1.0}), outcome, "d")
    assert not row.completed and row.error == "trial process: exit status -11: no output"
    assert math.isnan(row.objectives[0])


def test_an_objective_that_is_not_a_metric_stops_the_sweep_with_the_nearest_key(
    tmp_path: Path,
) -> None:
    sweep = _sweep(tmp_path, ["lateral_step"], objective='"cue.aa"')
    outcome = TrialOutcome(0, (RunOutcome("s", "d", _metrics(1.0)),), 1.0, "h")
    with pytest.raises(UsageError, match=r"objective = 'cue.aa': not a number in metrics.json; "
                       r"did you mean 'cue.a'\?"):  # fmt: skip
        trial_row(sweep, Trial(0, {}), outcome, "d")


def test_a_run_cut_short_without_the_key_has_no_value_and_does_not_stop_the_sweep(
    tmp_path: Path,
) -> None:
    sweep = _sweep(tmp_path, ["lateral_step"], objective='"cell.max_tilt_deg"')
    cut = _metrics(1.0) | {"cell": {}}  # no plant state recorded: an empty block
    outcome = TrialOutcome(0, (RunOutcome("s", "d", cut, "plant: exit status 1"),), 1.0, "h")
    row = trial_row(sweep, Trial(0, {}), outcome, "d")
    assert math.isnan(row.objectives[0]) and not row.completed


def test_best_is_the_lowest_feasible_and_the_front_is_not_dominated() -> None:
    rows = [
        _row(0, (1.0, 5.0)),
        _row(1, (0.5, 9.0), violations=3),  # better, but outside a limit
        _row(2, (2.0, 1.0)),
        _row(3, (2.5, 2.0)),  # dominated by 2
        _row(4, (0.2, 0.1), completed=False),  # a safe stop
        _row(5, (1.0, 5.0)),  # ties with 0: the lower number wins
        _row(6, (math.nan, 1.0)),
    ]
    assert best(rows).index == 0
    assert [r.index for r in pareto_front(rows)] == [0, 5, 2]
    assert best([rows[1], rows[4], rows[6]]) is None


def test_results_csv_has_a_row_per_trial_in_trial_order(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, ["lateral_step"], objective='["cue.a", "cue.b"]')
    rows = [
        TrialRow(i, {"washout.k_acc": v}, (float(i), 2.0 * i), 0, i != 1, "e" * (i == 1), 1.5,
                 "h", f"d{i}")
        for i, v in ((2, 1.0), (0, 0.5), (1, 0.75))
    ]  # fmt: skip
    with write_results(tmp_path / "results.csv", sweep, rows).open() as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == ["trial", "washout.k_acc", "cue.a", "cue.b", "limit_violations",
                              "completed", "error", "wall_time_s", "host", "run_dir"]  # fmt: skip
    assert [r["trial"] for r in table] == ["0", "1", "2"]
    assert [r["washout.k_acc"] for r in table] == ["0.5", "0.75", "1.0"]
    assert table[1]["completed"] == "False" and table[1]["error"] == "e"
    assert [float(r["cue.b"]) for r in table] == [0.0, 2.0, 4.0]


def test_best_toml_is_the_scenario_with_the_values_set_and_its_comments(tmp_path: Path) -> None:
    params = '"washout.k_acc" = [0.5, 0.8]\n"segments.1.duration_s" = [6.0]\n' \
             '"washout.tilt_method" = ["euler"]\n"duration_s" = 39.5\n'  # fmt: skip
    sweep = _sweep(tmp_path, ["overhead"], params=params)
    values = {"washout.k_acc": 0.8, "segments.1.duration_s": 6.0, "washout.tilt_method": "euler",
              "duration_s": 39.5}  # fmt: skip
    row = TrialRow(7, values, (0.25,), 0, True, "", 1.0, "h", "d")
    (path,) = write_best(sweep, row, tmp_path)
    assert path.name == "best.toml"
    text = path.read_text()
    assert text.startswith(f"# {REPO / 'scenarios/overhead.toml'} with the best values of sweep ")
    assert "(trial 7: cue.a = 0.25)" in text.splitlines()[0]
    assert "# bank 180°, altitude hold inverted" in text  # the scenario's comments stay
    scenario = load(path)
    original = load(REPO / "scenarios" / "overhead.toml")
    assert scenario.washout.k_acc == 0.8 and scenario.washout.tilt_method == "euler"
    assert scenario.segments[1].duration_s == 6.0 and scenario.duration_s == 39.5
    assert (
        scenario.model_copy(
            update={"washout": original.washout, "segments": original.segments, "duration_s": 40.0}
        )
        == original
    )  # nothing else changed


def test_several_scenarios_get_a_best_file_each(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, ["lateral_step", "roll"])
    row = TrialRow(0, {"washout.k_acc": 0.5}, (1.0,), 0, True, "", 1.0, "h", "d")
    paths = write_best(sweep, row, tmp_path)
    assert [p.name for p in paths] == ["best-lateral_step.toml", "best-roll.toml"]
    assert [load(p).washout.k_acc for p in paths] == [0.5, 0.5]
    assert [load(p).name for p in paths] == ["lateral_step", "roll"]
