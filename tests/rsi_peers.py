"""The RSI emulator as a process for the tests (`rms rsi-emulator`), and its summary."""

from __future__ import annotations

import json
import subprocess
import sys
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
