"""`rms run SCENARIO`: the run as a user sees it — live terminal view, viewer, summary, outputs."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from app import messages as m
from app.errors import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, StartupError, UsageError
from app.report.metrics import run_metrics
from app.runtime import (
    SERVICES,
    RunMonitor,
    RunOptions,
    RunResult,
    free_port,
    run_scenario,
    service_names,
)
from app.scenario import Scenario, load


def run_command(args: argparse.Namespace) -> int:
    scenario = load(args.scenario, args.overrides)
    local = _local_services(args.only)
    console = Console(stderr=True)
    viewer = None
    if not args.headless:
        viewer, url, endpoint = _start_viewer(args)
        scenario = scenario.model_copy(
            update={
                "bus": scenario.bus.model_copy(
                    update={"connect": [*scenario.bus.connect, endpoint]}
                )
            }
        )
        console.print(f"viewer: [bold]{url}[/bold]")
    realtime = args.realtime or not args.headless
    options = RunOptions(
        realtime=realtime,
        layout=args.layout,
        out_dir=args.out,
        overrides=tuple(args.overrides),
        scenario_path=Path(args.scenario),
        local=local,
    )
    try:
        with ProgressMonitor(console, scenario) as monitor:
            result = run_scenario(scenario, options, monitor)
    except StartupError as err:
        print(f"rms: {args.scenario}: refused to start: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BaseException:
        _stop(viewer)
        raise
    metrics = run_metrics(result, scenario.name, args.overrides)
    if args.out is not None:
        (args.out / "metrics.json").write_text(json.dumps(metrics, indent=2))
        _write_figures(args.out)
    _print_summary(console, scenario, result, metrics)
    if viewer is not None and sys.stdin.isatty():
        console.print(f"the viewer stays at [bold]{url}[/bold]; Ctrl-C to quit")
        try:
            viewer.wait()
        except KeyboardInterrupt:
            pass
    _stop(viewer)
    if result.failures or not result.completed:
        for failure in result.failures:
            print(f"rms: {failure}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _start_viewer(args: argparse.Namespace) -> tuple[subprocess.Popen, str, str]:
    """The live viewer as a process of its own (`rms service viewer`): (process, URL, the Zenoh
    endpoint it listens on for the run to connect to)."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    cmd = [sys.executable, "-m", "app", "service", "viewer", str(args.scenario), "--listen",
           endpoint, "--port", str(args.port), "--parent-pid", str(os.getpid()),
           *(a for o in args.overrides for a in ("--set", o))]  # fmt: skip
    if args.allow_controls:
        cmd.append("--allow-controls")
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    said = []
    for line in proc.stdout:
        said.append(line.rstrip())
        if line.startswith("viewer: "):
            threading.Thread(target=proc.stdout.read, daemon=True).start()  # keep the pipe open
            return proc, line.removeprefix("viewer: ").strip(), endpoint
    proc.wait()
    raise UsageError(f"rms run: the viewer did not start: {' / '.join(said[-3:])}")


def _stop(viewer: subprocess.Popen | None) -> None:
    if viewer is not None and viewer.poll() is None:
        viewer.terminate()
        try:
            viewer.wait(timeout=5)
        except subprocess.TimeoutExpired:
            viewer.kill()


def _local_services(only: str | None) -> tuple[str, ...]:
    return SERVICES if only is None else service_names(only, "rms run --only")


def _write_figures(out: Path) -> None:
    from app.report.figures import write_run_figures

    write_run_figures(out)


class ProgressMonitor(RunMonitor):
    """The run in the terminal: a progress bar with simulated time, speed factor, maneuver phase
    and planner status (hidden when the output is no terminal, as under pytest)."""

    def __init__(self, console: Console, scenario: Scenario) -> None:
        columns = (
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[sim]:>7.2f} s / {task.total:.0f} s"),
            TextColumn("×{task.fields[speed]:5.1f}"),
            TextColumn("{task.fields[phase]}"),
            TextColumn("[yellow]{task.fields[status]}"),
            TimeElapsedColumn(),
        )
        hidden = not console.is_terminal and "pytest" in sys.modules
        self.progress = Progress(*columns, console=console, transient=False, disable=hidden)
        self.task = self.progress.add_task(
            scenario.name, total=scenario.duration_s, sim=0.0, speed=0.0, phase="", status=""
        )
        self.duration_s = scenario.duration_s
        self._t0 = time.perf_counter()
        self._last = 0.0

    def __enter__(self) -> ProgressMonitor:
        self.progress.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self.progress.stop()

    def seen(self, msg: m.Header) -> None:
        now = time.perf_counter()
        if isinstance(msg, m.Cue):
            self.progress.update(self.task, phase=msg.phase)
        elif isinstance(msg, m.Command) and msg.status is not m.PlannerStatus.TRACKING:
            self.progress.update(self.task, status=str(msg.status))
        elif isinstance(msg, m.PlantState) and now - self._last > 0.1:
            self._last = now
            speed = msg.t_s / max(now - self._t0, 1e-9)
            self.progress.update(self.task, completed=msg.t_s, sim=msg.t_s, speed=speed)

    def finished(self, result: RunResult) -> None:
        self.progress.update(self.task, completed=self.duration_s if result.completed else None)


def _print_summary(console: Console, scenario: Scenario, result: RunResult, metrics: dict) -> None:
    table = Table(
        title=f"{scenario.name}: {'completed' if result.completed else 'FAILED'}"
        f"{' (safe stop)' if result.safe_stop else ''}"
    )
    table.add_column("figure")
    table.add_column("value", justify="right")
    lv = metrics["limit_violations"]
    bus, solver = metrics["bus"], metrics["solver"]
    rows = [
        (
            "simulated / wall time",
            f"{metrics['steps'] * metrics['sample_time_s']:.1f} s / "
            f"{metrics['wall_time_s']:.1f} s (×{metrics['speed_factor']:.1f})",
        ),
        ("limit violations planner", _counts(lv["planner"])),
        ("limit violations plant", _counts(lv["plant"])),
        ("specific force RMS error", f"{metrics['cue']['specific_force_rms_error_mps2']:.3f} m/s²"),
        (
            "angular velocity RMS error",
            f"{metrics['cue']['angular_velocity_rms_error_rad_s']:.3f} rad/s",
        ),
        (
            "head tracking RMS error",
            f"{metrics['tracking']['position_rms_error_m'] * 1000:.1f} mm, "
            f"{metrics['tracking']['orientation_rms_error_rad']:.3f} rad",
        ),
        (
            "cell max roll / pitch / tilt",
            "{max_abs_roll_deg:.0f}° / {max_abs_pitch_deg:.0f}° / {max_tilt_deg:.0f}°".format(
                **metrics["cell"]
            ),
        ),
        (
            "solve time median / p99",
            f"{solver['solve_time_us']['median']:.0f} / {solver['solve_time_us']['p99']:.0f} µs",
        ),
        (
            "infeasible / safe-stop steps",
            f"{solver['infeasible_steps']} / {solver['safe_stop_steps']}",
        ),
        (
            "dropped messages / deadline misses",
            f"{bus['dropped_messages']} / {bus['deadline_misses']}",
        ),
        (
            "bus hop median / p99",
            f"{bus['latency_us']['median']:.0f} / {bus['latency_us']['p99']:.0f} µs",
        ),
        ("recording", str(result.recording)),
    ]
    for row in rows:
        table.add_row(*row)
    console.print(table)


def _counts(block: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in block.items())
