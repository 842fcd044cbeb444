"""One trial, on whichever worker the executor picked: a process of its own that runs it.

`run_trial` is the job the executor runs. It starts `python -m app.sweep.run` (app/sweep/run.py),
hands it the trial on standard input and waits: every trial gets a fresh interpreter, and a
trial that crashes (a segmentation fault, an exception, a refused start) is an exit status and a
log, recorded in the table, never a lost worker or a dropped row; one still running after the
sweep's `timeout_s` is killed and recorded as timed out. The child writes each run's
`run.mcap` and `metrics.json` and the trial's `trial.json` into the run directory, its output
into `trial.log`. Only this module's light imports load in the worker; the child imports the
pipeline.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from app.interrupt import launched_environment

RESULT_FILE = "trial.json"
LOG_FILE = "trial.log"


@dataclass(frozen=True)
class TrialSpec:
    """What a worker needs for one trial (no file of the sweep's machine: the scenarios come
    parsed)."""

    index: int
    overrides: tuple[str, ...]
    """`KEY=VALUE` of every parameter, applied to each scenario."""
    scenarios: tuple[tuple[str, dict[str, Any]], ...]
    """(path as the user wrote it, parsed TOML) of each scenario."""
    run_dir: str
    """Absolute; one subdirectory per scenario when there are several."""
    timeout_s: float | None = None
    """Wall time after which the trial's process is killed (None: no limit), s."""


@dataclass(frozen=True)
class RunOutcome:
    """One scenario's run in a trial."""

    scenario: str
    run_dir: str
    metrics: dict[str, Any] | None
    """Its metrics.json; None when the run did not start."""
    error: str = ""
    """Why it did not complete ('' when it did)."""


@dataclass(frozen=True)
class TrialOutcome:
    index: int
    runs: tuple[RunOutcome, ...]
    wall_time_s: float
    """The whole trial: the child's start, every run, its metrics."""
    host: str
    error: str = ""
    """Why the trial's process failed ('' when it ended normally)."""


def run_trial(spec: TrialSpec) -> TrialOutcome:
    """Run the trial in a process of its own and collect what it wrote (module docstring)."""
    out = Path(spec.run_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = out / RESULT_FILE
    result.unlink(missing_ok=True)
    t0 = time.perf_counter()
    with open(out / LOG_FILE, "wb") as log:
        try:
            code = subprocess.run(
                [sys.executable, "-m", "app.sweep.run"],
                input=json.dumps(asdict(spec)).encode(),
                stdout=log,
                stderr=subprocess.STDOUT,
                timeout=spec.timeout_s,
                check=False,
                env={**os.environ, **launched_environment()},  # ends with this worker
            ).returncode
        except subprocess.TimeoutExpired:  # the child is killed
            code = None
    wall = time.perf_counter() - t0
    host = socket.gethostname()
    if code == 0 and result.is_file():
        runs = tuple(RunOutcome(**run) for run in json.loads(result.read_text()))
        return TrialOutcome(spec.index, runs, wall, host)
    if code is None:
        error = f"timed out after {spec.timeout_s:g} s (killed)"
    else:
        lines = (out / LOG_FILE).read_text(errors="replace").strip().splitlines()
        error = f"trial process: exit status {code}: {lines[-1] if lines else 'no output'}"
    return TrialOutcome(spec.index, (), wall, host, error)
