"""CLI misuse: exit status 2 and one line naming what is wrong, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.reliability_helpers import REPO

OVERHEAD = "scenarios/overhead.toml"


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["run", "scenarios/nosuch.toml", "--headless"], "nosuch.toml: no such scenario file"),
        (["run", OVERHEAD, "--headless", "--set", "washout.k_acx=1"], "washout.k_acx"),
        (["run", OVERHEAD, "--headless", "--set", "duration_s=abc"], "duration_s = 'abc'"),
        (["run", OVERHEAD, "--headless", "--set", "bus.faults.drop_share=2"], "drop_share"),
        (["service", "pilot", OVERHEAD], "unknown service 'pilot'"),
        (["run", OVERHEAD, "--layout", "cloud"], "--layout"),
    ],
)
def test_misuse_exits_2_with_one_line(argv, names):
    done = subprocess.run([sys.executable, "-m", "app", *argv], cwd=REPO, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and names in lines[0], lines
    assert "Traceback" not in done.stderr
