"""Flight-path pictures of the aerobatic figures (docs/flight.md), from the flight core alone.

Each scenario is flown by JSBSim and the maneuver autopilot (no bus, no robot) and its cue's
position (`position_L`, m in L relative to the start) drawn three ways: in 3D with bars along the
wings showing the roll attitude, from the side (distance along the entry heading against
height) and from above; the figure's own segments in colour, one per phase, the energy
management and level flight around them in grey.

    .venv/bin/python -m app.report.flight_paths [NAME ...] [--out docs/figures]

writes `docs/figures/path_<name>.png` for each scenario name (default: the catalogue).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from app.flight.core import JSBSimCueSource  # noqa: E402
from app.scenario import REPO, load  # noqa: E402

CATALOGUE = (
    "loop",
    "immelmann",
    "split_s",
    "cuban_eight",
    "barrel_roll",
    "four_point_roll",
    "sequence",
)
DPI = 100
OTHER = "0.6"
WING_BARS = 30
"""Wing bars drawn over a figure's segments in the 3D view."""
WING_SHARE = 0.08
"""Half span of a wing bar, as a share of the half extent of the 3D view."""


def fly(name: str) -> tuple[np.ndarray, np.ndarray, list[str], float]:
    """Positions (n, 3) in L (m), left-wing directions (n, 3) in L, phases and the initial
    heading (rad) of a scenario's flight."""
    scenario = load(REPO / "scenarios" / f"{name}.toml")
    source = JSBSimCueSource(scenario)
    cues = [source.step() for _ in range(scenario.steps)]
    heading = math.radians(scenario.aircraft.initial.heading_deg)
    wings = np.array([_left_wing(c.q_LA) for c in cues])
    return np.array([c.position_L for c in cues]), wings, [c.phase for c in cues], heading


def _left_wing(q_LA: np.ndarray) -> np.ndarray:
    """A's y axis (the left wing) in L: the second column of the rotation of q_LA [w, x, y, z]."""
    w, x, y, z = q_LA
    return np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)])


def to_figure_axes(vectors_L: np.ndarray, heading_rad: float) -> np.ndarray:
    """(n, 3) vectors in L (x north, y west, z up) as (along the entry heading, to its right,
    up)."""
    north, west, up = vectors_L[:, 0], vectors_L[:, 1], vectors_L[:, 2]
    along = north * math.cos(heading_rad) - west * math.sin(heading_rad)
    right = -north * math.sin(heading_rad) - west * math.cos(heading_rad)
    return np.column_stack([along, right, up])


def runs(phases: list[str]) -> list[tuple[str, int, int]]:
    """(phase, start, end) of each run of one phase, in order."""
    out, start = [], 0
    for i in range(1, len(phases) + 1):
        if i == len(phases) or phases[i] != phases[start]:
            out.append((phases[start], start, i))
            start = i
    return out


def write_flight_path_figure(name: str, out_dir: Path) -> Path:
    position_L, wings_L, phases, heading = fly(name)
    data = to_figure_axes(position_L, heading)
    along, right, up = data.T
    fig = plt.figure(figsize=(14.0, 4.8))
    grid = fig.add_gridspec(1, 3, width_ratios=(1.5, 1.0, 1.0))
    ax3 = fig.add_subplot(grid[0], projection="3d")
    side, top = fig.add_subplot(grid[1]), fig.add_subplot(grid[2])
    colours = iter(plt.get_cmap("tab10").colors)
    seen: dict[str, tuple] = {}
    for phase, a, b in runs(phases):
        b = min(b + 1, len(phases))  # join the runs
        in_figure = ": " in phase
        if in_figure and phase not in seen:
            seen[phase] = next(colours)
        colour = seen[phase] if in_figure else OTHER
        label = phase if in_figure and phase not in {ln.get_label() for ln in side.lines} else None
        width = 2.0 if in_figure else 1.0
        ax3.plot(along[a:b], right[a:b], up[a:b], color=colour, lw=width)
        side.plot(along[a:b], up[a:b], color=colour, lw=width, label=label)
        top.plot(along[a:b], right[a:b], color=colour, lw=width)
    for ax, (x, y) in ((side, (along, up)), (top, (along, right))):
        ax.plot(x[0], y[0], "ko", ms=4)
        ax.plot(x[-1], y[-1], "ks", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("along the entry heading (m)")
    side.set_ylabel("height above the start (m)")
    side.set_title("from the side (● start, ■ end)", fontsize=9)
    top.set_ylabel("to the right of it (m)")
    top.set_title("from above", fontsize=9)
    middle, half = (data.max(0) + data.min(0)) / 2, (data.max(0) - data.min(0)).max() / 2
    _draw_wings(ax3, data, to_figure_axes(wings_L, heading), phases, WING_SHARE * half)
    ax3.set_xlim(middle[0] - half, middle[0] + half)  # one scale on every axis
    ax3.set_ylim(middle[1] - half, middle[1] + half)
    ax3.set_zlim(middle[2] - half, middle[2] + half)
    ax3.set_xlabel("along (m)", fontsize=8)
    ax3.set_ylabel("right (m)", fontsize=8)
    ax3.set_zlabel("up (m)", fontsize=8)
    ax3.tick_params(labelsize=7)
    side.legend(loc="best", fontsize=7)
    fig.suptitle(f"{name}: flight path", fontsize=11)
    fig.tight_layout()
    path = out_dir / f"path_{name}.png"
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _draw_wings(ax, points: np.ndarray, wings: np.ndarray, phases: list[str], half_span: float):
    """Short bars across the path along the wings, WING_BARS of them over the figure: the roll
    attitude (left wing end marked)."""
    flown = np.flatnonzero([": " in p for p in phases])
    if not len(flown):
        return
    for i in flown[:: max(1, len(flown) // WING_BARS)]:
        tip, root = points[i] + half_span * wings[i], points[i] - half_span * wings[i]
        ax.plot(*np.column_stack([root, tip]), color="k", lw=0.9)
        ax.plot(*tip, "k.", ms=2)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("names", nargs="*", default=list(CATALOGUE), help="scenario names")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "figures")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.names:
        print(write_flight_path_figure(name, args.out))


if __name__ == "__main__":
    main()
