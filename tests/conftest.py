"""Shared fixtures: headless runs of the real pipeline, each run once per test session.

`headless_run(scenario, *overrides)` runs `scenarios/<scenario>.toml` headless over real Zenoh
(layout 'inline', `runs.run_pipeline`) and returns its output directory with `run.mcap` and
`metrics.json`. Runs are cached by their arguments in a directory shared by the xdist workers (a
file lock keeps two workers from running the same one), so every test that needs the overhead
flight reads the same recording.

Tests marked `alone` (real-time runs that stream at the controller's 250 Hz across processes,
tests/test_rsi_run.py, and the RSI link's flight that asks for no late answer) have the machine
to themselves: the other xdist workers wait while one runs, and it waits for their tests in
progress to end (docs/runtime.md, "Tests that failed at random"). Every other test shares the
machine as before.

`chromium` and `browser`: Debian's headless Chromium through Playwright, one per test session (and
xdist worker), for the viewer's and the pilot's page's tests (tests/browsers.py).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest
from browsers import CHROMIUM, CHROMIUM_ARGS
from runs import run_pipeline

RunFn = Callable[..., Path]


def _session_root(factory: pytest.TempPathFactory) -> Path:
    """A directory of this test session, shared by its xdist workers (their basetemp's parent)."""
    base = factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _cache_root(factory: pytest.TempPathFactory) -> Path:
    root = _session_root(factory) / "headless-runs"
    root.mkdir(parents=True, exist_ok=True)
    return root


@pytest.fixture(autouse=True)
def _machine_share(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """The machine shared by every test, or had alone by a test marked `alone`: a readers-writer
    lock of two `flock`s. Each test passes the turnstile, then holds the room shared; an `alone`
    test holds the turnstile while it waits for the room exclusively, so that no test starts
    before it has run (it is not starved by tests that keep coming) and none runs beside it."""
    root = _session_root(tmp_path_factory)
    alone = request.node.get_closest_marker("alone") is not None
    with open(root / "machine.turnstile", "w") as turnstile, open(root / "machine", "w") as room:
        fcntl.flock(turnstile, fcntl.LOCK_EX)
        fcntl.flock(room, fcntl.LOCK_EX if alone else fcntl.LOCK_SH)
        if not alone:
            fcntl.flock(turnstile, fcntl.LOCK_UN)
        yield  # the kernel drops both locks when the files close, or the worker dies


@pytest.fixture(scope="session")
def headless_run(tmp_path_factory: pytest.TempPathFactory) -> RunFn:
    root = _cache_root(tmp_path_factory)

    def run(scenario: str, *overrides: str) -> Path:
        digest = hashlib.sha1(json.dumps([scenario, overrides]).encode()).hexdigest()[:12]
        out = root / f"{scenario}-{digest}"
        with open(root / f"{digest}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not (out / "metrics.json").is_file():
                finished = run_pipeline(out, scenario, tuple(overrides))
                assert not finished.result.failures, finished.result.failures
        return out

    return run


@pytest.fixture(scope="session")
def chromium() -> Path:
    """Debian's Chromium, installed when missing (Playwright cannot download its own here)."""
    if not CHROMIUM.exists():
        if shutil.which("apt-get") is None:
            pytest.fail(f"the browser tests need Chromium at {CHROMIUM} (no apt-get to install it)")
        subprocess.run(["apt-get", "update"], check=True, capture_output=True)
        env = {"DEBIAN_FRONTEND": "noninteractive", "PATH": "/usr/bin:/bin:/usr/sbin:/sbin"}
        install = ["apt-get", "install", "-y", "chromium"]
        subprocess.run(install, check=True, capture_output=True, env=env)
    return CHROMIUM


@pytest.fixture(scope="session")
def browser(chromium):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(chromium), args=CHROMIUM_ARGS)
        yield browser
        browser.close()
