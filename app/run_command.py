"""`rms run SCENARIO`: the run as a user sees it — live terminal view, viewer, summary, outputs."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from app import messages as m
from app.cli import UsageError
from app.report.metrics import compute_metrics
from app.report.run_data import RunData, load_run
from app.robot import load_robot
from app.runtime import SERVICES, RunOptions, RunResult, StartupError, free_port, run_scenario
from app.scenario import Scenario, load

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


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
        result = _run_with_progress(scenario, options, console)
    except StartupError as err:
        print(f"rms: {args.scenario}: refused to start: {err}", file=sys.stderr)
        return EXIT_USAGE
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


def service_names(text: str, where: str, alone: tuple[str, ...] = ()) -> tuple[str, ...]:
    """The services a comma-separated list names, each once, or a UsageError naming `where`
    (`alone`: other names `where` takes on their own, for the error's list)."""
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in SERVICES]
    twice = sorted({n for n in names if names.count(n) > 1})
    if unknown or twice or not names:
        wrong = (
            f"named twice: {', '.join(twice)}"
            if twice and not unknown
            else f"unknown service {', '.join(unknown) or '(none given)'}"
        )
        allowed = ", ".join(SERVICES) + "".join(f"; or {n} alone" for n in alone)
        raise UsageError(f"{where} {text!r}: {wrong} (allowed: {allowed})")
    return names


def run_metrics(
    result: RunResult, scenario: str, overrides: Sequence[str] = (), run: RunData | None = None
) -> dict:
    """`metrics.json` of a finished run: computed from its recording (`run`, if the caller has
    already loaded it), plus how it was made and how it ended."""
    run = load_run(result.recording) if run is None else run
    metrics = compute_metrics(run, load_robot().limits, scenario, result.wall_time_s)
    metrics.update(run_labels(scenario, overrides))
    metrics.update(completed=result.completed, safe_stop=result.safe_stop)
    return metrics


def run_labels(scenario: str, overrides: Sequence[str]) -> dict:
    """What metrics.json says about how the run was made: its overrides, and a legend label."""
    return {
        "overrides": list(overrides),
        "label": f"{scenario} ({', '.join(overrides)})" if overrides else scenario,
    }


def _write_figures(out: Path) -> None:
    from app.report.figures import write_run_figures

    write_run_figures(out)


def _run_with_progress(scenario: Scenario, options: RunOptions, console: Console) -> RunResult:
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[sim]:>7.2f} s / {task.total:.0f} s"),
        TextColumn("×{task.fields[speed]:5.1f}"),
        TextColumn("{task.fields[phase]}"),
        TextColumn("[yellow]{task.fields[status]}"),
        TimeElapsedColumn(),
    )
    with Progress(
        *columns,
        console=console,
        transient=False,
        disable=not console.is_terminal and "pytest" in sys.modules,
    ) as progress:
        task = progress.add_task(
            scenario.name, total=scenario.duration_s, sim=0.0, speed=0.0, phase="", status=""
        )
        t0 = time.perf_counter()
        last = [0.0]

        def on_progress(msg: m.Header) -> None:
            now = time.perf_counter()
            if isinstance(msg, m.Cue):
                progress.update(task, phase=msg.phase)
            elif isinstance(msg, m.Command) and msg.status is not m.PlannerStatus.TRACKING:
                progress.update(task, status=str(msg.status))
            elif isinstance(msg, m.PlantState) and now - last[0] > 0.1:
                last[0] = now
                progress.update(
                    task, completed=msg.t_s, sim=msg.t_s, speed=msg.t_s / max(now - t0, 1e-9)
                )

        options.on_progress = on_progress
        result = run_scenario(scenario, options)
        progress.update(task, completed=scenario.duration_s if result.completed else None)
    return result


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
        ("perceived error (total_error)", f"{metrics['perception']['total_error']:.2f}"),
        ("gross false cues", _gross(metrics["fidelity"]["gross_false_cues"])),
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


def _gross(block: dict) -> str:
    return f"{block['count']} ({block['total_s']:.2f} s, longest {block['longest_s']:.2f} s)"


def _counts(block: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in block.items())
