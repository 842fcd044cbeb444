"""Sweep files: a good one loads; each malformed one gets its exact one-line error, exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from app.scenario import ScenarioError, display
from app.sweep.config import load_sweep, override_value

REPO = Path(__file__).resolve().parent.parent
SCENARIO = str(REPO / "scenarios" / "lateral_step.toml")
GOOD = f"""\
scenario = "{SCENARIO}"
objective = "cue.specific_force_rms_error_mps2"
[parameters]
"washout.k_acc" = [0.5, 1.0]
"""
RANDOM = '[search]\nmethod = "random"\ntrials = 3\n'


def _range(text: str) -> str:
    return GOOD.replace("[0.5, 1.0]", text) + RANDOM


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("scenario = ", "F: not valid TOML: Invalid value (at end of document)"),
        (GOOD.replace("objective = ", "# "), "F: objective: required field is missing"),
        (
            "objectve = 'a.b'\n" + GOOD,
            "F: objectve: unknown key in the top level; did you mean 'objective'?",
        ),
        (
            GOOD.replace('"washout.k_acc"', '"washout.k_ac"'),
            "F: parameters.'washout.k_ac': unknown key; did you mean 'washout.k_acc'?",
        ),
        (
            GOOD.replace("[0.5, 1.0]", "[0.5, -1.0]"),
            "F: parameters.'washout.k_acc' = -1.0: S: washout.k_acc = -1.0: must be > 0.0",
        ),
        (
            _range("{ low = 0.5, high = 30.0 }"),
            "F: parameters.'washout.k_acc' = 30.0: S: washout.k_acc = 30.0: must be <= 10.0",
        ),
        (
            GOOD.replace('"washout.k_acc" = [0.5, 1.0]', '"washout.tilt_method" = ["quat"]'),
            "F: parameters.'washout.tilt_method' = 'quat': S: washout.tilt_method = 'quat': "
            "allowed: 'quaternion' or 'euler'",
        ),
        (
            GOOD.replace('"washout.k_acc"', '"synthetic.signals.duration_s"'),
            "F: parameters.'synthetic.signals.duration_s': synthetic.signals is a list; index it "
            "with a number, e.g. synthetic.signals.0.duration_s",
        ),
        (
            _range("{ low = 2.0, high = 1.0 }"),
            "F: parameters.'washout.k_acc' = {'low': 2.0, 'high': 1.0}: low (2) must be below "
            "high (1)",
        ),
        (
            _range("{ low = 0.0, high = 3.0, log = true }"),
            "F: parameters.'washout.k_acc' = {'low': 0.0, 'high': 3.0, 'log': True}: a log range "
            "needs low > 0 (low = 0)",
        ),
        (
            _range("{ low = 0.5 }"),
            "F: parameters.'washout.k_acc' = {'low': 0.5}: a range needs both low and high",
        ),
        (
            _range("{ low = 0.5, high = 3.0, values = [1.0] }"),
            "give either a list of values or a range (low, high), not both",
        ),
        (
            _range("{ lw = 0.5, high = 3.0 }"),
            "F: parameters.'washout.k_acc'.lw: unknown key in parameters.'washout.k_acc'",
        ),
        (
            GOOD.replace("[0.5, 1.0]", "{ low = 0.5, high = 3.0 }"),
            "F: parameters.'washout.k_acc': a range cannot be gridded; list its values or use "
            "search.method 'random' or 'optuna'",
        ),
        (
            GOOD.replace("[0.5, 1.0]", "[0.5, 0.5]"),
            "F: parameters.'washout.k_acc'.values = [0.5, 0.5]: 0.5 is listed twice",
        ),
        (
            GOOD.replace("[0.5, 1.0]", "[]"),
            "F: parameters.'washout.k_acc'.values = []: give at least one value",
        ),
        (
            GOOD.replace("[0.5, 1.0]", "[[1, 2]]"),
            "F: parameters.'washout.k_acc'.values = [[1, 2]]: a value must be a number, boolean "
            "or string, not [1, 2]",
        ),
        (
            GOOD.replace('"washout.k_acc" = [0.5, 1.0]', ""),
            "F: parameters = {}: dictionary should have at least 1 item",
        ),
        (GOOD + '[search]\nmethod = "grdi"\n', "F: search.method = 'grdi': allowed: 'grid', "),
        (
            GOOD + '[search]\nmethod = "optuna"\n',
            "F: search.trials: required for search.method 'optuna'",
        ),
        (
            GOOD + "[search]\ntrials = 4\n",
            "F: search.trials = 4: a grid runs every combination (2); leave trials out",
        ),
        (GOOD + RANDOM.replace("3", "0"), "F: search.trials = 0: must be >= 1"),
        (GOOD + RANDOM + "batch = 2\n", "F: search.batch: only for method 'optuna', not 'random'"),
        (
            GOOD + '[search]\nmetod = "random"\n',
            "F: search.metod: unknown key in search; did you mean 'search.method'?",
        ),
        ("timeout_s = -1\n" + GOOD, "F: timeout_s = -1: must be > 0.0"),
        (
            GOOD.replace(SCENARIO, "scenarios/nope.toml"),
            "F: scenarios/nope.toml: no such scenario file",
        ),
        (
            GOOD.replace(f'"{SCENARIO}"', f'["{SCENARIO}", "{SCENARIO}"]'),
            "two scenarios named 'lateral_step': give each its own file name",
        ),
        (
            GOOD.replace(f'"{SCENARIO}"', "3"),
            "F: scenario = 3: expected a scenario file or a list of them",
        ),
        (
            GOOD.replace('"cue.specific_force_rms_error_mps2"', '"cue specific"'),
            "F: objective = 'cue specific': 'cue specific' is not a dotted metrics.json key",
        ),
        (
            GOOD.replace('"cue.specific_force_rms_error_mps2"', '["a", "b", "c"]'),
            "F: objective = ['a', 'b', 'c']: list should have at most 2 items",
        ),
        (
            GOOD.replace('"cue.specific_force_rms_error_mps2"', '["a", "a"]'),
            "F: objective = ['a', 'a']: the two objectives are the same key",
        ),
    ],
)
def test_malformed_sweep_file_gets_its_error(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_sweep(path)
    message = str(err.value)
    assert len(message.splitlines()) == 1, message
    wanted = expected.replace("F:", f"{display(path)}:").replace(
        "S:", f"{display(Path(SCENARIO))}:"
    )
    assert wanted in message, message


def test_every_problem_of_a_bad_scenario_is_a_line_naming_the_sweep_file(tmp_path: Path) -> None:
    scenario = tmp_path / "s.toml"
    scenario.write_text('name = "s"\nduration_s = -1\ncue_source = "synthetic"\n[synthetic]\n')
    path = tmp_path / "sweep.toml"
    path.write_text(GOOD.replace(SCENARIO, str(scenario)))
    with pytest.raises(ScenarioError) as err:
        load_sweep(path)
    where = f"{display(path)}: {display(scenario)}"
    assert str(err.value).splitlines() == [
        f"{where}: duration_s = -1: must be > 0.0",
        f"{where}: synthetic.signals: required field is missing",
    ]


def test_good_sweep_file_loads_with_its_forms_of_parameters(tmp_path: Path) -> None:
    path = tmp_path / "ok.toml"
    path.write_text(
        GOOD.replace(
            '"washout.k_acc" = [0.5, 1.0]',
            '"washout.k_acc" = [0.5, 1.0]\n"washout.omega_hp_rad_s" = { low = 0.5, high = 3.0 }\n'
            '"duration_s" = 2.0\n"washout.negative_g_compensation" = [true, false]',
        )
        + '[search]\nmethod = "optuna"\ntrials = 5\nseed = 3\nbatch = 2\n'
    )
    sweep = load_sweep(path)
    params = sweep.config.parameters
    assert params["washout.k_acc"].values == [0.5, 1.0] and not params["washout.k_acc"].fixed
    assert params["washout.omega_hp_rad_s"].is_range
    assert (params["washout.omega_hp_rad_s"].low, params["washout.omega_hp_rad_s"].high) == (
        0.5,
        3.0,
    )
    assert params["duration_s"].fixed and params["duration_s"].values == [2.0]
    assert params["washout.negative_g_compensation"].values == [True, False]
    assert sweep.config.trials == 5 and sweep.config.search.batch == 2
    assert [s.name for s in sweep.scenarios] == ["lateral_step"]
    assert sweep.config.objective == ["cue.specific_force_rms_error_mps2"]


def test_override_values_read_back_as_the_same_toml_values() -> None:
    import tomllib

    for value in (0.1, 1e-05, 3, True, False, 'say "hi"', -0.0):
        back = tomllib.loads(f"v = {override_value(value)}")["v"]
        assert back == value and type(back) is type(value), (value, back)


def test_cli_bad_sweep_file_exits_2_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(GOOD + '[search]\nmethod = "grdi"\n')
    done = subprocess.run(
        [sys.executable, "-m", "app", "sweep", str(path), "--out", str(tmp_path / "out")],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2, done
    assert "Traceback" not in done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines == [f"rms: {display(path)}: search.method = 'grdi': allowed: 'grid', 'random' "
                     "or 'optuna'"], done.stderr  # fmt: skip
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ["--workers", "0"],
            "rms sweep: argument --workers: expected a whole number >= 1, not '0'",
        ),
        (
            ["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
            "rms sweep: argument --scheduler: not allowed with argument --workers",
        ),
        ([], "rms sweep: the following arguments are required: --out"),
    ],
)
def test_cli_bad_sweep_options_exit_2(tmp_path: Path, args: list[str], expected: str) -> None:
    path = tmp_path / "ok.toml"
    path.write_text(GOOD)
    out = ["--out", str(tmp_path / "out")] if args else []
    done = subprocess.run(
        [sys.executable, "-m", "app", "sweep", str(path), *out, *args],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2, done
    assert done.stderr.strip() == expected, done.stderr
