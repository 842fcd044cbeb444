"""Run every benchmark, one after the other, and write the Markdown table of docs/performance.md.

    .venv/bin/python benchmarks/run_all.py [--quick] [--only SCRIPT ...] [--soak-s 600]
        [--out docs/performance.md] [--readme README.md]

Each script runs in its own process (`python benchmarks/<script>.py`, `--quick` passed on; the
soak gets `--duration-s`, 10 minutes unless told); its output is echoed and its figure lines
(`name = value unit`, benchmarks/_common.py) collected. The targets (issues 12 and 22, this
2-core machine) are checked against them: the table gives the CPU, the date, each figure's
target, the measured value and whether it is met or missed, and by how much.

The table is written between the markers `<!-- run_all:begin -->` and `<!-- run_all:end -->` of
the output file (the text around them, e.g. the notes on how to close a missed target, is kept);
a new file gets a title and the markers. The README gets the machine and the targets' table
between `<!-- run_all:targets:begin -->` and `<!-- run_all:targets:end -->` (if it has them).
Exit status: 0 every script ran, 1 one failed (its figures are then missing from the table and
marked "not measured").
"""

from __future__ import annotations

import shlex
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from _common import FIGURE_LINE, REPO, machine, parser

SCRIPTS = (
    "flight_tick",
    "live_cue",
    "washout_step",
    "planner_tick",
    "plant_tick",
    "core_chain",
    "bus_hop",
    "speed_factor",
    "realtime_lateness",
    "peak_rss",
    "soak",
)
"""Quick micro-benchmarks first; the whole runs (the real-time ones most sensitive) after."""
BEGIN, END = "<!-- run_all:begin -->", "<!-- run_all:end -->"
README_BEGIN, README_END = "<!-- run_all:targets:begin -->", "<!-- run_all:targets:end -->"


@dataclass(frozen=True)
class Figure:
    script: str
    name: str
    value: float
    unit: str


@dataclass(frozen=True)
class Target:
    figure: str
    """Name of the figure line it is checked against."""
    bound: float
    unit: str
    at_least: bool = False
    """True: the figure must be ≥ bound (speed); False: ≤ bound (time, memory, counts)."""
    label: str = ""
    """What the target column says, when `≤ bound unit` would not say it well."""

    def text(self) -> str:
        return self.label or f"{'≥' if self.at_least else '≤'} {self.bound:g} {self.unit}".rstrip()

    def verdict(self, value: float) -> str:
        """'met' or 'missed', with the margin: how far from the bound, absolute and relative."""
        excess = (self.bound - value) if self.at_least else (value - self.bound)
        word = "missed by" if excess > 0 else "met, margin"
        amount = f"{abs(excess):.4g} {self.unit}".rstrip()
        if self.bound:
            amount += f" ({abs(excess) / self.bound:.0%})"
        return f"{word} {amount}"


TARGETS = (
    Target("planner tick median", 150.0, "µs"),
    Target("planner tick p99", 250.0, "µs"),
    Target("washout step p99", 50.0, "µs"),
    Target("plant tick p99", 150.0, "µs"),
    Target("flight tick p99", 100.0, "µs"),
    Target("live cue tick p99", 100.0, "µs"),
    Target("bus hop in-process p99", 50.0, "µs"),
    Target("bus hop TCP loopback p99", 300.0, "µs"),
    Target("headless speed factor overhead inline", 15.0, "×", at_least=True),
    Target("headless wall per tick / libraries per tick", 2.5, "×"),
    Target("real-time run completed", 1.0, "", at_least=True, label="1 (60 s, no safe stop)"),
    Target("real-time deadline misses", 0.0, "ticks"),
    Target("real-time lateness p99", 1000.0, "µs"),
    Target("peak RSS overhead inline process tree", 600.0, "MB"),
    Target("peak PSS overhead processes process tree", 600.0, "MB"),
    Target("soak deadline misses per minute", 1.0, "", label="≤ 1 (10 min real time)"),
)


def run_script(name: str, args: list[str]) -> tuple[list[Figure], str | None]:
    """Run one benchmark with `args`, echoing its output; its figures, and an error line if it
    failed."""
    cmd = [sys.executable, str(REPO / "benchmarks" / f"{name}.py"), *args]
    print(f"\n$ {shlex.join(cmd)}", flush=True)
    proc = subprocess.Popen(
        cmd,
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        text=True,
    )
    figures, lines = [], []
    assert proc.stdout is not None
    for line in proc.stdout:
        print(line, end="", flush=True)
        lines.append(line.rstrip("\n"))
        match = FIGURE_LINE.match(lines[-1])
        if match:
            figures.append(Figure(name, match["name"], float(match["value"]), match["unit"] or ""))
    if proc.wait() != 0:
        last = next((s for s in reversed(lines) if s.strip()), "no output")
        return figures, f"`{name}` exit status {proc.returncode}: {last}"
    return figures, None


def table(
    figures: list[Figure], errors: list[str], command: str, wall_s: float, quick: bool
) -> str:
    """The Markdown block: machine, command, targets with verdicts, then every figure."""
    out = [BEGIN, "", *targets(figures, command, wall_s, quick)]
    out += ["", "Every figure:", "", "| script | figure | value |", "|---|---|---|"]
    out += [f"| {f.script} | {f.name} | {_value(f)} |" for f in figures]
    if errors:
        out += ["", "Failed:", ""] + [f"- {e}" for e in errors]
    return "\n".join([*out, "", END])


def targets(figures: list[Figure], command: str, wall_s: float, quick: bool) -> list[str]:
    """The machine, the command and the targets' table with verdicts, as Markdown lines."""
    by_name = {f.name: f for f in figures}
    out = [f"- {key}: {value}" for key, value in machine().items()]
    out += [f"- command: `{command}` ({wall_s:.0f} s)"]
    if quick:
        out += ["- **--quick: a smoke test of the scripts; these figures measure nothing**"]
    out += ["", "| figure | target | measured | verdict |", "|---|---|---|---|"]
    for t in TARGETS:
        f = by_name.get(t.figure)
        measured = _value(f) if f else "—"
        verdict = t.verdict(f.value) if f else "not measured"
        out.append(f"| {t.figure} | {t.text()} | {measured} | {verdict} |")
    return out


def _value(f: Figure) -> str:
    return f"{f.value:g} {f.unit}".rstrip()


def write(path: Path, block: str, begin: str = BEGIN, end: str = END) -> None:
    """Put `block` (which starts with `begin` and ends with `end`) between the markers of
    `path`, keeping the rest; create the file if needed."""
    text = path.read_text() if path.is_file() else ""
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = (text or "# Performance\n\nMeasured by `benchmarks/run_all.py`.\n") + "\n" + block
        text += "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def main() -> int:
    p = parser(__doc__)
    p.add_argument(
        "--only",
        nargs="+",
        choices=SCRIPTS,
        default=list(SCRIPTS),
        metavar="SCRIPT",
        help=f"run these only (of {', '.join(SCRIPTS)})",
    )
    p.add_argument("--soak-s", type=float, default=600.0, help="the soak's wall time, s")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "performance.md")
    p.add_argument("--readme", type=Path, default=REPO / "README.md")
    args = p.parse_args()
    command = shlex.join([".venv/bin/python", "benchmarks/run_all.py", *sys.argv[1:]])
    t0 = time.perf_counter()
    figures, errors = [], []
    for name in (s for s in SCRIPTS if s in args.only):
        extra = ["--duration-s", f"{args.soak_s:g}"] if name == "soak" else []
        found, error = run_script(name, (["--quick"] if args.quick else []) + extra)
        figures += found
        errors += [error] if error else []
    wall_s = time.perf_counter() - t0
    block = table(figures, errors, command, wall_s, args.quick)
    write(args.out, block)
    if args.readme.is_file() and README_BEGIN in args.readme.read_text():
        lines = targets(figures, command, wall_s, args.quick)
        write(args.readme, "\n".join([README_BEGIN, "", *lines, "", README_END]),
              README_BEGIN, README_END)  # fmt: skip
    print(f"\nwrote {args.out}\n\n{block}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
