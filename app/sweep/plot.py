"""`sweep.png`: the objective against each parameter the sweep varied; with two objectives a
Pareto plot first (second objective against the first, the front of the feasible trials drawn).

Markers: feasible trials (dots), trials with limit violations (orange crosses), trials that did
not complete but have a value (red crosses), the best trial (a star). Trials without a value
(they did not start or crashed) cannot be placed; their number is in the panel's title. Listed
values that are not numbers (booleans, strings) are placed at 0, 1, … and labelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from app.sweep.config import Sweep
from app.sweep.results import TrialRow, best, pareto_front

if TYPE_CHECKING:
    from matplotlib.axes import Axes

PANEL_IN = (4.6, 3.6)
"""Width and height of one panel, inches."""
COLUMNS = 3


def sweep_plot(sweep: Sweep, rows: list[TrialRow], path: Path) -> Path:
    from matplotlib.ticker import FormatStrFormatter

    from app.report.figures import plt  # the Agg backend, set once there

    keys = sweep.config.objective
    varied = [k for k, p in sweep.config.parameters.items() if not p.fixed]
    panels = (len(keys) == 2) + len(varied)
    columns = max(1, min(COLUMNS, panels))
    lines = max(1, math.ceil(panels / columns))
    fig, axes = plt.subplots(
        lines,
        columns,
        figsize=(PANEL_IN[0] * columns, PANEL_IN[1] * lines),
        squeeze=False,
    )
    flat = list(axes.flat)
    for ax in flat[panels:]:
        ax.set_visible(False)
    top = best(rows)
    if len(keys) == 2:
        ax = flat.pop(0)
        _scatter(ax, rows, top, lambda r: r.objectives[0], lambda r: r.objectives[1])
        front = pareto_front(rows)
        ax.step([r.objectives[0] for r in front], [r.objectives[1] for r in front], "g-",
                where="post", lw=1, alpha=0.6, label="Pareto front")  # fmt: skip
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        ax.set_title(_title("Pareto plot", rows))
        ax.legend(fontsize=7)
    for ax, key in zip(flat, varied, strict=False):
        parameter = sweep.config.parameters[key]
        values = parameter.values
        labels = values if values and not all(_number(v) for v in values) else None
        _scatter(ax, rows, top, _position(key, labels), lambda r: r.objectives[0])
        if labels:
            ax.set_xticks(range(len(labels)), [str(v) for v in labels])
        if parameter.log:
            ax.set_xscale("log")
            for axis in (ax.xaxis.set_major_formatter, ax.xaxis.set_minor_formatter):
                axis(FormatStrFormatter("%g"))
        ax.set_xlabel(key)
        ax.set_ylabel(keys[0])
        ax.set_title(_title(key, rows))
        ax.legend(fontsize=7)
    fig.suptitle(f"{sweep.path}: {len(rows)} trials ({sweep.config.search.method})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _position(key: str, labels: list | None) -> Callable[[TrialRow], float]:
    """Where a trial goes along a parameter's axis: its value, or its label's place."""
    if labels is None:
        return lambda r: r.values[key]
    return lambda r: labels.index(r.values[key])


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _placed(r: TrialRow) -> bool:
    return all(math.isfinite(v) for v in r.objectives)


def _scatter(
    ax: Axes,
    rows: list[TrialRow],
    top: TrialRow | None,
    x: Callable[[TrialRow], float],
    y: Callable[[TrialRow], float],
) -> None:
    """Each group of trials at (x(row), y(row)), the best as a star."""
    groups = (
        ("feasible", "o", "C0", lambda r: r.feasible),
        ("limit violations", "x", "C1", lambda r: r.completed and r.limit_violations > 0),
        ("did not complete", "x", "C3", lambda r: not r.completed),
    )
    for label, marker, color, member in groups:
        chosen = [r for r in rows if _placed(r) and member(r)]
        if chosen:
            ax.plot([x(r) for r in chosen], [y(r) for r in chosen], marker, color=color,
                    ls="none", ms=5, label=f"{label} ({len(chosen)})")  # fmt: skip
    if top is not None:
        ax.plot([x(top)], [y(top)], "*", color="C2", ms=14, ls="none",
                label=f"best (trial {top.index})")  # fmt: skip
    ax.grid(True, alpha=0.3)
    ax.ticklabel_format(useOffset=False)  # the values themselves, not an offset from them


def _title(text: str, rows: list[TrialRow]) -> str:
    missing = sum(not _placed(r) for r in rows)
    return f"{text} ({missing} trials without a value)" if missing else text
