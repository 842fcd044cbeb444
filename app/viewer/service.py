"""Viewer service shell: the live viewer in a process of its own.

`rms run` starts it so that drawing never competes with the control loop for the interpreter
(one GIL per process); `rms service viewer` starts it by hand for a run elsewhere. It serves
until it is terminated (SIGTERM; Ctrl-C when started by hand: started by `rms run` it leaves
Ctrl-C to the launcher, which ends it after the run).

Started by `rms run` (`launcher_pipe`), its stdin is the launcher's pipe: a line `replay PATH`
turns the page into the replay of the recording PATH (the run is over; the viewer answers with
its `viewer: URL (replay of PATH)` line), and the end of the pipe (the launcher is gone, however
it ended) ends the viewer.
"""

from __future__ import annotations

import sys
import threading

from app.bus.auth import RunKey
from app.bus.config import BusConfig
from app.errors import RmsError
from app.viewer.live import LiveViewer, start_live_viewer


def run_viewer_service(bus: BusConfig, key: RunKey, host: str, port: int, allow_controls: bool,
                       launcher_pipe: bool = False) -> None:  # fmt: skip
    done = threading.Event()
    viewer = start_live_viewer(bus, key, host=host, port=port, allow_controls=allow_controls)
    if launcher_pipe:
        threading.Thread(target=_follow_launcher, args=(viewer, done), daemon=True).start()
    try:
        done.wait()
    except KeyboardInterrupt:  # SIGTERM, or Ctrl-C when started by hand (app/interrupt.py)
        pass
    finally:
        viewer.close()


def _follow_launcher(viewer: LiveViewer, done: threading.Event) -> None:
    """Obey the launcher's lines on stdin until it closes the pipe."""
    for line in sys.stdin:
        verb, _, argument = line.strip().partition(" ")
        if verb == "replay" and viewer.replaying is None:
            try:
                viewer.replay(argument)
            except RmsError as err:  # e.g. a run that ended before anything was recorded
                print(f"viewer: cannot replay: {err}", flush=True)
    done.set()
