"""The two planners side by side: `planners_<scenario>.png` of a run with `planner.kind = "ls"`
and one with `"mpc"` of the same scenario (`rms report RUN_LS RUN_MPC`).

Two columns, one per run; rows: the specific force the aircraft's pilot feels against the one the
head IMU delivered, the same two perceived (app/report/perception.py), the angular velocities and
their perceived versions, and each joint's use of its speed range. Each panel's title gives the
perceived RMS error per channel in perception thresholds (the figures `metrics.json` reports), so
the two columns read against each other. Everything comes from the recordings.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from app.report.metrics import cue_channels  # noqa: E402
from app.report.perception import THRESHOLDS, VestibularModel  # noqa: E402
from app.report.run_data import RunData  # noqa: E402
from app.robot import Limits  # noqa: E402

COLORS = ("tab:red", "tab:green", "tab:blue")
JOINTS = ("axis 1 (linear)", "A1", "A2", "A3", "A4", "A5", "A6")


def planner_kind(run: RunData) -> str:
    """'mpc' if the run had the MPC's plans or stats, else 'ls'."""
    return "mpc" if run.plans or "mpc" in run.stats else "ls"


def planners_figure(runs: dict[str, RunData], limits: Limits, title: str) -> Figure:
    """`runs`: {'ls': …, 'mpc': …}, two runs of one scenario (module docstring)."""
    fig, axes = plt.subplots(5, 2, figsize=(14, 15), sharex=True, sharey="row")
    for col, (kind, run) in enumerate(runs.items()):
        ticks, aircraft, delivered = cue_channels(run)
        t = ticks * run.sample_time_s
        p_a, p_d = VestibularModel(run.sample_time_s).perceive_pair(aircraft, delivered)
        error = np.sqrt(np.mean((p_d - p_a) ** 2, axis=0)) / np.array(THRESHOLDS)
        rows = (
            (aircraft, delivered, slice(0, 3), 1.0, "specific force (m/s²)", "f"),
            (p_a, p_d, slice(0, 3), 1.0, "perceived specific force (m/s²)", "f"),
            (aircraft, delivered, slice(3, 6), np.degrees(1.0), "angular velocity (°/s)", "ω"),
            (p_a, p_d, slice(3, 6), np.degrees(1.0), "perceived angular velocity (°/s)", "ω"),
        )
        for row, (a, d, part, unit, ylabel, symbol) in enumerate(rows):
            ax = axes[row, col]
            for i, axis in enumerate("xyz"):
                c = part.start + i
                ax.plot(t, unit * a[:, c], color=COLORS[i], lw=1.4, alpha=0.45,
                        label=f"aircraft {symbol}$_{axis}$")  # fmt: skip
                ax.plot(t, unit * d[:, c], color=COLORS[i], lw=0.8,
                        label=f"cell {symbol}$_{axis}$")  # fmt: skip
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=6, ncol=3)
            if row in (1, 3):
                scores = ", ".join(f"{'xyz'[i]} {error[part.start + i]:.1f}" for i in range(3))
                ax.set_title(f"{kind}: perceived RMS error / threshold: {scores}", fontsize=9)
            else:
                ax.set_title(f"{kind}: {ylabel.split(' (')[0]}", fontsize=9)
        ax = axes[4, col]
        ts = run.state.tick * run.sample_time_s
        for j, name in enumerate(JOINTS):
            ax.plot(ts, np.abs(run.state["qd"][:, j]) / limits.qd_max[j], lw=0.8, label=name)
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_ylabel("$|\\dot q| / \\dot q_{max}$")
        ax.set_xlabel("time (s)")
        ax.set_title(f"{kind}: joint speed against its limit", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=6, ncol=4)
    fig.suptitle(f"{title}: washout + per-tick planner (ls) and predictive planner (mpc)")
    return fig


def write_planners_figure(runs: dict[str, RunData], limits: Limits, name: str, out: Path) -> Path:
    """Draw `planners_figure` into `out/planners_<name>.png`."""
    fig = planners_figure(runs, limits, name)
    fig.tight_layout()
    path = out / f"planners_{name}.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
