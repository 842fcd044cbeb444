"""Report figures of a run, as PNG (docs/fidelity.md shows and explains each one).

- `overview.png`, every run: the aircraft cue against what the washout asked for and what the
  head IMU delivered, channel by channel, and the joints' use of their position, speed and torque
  ranges (1 = at the limit).
- `perception.png`, every run: the same channels as the pilots perceive them (the vestibular
  model, app/report/perception.py), aircraft against cell, with the perception threshold around
  the aircraft's trace and the gross false cues shaded.
- `fig6_lateral_step.png` (scenario `lateral_step`, the paper's Fig. 6): the reference specific
  force step, the washout's reference and the robot's response.
- `fig7_dive.png` (scenario `dive`, Fig. 7): the aircraft's specific force and the cell attitude;
  `write_comparison_figure` draws several runs of one scenario into one, e.g. the dive with and
  without negative-G compensation.
- `fig8_overhead.png` (scenario `overhead`, Fig. 8): aircraft and cell roll, aircraft and
  delivered specific force.
- `planners_<scenario>.png`, for an `ls` and an `mpc` run of one scenario: the two planners side
  by side (app/report/planners.py).

Everything comes from the recording (`load_run`); time is the cue's `t_s`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from app.report.metrics import cell_roll_pitch_tilt_deg, cue_channels, gross_false_cues  # noqa: E402
from app.report.perception import CHANNELS, THRESHOLDS, VestibularModel  # noqa: E402
from app.report.planners import planner_kind, write_planners_figure  # noqa: E402
from app.report.run_data import RunData, load_run  # noqa: E402
from app.robot import Limits, load_robot  # noqa: E402

DPI = 110
AIRCRAFT, REFERENCE, DELIVERED = "tab:blue", "tab:green", "tab:red"
AXES = ("x", "y", "z")


def _time(run: RunData, series_name: str) -> np.ndarray:
    """Simulation time of a series' ticks, s (t = tick · ΔT from the cue's clock)."""
    series = getattr(run, series_name)
    cue = run.cue
    t0 = cue["t_s"][0] - cue.tick[0] * run.sample_time_s if len(cue) else 0.0
    return t0 + series.tick * run.sample_time_s


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _finish(ax: plt.Axes, ylabel: str, title: str | None = None) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)


def overview_figure(run: RunData, limits: Limits, title: str) -> Figure:
    """Cues against delivery (rows 1–2) and joint usage against limits (row 3)."""
    fig, axes = plt.subplots(3, 3, figsize=(14, 9), sharex=True)
    tc, tr, ts = _time(run, "cue"), _time(run, "reference"), _time(run, "state")
    for i, axis in enumerate(AXES):
        ax = axes[0, i]
        ax.plot(tc, run.cue["f_A"][:, i], color=AIRCRAFT, label=f"aircraft $f_{{A,{axis}}}$")
        ax.plot(
            tr,
            run.reference["f_H"][:, i],
            color=REFERENCE,
            lw=0.8,
            label=f"washout reference $f_{{H,{axis}}}$",
        )
        ax.plot(
            ts, run.state["f_H"][:, i], color=DELIVERED, lw=0.8, label=f"head IMU $f_{{H,{axis}}}$"
        )
        _finish(ax, f"$f_{axis}$ (m/s²)", f"specific force, {axis}")
        ax = axes[1, i]
        ax.plot(
            tc,
            np.degrees(run.cue["omega_A"][:, i]),
            color=AIRCRAFT,
            label=f"aircraft $\\omega_{{A,{axis}}}$",
        )
        ax.plot(
            ts,
            np.degrees(run.state["omega_H"][:, i]),
            color=DELIVERED,
            lw=0.8,
            label=f"head IMU $\\omega_{{H,{axis}}}$",
        )
        _finish(ax, f"$\\omega_{axis}$ (°/s)", f"angular velocity, {axis}")
    usage = (
        (
            "position",
            2 * (run.state["q"] - limits.q_min) / (limits.q_max - limits.q_min) - 1,
            "position in range (−1 … 1)",
        ),
        ("speed", run.state["qd"] / limits.qd_max, "$\\dot q / \\dot q_{max}$"),
        ("torque", run.state["tau"] / limits.tau_max, "$\\tau / \\tau_{max}$"),
    )
    names = ["axis 1 (linear)", *(f"A{j}" for j in range(1, 7))]
    for ax, (label, values, ylabel) in zip(axes[2], usage, strict=True):
        for j in range(values.shape[1]):
            ax.plot(ts, values[:, j], lw=0.8, label=names[j])
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.axhline(-1.0, color="k", ls="--", lw=0.8)
        ax.set_xlabel("time (s)")
        _finish(ax, ylabel, f"joint {label} against its limit")
    fig.suptitle(f"{title}: cues and joint usage")
    return fig


def perception_figure(run: RunData, title: str) -> Figure:
    """Perceived specific force (row 1) and angular velocity (row 2), aircraft against cell."""
    ticks, aircraft, delivered = cue_channels(run)
    dt = run.sample_time_s
    fig, axes = plt.subplots(2, 3, figsize=(14, 7), sharex=True)
    if len(ticks) < 2 or dt <= 0.0:
        return fig
    p_a, p_d = VestibularModel(dt).perceive_pair(aircraft, delivered)
    t = ticks * dt
    gross = gross_false_cues(run, ticks, aircraft, delivered)
    for i, (name, threshold) in enumerate(zip(CHANNELS, THRESHOLDS, strict=True)):
        ax = axes[i // 3, i % 3]
        scale, unit = (1.0, "m/s²") if i < 3 else (np.degrees(1.0), "°/s")
        a, d = p_a[:, i] * scale, p_d[:, i] * scale
        ax.fill_between(t, a - threshold * scale, a + threshold * scale, color=AIRCRAFT,
                        alpha=0.15, lw=0, label="± threshold")  # fmt: skip
        ax.plot(t, a, color=AIRCRAFT, lw=0.9, label="aircraft, perceived")
        ax.plot(t, d, color=DELIVERED, lw=0.8, label="cell, perceived")
        for start, end in gross:
            ax.axvspan(t[start], t[end - 1], color="k", alpha=0.12, lw=0)
        _finish(ax, f"{name} ({unit})", f"perceived {name}")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(f"{title}: perceived cues (gross false cues shaded)")
    return fig


def lateral_step_figure(run: RunData) -> Figure:
    """Fig. 6: reference specific force f_y, the washout reference and the robot's response."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    tc, tr, ts = _time(run, "cue"), _time(run, "reference"), _time(run, "state")
    ax = axes[0]
    ax.plot(tc, run.cue["f_A"][:, 1], color=AIRCRAFT, label="reference (aircraft) $f_{A,y}$")
    ax.plot(tr, run.reference["f_H"][:, 1], color=REFERENCE, label="washout reference $f_{H,y}$")
    ax.plot(ts, run.state["f_H"][:, 1], color=DELIVERED, lw=0.8, label="robot: head IMU $f_{H,y}$")
    _finish(ax, "$f_y$ (m/s²)", "lateral specific force")
    ax = axes[1]
    y0 = run.reference["p_WH"][0, 1]
    ax.plot(
        tr,
        1000 * (run.reference["p_WH"][:, 1] - y0),
        color=REFERENCE,
        label="washout reference $y_{WH}$",
    )
    ax.plot(
        ts,
        1000 * (run.state["p_WH"][:, 1] - y0),
        color=DELIVERED,
        lw=0.8,
        label="robot head $y_{WH}$",
    )
    _finish(ax, "head position y (mm)", "lateral head displacement from neutral")
    ax = axes[2]
    ax.plot(
        tr,
        cell_roll_pitch_tilt_deg(run.reference["q_WH"])[0],
        color=REFERENCE,
        label="washout reference",
    )
    ax.plot(
        ts,
        cell_roll_pitch_tilt_deg(run.state["q_WH"])[0],
        color=DELIVERED,
        lw=0.8,
        label="robot head",
    )
    ax.set_xlabel("time (s)")
    _finish(ax, "cell roll (°)", "tilt coordination: cell roll")
    fig.suptitle("Fig. 6: lateral specific-force step")
    return fig


def overhead_figure(run: RunData) -> Figure:
    """Fig. 8: aircraft and cell roll; aircraft and delivered specific force (y, z)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    tc, ts = _time(run, "cue"), _time(run, "state")
    ax = axes[0]
    ax.plot(tc, np.degrees(run.cue["euler_rad"][:, 0]), color=AIRCRAFT, label="aircraft roll φ")
    ax.plot(
        ts,
        cell_roll_pitch_tilt_deg(run.state["q_WH"])[0],
        color=DELIVERED,
        label="cell roll (head, ZYX)",
    )
    _finish(ax, "roll (°)", "roll angle")
    for ax, i in ((axes[1], 2), (axes[2], 1)):
        axis = AXES[i]
        ax.plot(tc, run.cue["f_A"][:, i], color=AIRCRAFT, label=f"aircraft $f_{{A,{axis}}}$")
        ax.plot(
            ts,
            run.state["f_H"][:, i],
            color=DELIVERED,
            lw=0.8,
            label=f"delivered (head IMU) $f_{{H,{axis}}}$",
        )
        ax.axhline(0.0, color="k", lw=0.5)
        _finish(ax, f"$f_{axis}$ (m/s²)", f"specific force, {axis}")
    axes[2].set_xlabel("time (s)")
    fig.suptitle("Fig. 8: overhead flight")
    return fig


def comparison_figure(runs: Sequence[RunData], labels: Sequence[str], title: str) -> Figure:
    """Fig. 7 layout for runs of one scenario: the aircraft's specific force (x, z, of the first
    run: the cue does not depend on the washout) and each run's cell roll and pitch."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    first = runs[0]
    tc = _time(first, "cue")
    ax = axes[0]
    ax.plot(tc, first.cue["f_A"][:, 0], label="aircraft $f_{A,x}$")
    ax.plot(tc, first.cue["f_A"][:, 2], label="aircraft $f_{A,z}$")
    ax.axhline(0.0, color="k", lw=0.5)
    _finish(ax, "specific force (m/s²)", "aircraft specific force")
    for run, label in zip(runs, labels, strict=True):
        roll, pitch, _ = cell_roll_pitch_tilt_deg(run.state["q_WH"])
        ts = _time(run, "state")
        axes[1].plot(ts, roll, label=label)
        axes[2].plot(ts, pitch, label=label)
    _finish(axes[1], "cell roll (°)", "cell roll (head, ZYX)")
    _finish(axes[2], "cell pitch (°)", "cell pitch (head, ZYX)")
    axes[2].set_xlabel("time (s)")
    fig.suptitle(title)
    return fig


def _scenario_name(run_dir: Path) -> str:
    metrics = run_dir / "metrics.json"
    if metrics.is_file():
        return str(json.loads(metrics.read_text()).get("scenario", run_dir.name))
    return run_dir.name


def _label(run_dir: Path) -> str:
    """A run's legend label: metrics.json `label` if present, else the directory's name."""
    metrics = run_dir / "metrics.json"
    data = json.loads(metrics.read_text()) if metrics.is_file() else {}
    return str(data.get("label", run_dir.name))


SCENARIO_FIGURES: dict[str, tuple[str, Callable[[RunData], Figure]]] = {
    "lateral_step": ("fig6_lateral_step.png", lateral_step_figure),
    "overhead": ("fig8_overhead.png", overhead_figure),
    "dive": ("fig7_dive.png", lambda run: comparison_figure([run], ["this run"], "Fig. 7: dive")),
}
"""Scenario name → (file name, figure of one run) of the paper's figures."""


def write_run_figures(run_dir: Path, out: Path | None = None) -> list[Path]:
    """Write the figures of one run (overview, and the paper's figure of its scenario) as PNG
    into `out` (default: `run_dir`); return their paths."""
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir
    out.mkdir(parents=True, exist_ok=True)
    run = load_run(run_dir)
    name = _scenario_name(run_dir)
    paths = [
        _save(overview_figure(run, load_robot().limits, name), out / "overview.png"),
        _save(perception_figure(run, name), out / "perception.png"),
    ]
    if name in SCENARIO_FIGURES:
        file_name, make = SCENARIO_FIGURES[name]
        paths.append(_save(make(run), out / file_name))
    return paths


def write_comparison_figure(
    run_dirs: Sequence[Path], out: Path, labels: Sequence[str] | None = None
) -> Path:
    """Fig. 7 layout of several runs of one scenario into `out/compare_<scenario>.png`; labels
    default to each run's metrics.json `label` or directory name."""
    run_dirs = [Path(d) for d in run_dirs]
    labels = list(labels) if labels is not None else [_label(d) for d in run_dirs]
    name = _scenario_name(run_dirs[0])
    title = "Fig. 7: dive, cell attitude" if name == "dive" else f"{name}: comparison"
    out.mkdir(parents=True, exist_ok=True)
    fig = comparison_figure([load_run(d) for d in run_dirs], labels, title)
    return _save(fig, out / f"compare_{name}.png")


def write_report(run_dirs: Sequence[Path], out: Path | None = None) -> list[Path]:
    """`rms report RUN_DIR [RUN_DIR ...] [--out DIR]`: each run's figures (into its directory,
    or `out/<run dir name>/`), and a comparison figure of every scenario given by more than one
    run (into `out`, or the first such run's directory)."""
    run_dirs = [Path(d) for d in run_dirs]
    paths: list[Path] = []
    for d in run_dirs:
        paths += write_run_figures(d, None if out is None else Path(out) / d.name)
    by_scenario: dict[str, list[Path]] = {}
    for d in run_dirs:
        by_scenario.setdefault(_scenario_name(d), []).append(d)
    for name, dirs in by_scenario.items():
        if len(dirs) > 1:
            paths.append(write_comparison_figure(dirs, Path(out) if out else dirs[0]))
            by_kind = {planner_kind(run): run for run in map(load_run, dirs)}
            if len(by_kind) == 2:  # an ls and an mpc run: the planners side by side
                runs = {kind: by_kind[kind] for kind in ("ls", "mpc")}
                target = Path(out) if out else dirs[0]
                paths.append(write_planners_figure(runs, load_robot().limits, name, target))
    return paths
