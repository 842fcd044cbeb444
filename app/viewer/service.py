"""Viewer service shell: the live viewer in a process of its own.

`rms run` starts it so that drawing never competes with the control loop for the interpreter
(one GIL per process); `rms service viewer` starts it by hand for a run elsewhere. It serves
until it is terminated (SIGTERM, Ctrl-C) or, with `parent_pid`, until that process is gone.
"""

from __future__ import annotations

import os
import signal
import threading

from app.bus.auth import RunKey
from app.bus.config import BusConfig
from app.viewer.live import start_live_viewer

PARENT_POLL_S = 0.5


def run_viewer_service(bus: BusConfig, key: RunKey, host: str, port: int, allow_controls: bool,
                       parent_pid: int | None = None) -> None:  # fmt: skip
    done = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: done.set())
    viewer = start_live_viewer(bus, key, host=host, port=port, allow_controls=allow_controls)
    try:
        while not done.wait(PARENT_POLL_S):
            if parent_pid is not None and os.getppid() != parent_pid:
                break  # the launcher is gone
    finally:
        viewer.close()
