"""CLI misuse: exit status 2 and one line naming what is wrong, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest
from runs import REPO

OVERHEAD = "scenarios/overhead.toml"


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["run", "scenarios/nosuch.toml", "--headless"], "nosuch.toml: no such scenario file"),
        (["run", OVERHEAD, "--headless", "--set", "washout.k_acx=1"], "washout.k_acx"),
        (["run", OVERHEAD, "--headless", "--set", "duration_s=abc"], "duration_s = 'abc'"),
        (["run", OVERHEAD, "--headless", "--set", "bus.faults.drop_share=2"], "drop_share"),
        (["service", "pilot", OVERHEAD], "rms service 'pilot': unknown service pilot"),
        (["service", "plant,plant", OVERHEAD], "'plant,plant': named twice: plant"),
        (["service", "planner,viewer", OVERHEAD], "unknown service viewer"),
        (
            ["run", OVERHEAD, "--only", "flight,pilot"],
            "--only 'flight,pilot': unknown service pilot",
        ),
        (["run", OVERHEAD, "--layout", "cloud"], "--layout"),
        # valid in type, unusable: refused before anything starts
        (
            ["run", OVERHEAD, "--headless", "--out", "/proc/rms-out"],
            "argument --out: /proc/rms-out: cannot be created or written to",
        ),
        (
            ["run", OVERHEAD, "--headless", "--out", "README.md/out"],
            "argument --out: README.md/out: cannot be created or written to (Not a directory)",
        ),
        (["run", OVERHEAD, "--port", "99999"], "argument --port: '99999' is not a port"),
        (
            [
                "run",
                OVERHEAD,
                "--headless",
                "--set",
                "planner.q_posture=[9, 0, -1, 1.5, 0, -0.5, 0]",
            ],
            "planner.q_posture = [9.0, 0.0, -1.0, 1.5, 0.0, -0.5, 0.0]: linear_axis = 9 not in",
        ),
        (
            ["run", OVERHEAD, "--headless", "--set", 'bus.zenoh_config="nosuch.json5"'],
            "bus.zenoh_config = 'nosuch.json5': no such file",
        ),
        (
            ["service", "planner", OVERHEAD, "--connect", "tcp/no-such-host.invalid:7447"],
            "bus.connect.0 = 'tcp/no-such-host.invalid:7447': host 'no-such-host.invalid' does not "
            "resolve",
        ),
        (
            ["service", "viewer", OVERHEAD, "--host", "192.0.2.1"],
            "argument --host: '192.0.2.1': Cannot assign requested address",
        ),
        (["omct", "--out", "/proc/rms-omct"], "argument --out: /proc/rms-omct: cannot be created"),
        (
            ["run", OVERHEAD, "--headless", "--only", "flight,washout"],
            "rms run: services that run elsewhere (--only, rms service) must share the run key",
        ),
    ],
)
def test_misuse_exits_2_with_one_line(argv, names):
    done = subprocess.run([sys.executable, "-m", "app", *argv], cwd=REPO, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and names in lines[0], lines
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize(
    "content", [b"", b"\x89MCAP0\r\n" + b"\xff" * 64], ids=["empty", "garbage"]
)
@pytest.mark.parametrize("command", ["view", "report"])
def test_a_recording_that_cannot_be_read_exits_2_with_one_line(tmp_path, command, content):
    (tmp_path / "run.mcap").write_bytes(content)
    done = subprocess.run([sys.executable, "-m", "app", command, str(tmp_path), *(
        ["--port", "0"] if command == "view" else [])], cwd=REPO, capture_output=True,
        text=True, timeout=60)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and "run.mcap: not a readable MCAP recording" in lines[0], lines


@pytest.mark.parametrize(("argv", "status"), [(["check", OVERHEAD], 0),
                                             (["check", "scenarios/none.toml"], 2)])  # fmt: skip
def test_the_rms_process_ends_with_its_status_and_without_finalisation(argv, status):
    """`exit_main` (`python -m app`, the `rms` script) skips the interpreter's finalisation,
    where a Zenoh thread can make glibc abort the process: an exit handler never runs, the
    standard streams are flushed, the status is the command's."""
    code = ("import atexit, sys; atexit.register(print, 'finalised'); sys.argv[1:] = "
            f"{argv!r}; from app.cli import exit_main; exit_main()")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    assert done.returncode == status, done.stderr
    assert "finalised" not in done.stdout
    assert ("valid" in done.stdout) if status == 0 else ("no such scenario file" in done.stderr)


def test_launcher_refuses_an_rms_python_it_cannot_run(tmp_path):
    """`RMS_PYTHON` names the interpreter to build `.venv` with: one that does not run is an
    error naming it, not a silent fallback to another Python."""
    for name in ("rms", "pyproject.toml"):
        (tmp_path / name).write_bytes((REPO / name).read_bytes())
    (tmp_path / "rms").chmod(0o755)
    env = {"PATH": "/usr/bin:/bin", "RMS_PYTHON": str(tmp_path / "no-such-python")}
    done = subprocess.run([str(tmp_path / "rms"), "check", OVERHEAD], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 2, done.stderr
    wanted = f"rms: RMS_PYTHON={env['RMS_PYTHON']}: not a runnable Python 3.11 or newer"
    assert done.stderr.strip() == wanted
    assert not (tmp_path / ".venv").exists()


def test_rms_test_help_is_rms_own_usage_not_pytests() -> None:
    done = subprocess.run([sys.executable, "-m", "app", "test", "--help"], cwd=REPO,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode == 0 and done.stderr == "", done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == "usage: rms test [PYTEST_ARGUMENT ...]" and len(lines) < 15, lines
