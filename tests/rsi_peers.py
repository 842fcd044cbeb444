"""The RSI emulator as a process for the tests (`rms rsi-emulator`), and its summary."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


class Emulator:
    """`rms rsi-emulator --connect 127.0.0.1:PORT ARGS…` in its own process."""

    def __init__(self, port: int, *args: str) -> None:
        cmd = [sys.executable, "-m", "app", "rsi-emulator", "--connect", f"127.0.0.1:{port}",
               *args]  # fmt: skip
        self.process = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True)  # fmt: skip

    def finish(self, timeout_s: float = 60.0) -> tuple[int, dict]:
        """Its exit status and summary (the JSON line it prints)."""
        out, err = self.process.communicate(timeout=timeout_s)
        lines = [line for line in out.splitlines() if line.startswith("{")]
        assert lines, (self.process.returncode, out, err)
        return self.process.returncode, json.loads(lines[-1])

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.communicate()


def udp_bound(port: int) -> bool:
    """Some socket of this machine is bound to UDP `port` (IPv4), by /proc/net/udp."""
    with open("/proc/net/udp") as table:
        return any(int(line.split()[1].split(":")[1], 16) == port for line in list(table)[1:])


class EmulatorOnceBound(threading.Thread):
    """Starts the emulator once the bridge has bound `port`: a site starts the controller's RSI
    program once the bridge waits for it (docs/rsi.md)."""

    def __init__(self, port: int, *args: str, within_s: float = 120.0) -> None:
        super().__init__(daemon=True)
        self.port, self.args, self.within_s = port, args, within_s
        self.emulator: Emulator | None = None
        self.start()

    def run(self) -> None:
        deadline = time.monotonic() + self.within_s
        while not udp_bound(self.port) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.emulator = Emulator(self.port, *self.args)

    def finish(self, timeout_s: float = 60.0) -> tuple[int, dict]:
        self.join(timeout_s)
        assert self.emulator is not None, "the bridge never bound its port"
        return self.emulator.finish(timeout_s)

    def kill(self) -> None:
        if self.emulator is not None:
            self.emulator.kill()
