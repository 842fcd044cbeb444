"""The MPC's live predictions (docs/planner.md#predictions) against holding the newest cue, the
per-tick chain and the oracle, on pilot flights from stick files, on scripted flights and on
recorded FGNetFDM streams; and the MPC with its default prediction in real time and headless.

Parts (`--parts`, all by default):

- `pilot`: scenarios/free_flight.toml flown by each stick file of `--sticks` (scenarios/sticks/),
  bus-free (app/chain.py: the headless lockstep run, tick for tick), with `planner.kind = "ls"`,
  the MPC with `preview = "constant"`, with its default ('auto': 'flown') and, for the price of
  not knowing the future, with the oracle reading the stick file ahead (measured only: a run
  refuses it);
- `scripted`: the overhead, a 5 g pull held over the top, and the catalogue's figures, bus-free:
  ls, constant, 'flown' (the autopilot's present commands held, its script never read), oracle;
- `streams`: the T-38 flown by the stick files of `--stream-sticks` in JSBSim in another
  process (tests/fgnetfdm_sender.py, FlightGear's native FDM over UDP at 60 Hz) and followed
  live (scenarios/fgnetfdm.toml, real time, the default preview 'trend'); each run's recorded
  cue stream is then flown again bus-free with ls, constant and 'trend';
- `realtime`: a pilot flight from a stick file with `--headless --realtime` over the bus: the
  MPC's update (prediction included) p99 against its period, the share of ticks that followed
  the plan due, safe stops;
- `speed`: the same flight headless (lockstep over the bus): the speed factor;
- `viewer` (only when asked: it needs Chromium and playwright): the `realtime` flight with the
  viewer, `rms run … --realtime --exit`, its page open in Chromium (software WebGL) throughout.

Per flight one line: total perceived error (the mean over channels of RMS error / threshold)
and longest gross false cue of each planner, limit violations; then the figures.

    .venv/bin/python benchmarks/mpc_live.py [--parts pilot,scripted,streams,realtime,speed]
        [--sticks aggressive,rolls,...] [--workers 2] [--quick] [--set KEY=VALUE ...] [--detail]

--set: a scenario override for every flight, e.g. `planner.mpc.false_cue_weight=200`; --detail:
per planner each channel's error in thresholds, each gross false cue's start and length, the
largest commanded torque (share of τ_max) and the plant's largest distance from its command.

--quick: the first 2 s of one stick flight and of the overhead, a 3 s stream, 2 s real time.
"""

from __future__ import annotations

import dataclasses
import json
import socket
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from _common import REPO, figure, header, parser

STICKS = ("gentle", "aerobatic", "aggressive", "rolls", "steep_turns")
STREAM_STICKS = ("aggressive", "rolls")
PULL = ("aircraft.initial.airspeed_kt=450", "segments.1.kind=load_factor",
        "segments.1.load_factor=5", "segments.1.until=duration", "segments.1.throttle=1",
        "segments.1.duration_s=30", "duration_s=33")  # fmt: skip
"""The 5 g pull held over the top (tests/test_flight_aerobatics.py), from the barrel roll."""
SCRIPTED = {
    "overhead": ("overhead", ()),
    "pull": ("barrel_roll", PULL),
    **{name: (name, ()) for name in ("roll", "loop", "barrel_roll", "four_point_roll",
                                      "immelmann", "split_s", "cuban_eight", "sequence")},
}  # fmt: skip
PLANNERS = {
    "ls": ("planner.kind=ls",),
    "constant": ("planner.kind=mpc", "planner.mpc.preview=constant"),
    "default": ("planner.kind=mpc",),
    "flown": ("planner.kind=mpc", "planner.mpc.preview=flown"),
    "trend": ("planner.kind=mpc", "planner.mpc.preview=trend"),
    "oracle": ("planner.kind=mpc", "planner.mpc.preview=constant"),  # the oracle put in after
}


@dataclasses.dataclass
class Flown:
    """What one bus-free flight gave."""

    flight: str
    planner: str
    total: float
    """Total perceived error, dimensionless."""
    gross_s: float
    """Longest gross false cue, s."""
    violations: int
    """Ticks at which a joint left its position, speed or torque limit."""
    update_p99_ms: float = 0.0
    prediction_p99_ms: float = 0.0
    channels: tuple[float, ...] = ()
    """RMS perceived error per channel (f_x, f_y, f_z, ω_x, ω_y, ω_z) in thresholds."""
    gross: tuple[tuple[float, float], ...] = ()
    """Each gross false cue: (start, length), s."""
    peak_torque: float = 0.0
    """The largest commanded motor torque, in shares of the joint's τ_max."""
    departure: float = 0.0
    """The plant's largest distance from the commanded position of any joint, m | rad."""


def fly(flight: str, planner: str, scenario_file: str, overrides: tuple[str, ...],
        stream: str | None = None) -> Flown:  # fmt: skip
    """One bus-free flight: the scenario's own cue source, or a recorded stream's cues."""
    from app.chain import CoreChain, MpcChain, make_washout
    from app.flight.core import make_cue_source
    from app.mpc.preview import OraclePreview
    from app.report import gross_false_cues
    from app.report.compare import perceived_rms_errors
    from app.report.metrics import PLANNER_TORQUE_TOLERANCE
    from app.report.perception import THRESHOLDS, total_error
    from app.robot import load_robot
    from app.scenario import load

    robot = load_robot()
    cues = _recorded(stream) if stream else None
    extra = (f"duration_s={len(cues) * 0.004:g}",) if cues else ()
    scenario = load(REPO / "scenarios" / f"{scenario_file}.toml",
                    [*overrides, *PLANNERS[planner], *extra])  # fmt: skip
    dt = scenario.sample_time_s
    if scenario.planner.kind == "mpc":
        chain = MpcChain(scenario, robot)
        if planner == "oracle":  # measured only: the future read ahead (a run refuses it)
            washout = make_washout(scenario.washout, dt, robot)
            chain.mpc.preview = OraclePreview(make_cue_source(scenario), scenario.steps, washout)
    else:
        chain = CoreChain(scenario.washout, scenario.planner, scenario.plant, dt, robot)
    source = None if cues else make_cue_source(scenario)
    aircraft, delivered, traded, joints = [], [], [], []
    for tick in range(1, scenario.steps + 1):
        cue = cues[tick - 1] if cues else source.step()
        said = () if cues else source.said(tick, tick * dt)
        out = chain.step(cue, said) if isinstance(chain, MpcChain) else chain.step(cue)
        state = out.state
        traded.append(out.reference.negative_g_compensated and cue.f_A[2] < 0.0)
        aircraft.append(np.concatenate([cue.f_A, cue.omega_A]))
        delivered.append(np.concatenate([state.f_H, state.omega_H]))
        joints.append(np.stack([state.q, state.qd, out.command.tau, out.command.q]))
    aircraft, delivered, joints = np.array(aircraft), np.array(delivered), np.array(joints)
    gross = gross_false_cues.gross_false_cue_intervals(
        aircraft[:, :3], delivered[:, :3], dt, np.array(traded)
    )
    lim = robot.limits
    q, qd, tau, commanded = joints[:, 0], joints[:, 1], joints[:, 2], joints[:, 3]
    outside = ((q < lim.q_min) | (q > lim.q_max) | (np.abs(qd) > lim.qd_max * (1 + 1e-9))
               | (np.abs(tau) > lim.tau_max * (1 + PLANNER_TORQUE_TOLERANCE)))  # fmt: skip
    errors = perceived_rms_errors(aircraft, delivered, dt)
    flown = Flown(flight, planner, total_error(errors),
                  max(((e - s) * dt for s, e in gross), default=0.0),
                  int(np.any(outside, axis=1).sum()),
                  channels=tuple((errors / np.array(THRESHOLDS)).tolist()),
                  gross=tuple((s * dt, (e - s) * dt) for s, e in gross),
                  peak_torque=float((np.abs(tau) / lim.tau_max).max()),
                  departure=float(np.abs(q - commanded).max()))  # fmt: skip
    if isinstance(chain, MpcChain):
        flown.update_p99_ms = float(np.percentile(chain.mpc.solve_times_us, 99)) / 1e3
        times = chain.mpc.preview.prediction_times_us
        flown.prediction_p99_ms = float(np.percentile(times, 99)) / 1e3 if times else 0.0
    return flown


def _recorded(run_dir: str) -> list[SimpleNamespace]:
    """The cues a live run recorded, one per tick from 1 on."""
    from app.report.run_data import load_run

    cue = load_run(run_dir).cue
    assert np.array_equal(cue.tick, np.arange(1, len(cue) + 1)), "a tick of the stream is missing"
    return [SimpleNamespace(f_A=f, omega_A=w, q_LA=q)
            for f, w, q in zip(cue["f_A"], cue["omega_A"], cue["q_LA"], strict=True)]  # fmt: skip


def _job(args: tuple) -> Flown:
    return fly(*args)


def fly_all(jobs: list[tuple], workers: int) -> dict[tuple[str, str], Flown]:
    with ProcessPoolExecutor(workers) as pool:
        return {(f.flight, f.planner): f for f in pool.map(_job, jobs)}


def report(flights: list[str], planners: tuple[str, ...], done: dict, detail: bool) -> None:
    """One line per flight; with `detail`, per planner the channels' errors in thresholds and
    each gross false cue (start, length)."""
    for flight in flights:
        cells = [f"{p} {done[flight, p].total:6.2f} / {done[flight, p].gross_s:4.2f} s"
                 for p in planners if (flight, p) in done]  # fmt: skip
        violations = sum(done[flight, p].violations for p in planners if (flight, p) in done)
        print(f"  {flight:16s} " + " · ".join(cells) + f" · violations {violations}")
        for p in (p for p in planners if detail and (flight, p) in done):
            f = done[flight, p]
            cues = " ".join(f"{start:.2f}+{length:.2f}" for start, length in f.gross) or "none"
            print(
                f"    {p:9s} channels (f_x f_y f_z ω_x ω_y ω_z) "
                + " ".join(f"{c:5.2f}" for c in f.channels)
                + f" · gross false cues at s: {cues} · peak torque {f.peak_torque:.3f} τ_max"
                + f" · plant off its command ≤ {f.departure * 1e3:.1f} mm|mrad"
            )


def ratios(done: dict, flights: list[str], of: str, to: str) -> list[float]:
    return [done[f, of].total / done[f, to].total for f in flights]


def prediction_figures(group: str, flights: list[str], done: dict, prediction: str,
                       others: tuple[str, ...]) -> None:  # fmt: skip
    """The figures of `prediction` over `flights`: its total perceived error against each of
    `others` (the worst ratio; against the oracle the mean), its longest gross false cue and its
    limit violations."""
    for other in others:
        r = ratios(done, flights, prediction, other)
        which, value = ("mean", float(np.mean(r))) if other == "oracle" else ("worst", max(r))
        figure(f"{group} {prediction}/{other} {which}", value, fmt=".3f")
    figure(f"{group} {prediction} longest gross false cue",
           max(done[f, prediction].gross_s for f in flights), "s", fmt=".3f")  # fmt: skip
    figure(f"{group} {prediction} limit violations",
           sum(done[f, prediction].violations for f in flights), fmt=".0f")  # fmt: skip


# ------------------------------------------------------------------------------ runs over the bus


def bus_run(out: Path, scenario_file: str, overrides: tuple[str, ...], realtime: bool) -> dict:
    """A run over the bus (layout 'inline', the MPC in a process of its own); its metrics."""
    from app.report.metrics import run_metrics
    from app.runtime import RunOptions, run_scenario
    from app.scenario import load

    path = REPO / "scenarios" / f"{scenario_file}.toml"
    result = run_scenario(load(path, overrides), RunOptions(
        realtime=realtime, out_dir=out, overrides=overrides, scenario_path=path))  # fmt: skip
    metrics = run_metrics(result, scenario_file, overrides)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def live_stream(out: Path, stick: str, seconds: float) -> Path:
    """A live FGNetFDM run following the JSBSim sender flying `stick`; its run directory."""
    from app.runtime import RunMonitor

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sender = subprocess.Popen(
        [sys.executable, str(REPO / "tests" / "fgnetfdm_sender.py"), str(port),
         str(out / f"{stick}-sender.npy"), "--seconds", f"{seconds + 30:g}", "--stick",
         str(REPO / "scenarios" / "sticks" / f"{stick}.csv")],
        cwd=REPO, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert sender.stdout.readline().strip() == "ready"

        class Go(RunMonitor):
            said = False

            def seen(self, msg: object) -> None:
                if not self.said:
                    self.said = True
                    sender.stdin.write("go\n")
                    sender.stdin.flush()

        run_dir = out / f"stream-{stick}"
        overrides = (f"fgnetfdm.listen=127.0.0.1:{port}", f"duration_s={seconds:g}",
                     "planner.kind=mpc")  # fmt: skip
        from app.report.metrics import run_metrics
        from app.runtime import RunOptions, run_scenario
        from app.scenario import load

        path = REPO / "scenarios" / "fgnetfdm.toml"
        result = run_scenario(load(path, overrides), RunOptions(
            out_dir=run_dir, overrides=overrides, scenario_path=path), Go())  # fmt: skip
        metrics = run_metrics(result, "fgnetfdm", overrides)
        (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
        sender.stdin.write("stop\n")
        sender.stdin.flush()
        sender.wait(timeout=30)
    finally:
        if sender.poll() is None:
            sender.kill()
            sender.wait()
    return run_dir


def viewer_run(out: Path, overrides: tuple[str, ...]) -> dict:
    """`rms run free_flight --realtime --exit` with the viewer, its page open in Chromium
    throughout (as tests/test_viewer_browser.py opens it); the run's metrics."""
    from playwright.sync_api import sync_playwright

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "app", "run", "scenarios/free_flight.toml", "--realtime",
           "--exit", "--port", str(port), "--out", str(out),
           *(a for o in overrides for a in ("--set", o))]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=REPO, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/lib/chromium/chromium",
                                    args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                                          "--no-sandbox"])  # fmt: skip
        for line in proc.stderr:
            if line.startswith("viewer: "):
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.goto(line.removeprefix("viewer: ").strip())
                break
        proc.wait(timeout=600)
        browser.close()
    return json.loads((out / "metrics.json").read_text())


def plan_share(metrics: dict) -> float:
    """The share of ticks that followed the plan due (not an earlier one, not braking)."""
    block, steps = metrics["mpc"], max(1, metrics["steps"])
    return 1.0 - (block["fallback_ticks"] + block["braking_ticks"]) / steps


def main() -> None:
    p = parser(__doc__)
    p.add_argument("--parts", default="pilot,scripted,streams,realtime,speed")
    p.add_argument("--sticks", default=",".join(STICKS))
    p.add_argument("--stream-sticks", default=",".join(STREAM_STICKS))
    p.add_argument("--scripted", default=",".join(SCRIPTED))
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=None)
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a scenario override for every bus-free flight, before each planner's own",
    )
    p.add_argument(
        "--detail",
        action="store_true",
        help="per planner: each channel's error and each gross false cue",
    )
    args = p.parse_args()
    parts = set(args.parts.split(","))
    sticks = ("aggressive",) if args.quick else tuple(args.sticks.split(","))
    scripted = ("overhead",) if args.quick else tuple(args.scripted.split(","))
    streams = ("aggressive",) if args.quick else tuple(args.stream_sticks.split(","))
    short = (*args.set, *(("duration_s=2",) if args.quick else ()))
    out = args.out or Path(tempfile.mkdtemp(prefix="mpc-live-"))
    out.mkdir(parents=True, exist_ok=True)
    header(
        f"the MPC's live predictions, bus-free unless said; parts {sorted(parts)}; runs in {out}"
    )

    if "pilot" in parts:
        planners = ("ls", "constant", "default", "oracle")
        jobs = [(s, pl, "free_flight", (f"pilot.input=file:scenarios/sticks/{s}.csv", *short))
                for s in sticks for pl in planners]  # fmt: skip
        done = fly_all(jobs, args.workers)
        print("pilot flights: total perceived error / longest gross false cue")
        report(list(sticks), planners, done, args.detail)
        prediction_figures("pilot", list(sticks), done, "default", ("ls", "constant", "oracle"))
        figure("pilot prediction p99 (bus-free)",
               max(done[s, "default"].prediction_p99_ms for s in sticks), "ms")  # fmt: skip
        figure("pilot update p99 (bus-free)",
               max(done[s, "default"].update_p99_ms for s in sticks), "ms")  # fmt: skip

    if "scripted" in parts:
        planners = ("ls", "constant", "flown", "oracle")
        jobs = [(name, pl, SCRIPTED[name][0], (*SCRIPTED[name][1], *short))
                for name in scripted for pl in planners]  # fmt: skip
        done = fly_all(jobs, args.workers)
        print("scripted flights: total perceived error / longest gross false cue")
        report(list(scripted), planners, done, args.detail)
        prediction_figures("scripted", list(scripted), done, "flown",
                           ("constant", "ls", "oracle"))  # fmt: skip

    if "streams" in parts:
        seconds = 3.0 if args.quick else None
        runs = {}
        for stick in streams:
            from app.pilot.stick_file import StickFile

            length = seconds or StickFile(REPO / "scenarios" / "sticks" / f"{stick}.csv").end_s
            run_dir = live_stream(out, stick, length)
            runs[stick] = run_dir
            live = json.loads((run_dir / "metrics.json").read_text())
            print(f"  live stream {stick}: completed {live['completed']}, total_error "
                  f"{live['perception']['total_error']:.2f}, update p99 "
                  f"{live['mpc']['solve_time_us']['p99'] / 1e3:.1f} ms")  # fmt: skip
        planners = ("ls", "constant", "trend")
        jobs = [
            (s, pl, "fgnetfdm", tuple(args.set), str(runs[s])) for s in streams for pl in planners
        ]
        done = fly_all(jobs, args.workers)
        print("recorded streams, flown again: total perceived error / longest gross false cue")
        report(list(streams), planners, done, args.detail)
        prediction_figures("streams", list(streams), done, "trend", ("constant", "ls"))

    stick = "aggressive"
    flight = (f"pilot.input=file:scenarios/sticks/{stick}.csv", "planner.kind=mpc", *short)
    if "realtime" in parts:
        metrics = bus_run(out / "realtime", "free_flight", flight, realtime=True)
        block = metrics["mpc"]
        period_ms = 12 * 4.0
        print(f"  real time, {stick}: completed {metrics['completed']}, safe stop "
              f"{metrics['safe_stop']}, update p50 {block['solve_time_us']['median'] / 1e3:.1f} "
              f"ms, prediction p99 {block['prediction_time_us']['p99'] / 1e3:.1f} ms, late plans "
              f"{block['late_plans']}, fallback ticks {block['fallback_ticks']}, braking ticks "
              f"{block['braking_ticks']}")  # fmt: skip
        figure("real-time update p99", block["solve_time_us"]["p99"] / 1e3, "ms")
        figure("real-time update p99 / period", block["solve_time_us"]["p99"] / 1e3 / period_ms,
               fmt=".3f")  # fmt: skip
        figure("real-time ticks on the plan due", 100 * plan_share(metrics), "%")
        figure("real-time safe stops", float(metrics["safe_stop"]), fmt=".0f")
    if "viewer" in parts:
        metrics = viewer_run(out / "viewer", flight)
        block = metrics["mpc"]
        print(f"  real time with the viewer in Chromium, {stick}: completed {metrics['completed']},"
              f" safe stop {metrics['safe_stop']}, late plans {block['late_plans']}")  # fmt: skip
        figure("viewer update p99", block["solve_time_us"]["p99"] / 1e3, "ms")
        figure("viewer ticks on the plan due", 100 * plan_share(metrics), "%")
        figure("viewer safe stops", float(metrics["safe_stop"]), fmt=".0f")
    if "speed" in parts:
        t0 = time.perf_counter()
        metrics = bus_run(out / "headless", "free_flight", flight, realtime=False)
        print(f"  headless, {stick}: completed {metrics['completed']} in "
              f"{time.perf_counter() - t0:.1f} s wall")  # fmt: skip
        figure("headless pilot flight speed factor", metrics["speed_factor"], "×", fmt=".2f")


if __name__ == "__main__":
    main()
