"""Report figures: PNG files of a run and of a comparison of runs."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image

from app.report.figures import write_comparison_figure, write_report, write_run_figures


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and matplotlib.image.imread(path).size > 0


def test_run_figures_of_the_lateral_step(headless_run, tmp_path: Path) -> None:
    paths = write_run_figures(headless_run("lateral_step"), tmp_path)
    assert [p.name for p in paths] == ["overview.png", "perception.png", "fig6_lateral_step.png"]
    assert all(_is_png(p) for p in paths)


def test_report_of_two_runs_of_one_scenario_adds_a_comparison(headless_run, tmp_path) -> None:
    run = headless_run("lateral_step")
    paths = write_report([run, run], tmp_path)
    assert tmp_path / "compare_lateral_step.png" in paths
    labelled = write_comparison_figure([run, run], tmp_path / "c", ["one", "two"])
    assert _is_png(labelled)
