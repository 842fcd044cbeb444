"""app/out_dir.py: one `rms` process writes into an output directory at a time; a directory
left by a process that died is claimed again without help."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
from runs import REPO

from app.errors import UsageError
from app.out_dir import claim


def _holder(path: Path) -> subprocess.Popen:
    """Another process that claims `path` and keeps it until it is killed."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from app.out_dir import claim; claim(Path(sys.argv[1])); print('held', flush=True); "
         "time.sleep(60)", str(path)],
        cwd=REPO, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None and proc.stdout.readline().strip() == "held"
    return proc


def test_a_directory_another_process_holds_is_refused_naming_the_holder(tmp_path: Path) -> None:
    holder = _holder(tmp_path)
    try:
        with pytest.raises(UsageError) as refused:
            claim(tmp_path)
        said = str(refused.value)
        assert said.startswith(f"--out {tmp_path}: in use by another run (pid {holder.pid}: ")
        assert f"rms {tmp_path}, since " in said and "\n" not in said  # its command line
    finally:
        holder.kill()
        holder.wait()


def test_a_directory_left_by_a_killed_process_is_claimed_again(tmp_path: Path) -> None:
    (tmp_path / "run").mkdir()
    holder = _holder(tmp_path / "run")
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    claim(tmp_path / "run")  # the kernel dropped the lock with the process
    claim(tmp_path / "run")  # this process holds it already: nothing to do


def test_rms_run_into_a_held_directory_exits_2_with_one_line(tmp_path: Path) -> None:
    holder = _holder(tmp_path)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "app", "run", "scenarios/lateral_step.toml", "--headless",
             "--out", str(tmp_path)],
            cwd=REPO, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
    finally:
        holder.kill()
        holder.wait()
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"rms: --out {tmp_path}: in use by another run (pid {holder.pid}")
    assert not (tmp_path / "run.mcap").exists()
