"""An output directory belongs to one `rms` process at a time.

Two runs writing `run.mcap` and `metrics.json` into one directory at once would interleave
their files. So a command that writes into `--out` first claims it: it takes an exclusive
`flock` on `DIR/.rms-lock` without waiting and keeps it for the rest of its life, and writes
there who holds it (pid, command line, start time). A second command finds the lock taken and
refuses at load (`UsageError`, status 2) naming the directory and the holder. The kernel drops
the lock with its process however that ends, so a directory left by a crashed or killed run is
claimed again without help; the file itself stays (it only says who held it last).
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
import time
from pathlib import Path

from app.errors import UsageError

LOCK_FILE = ".rms-lock"

_held: dict[Path, int] = {}
"""The directories this process holds, and the descriptors whose locks it keeps open."""


def claim(path: Path) -> None:
    """Hold `path` (an existing directory) for this process, or raise a UsageError naming who
    holds it. Claiming a directory this process holds already does nothing."""
    key = path.resolve()
    if key in _held:
        return
    fd = os.open(key / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _holder(fd)
        os.close(fd)
        raise UsageError(
            f"--out {path}: in use by another run ({holder}); wait for it to end or choose "
            "another directory"
        ) from None
    os.ftruncate(fd, 0)
    os.write(fd, json.dumps(_me()).encode())
    _held[key] = fd


def _me() -> dict[str, object]:
    started = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime())
    return {"pid": os.getpid(), "command": " ".join(["rms", *sys.argv[1:]]), "since": started}


def _holder(fd: int) -> str:
    try:
        said = json.loads(os.pread(fd, 4096, 0) or b"{}")
        return f"pid {said['pid']}: {said['command']}, since {said['since']}"
    except (ValueError, KeyError, TypeError, OSError):
        return "a process that has not said who it is yet"
