"""Bus and runtime parameters (`[bus]` table of a scenario)."""

from typing import Literal

from pydantic import Field, field_validator

from app.bus.auth import read_key_file
from app.config import Config

Topic = Literal["aircraft/cue", "washout/reference", "planner/command", "plant/state"]
Service = Literal["flight", "washout", "planner", "plant", "recorder", "launcher"]
LAYOUTS = ("inline", "processes")
"""How `rms run` lays the services out on this machine (app/runtime.py, docs/runtime.md#layouts)."""
DEFAULT_LAYOUT = "inline"
"""Fastest in lockstep, and in real time a stall holds the whole pipeline together, so no
service sees another one's stall as a lost input (figures in docs/runtime.md#layouts)."""


class FaultConfig(Config):
    """Receive-side fault injection (`[bus.faults]`, tests and soak runs; off by default).

    Applied in `ServiceShell.poll` of the named services to the named pipeline topics, as if
    the network had lost or held the samples: a dropped sample never reaches the shell's checks,
    so the tick guard counts it as a gap (`dropped`). Seeded: in lockstep the same run drops the
    same ticks. In lockstep a loss of `window_ticks` consecutive cues stalls the credit window;
    the planner's headless watchdog then safe-stops the robot (docs/security.md).
    """

    drop_share: float = Field(0.0, ge=0.0, lt=1.0)
    """Share of the samples dropped at random (independently, Bernoulli), dimensionless."""
    delay_every: int = Field(0, ge=0)
    """Every `delay_every`-th sample (0: never) starts a delay burst."""
    delay_s: float = Field(0.0, ge=0.0, le=60.0)
    """Length of a delay burst, s of wall time: that sample and the ones behind it wait."""
    seed: int = 0
    """Seed of the drop draws (combined with the service name)."""
    topics: list[Topic] = ["aircraft/cue", "washout/reference", "planner/command", "plant/state"]
    """Topics the faults apply to, e.g. ["aircraft/cue"]."""
    services: list[Service] = ["flight", "washout", "planner", "plant"]
    """Services whose inputs are faulted (the recorder and launcher only if named)."""

    @property
    def active(self) -> bool:
        return self.drop_share > 0.0 or (self.delay_every > 0 and self.delay_s > 0.0)


class BusConfig(Config):
    run: str = Field("default", pattern=r"^[A-Za-z0-9_\-]+$")
    """Run name: topics are rms/<run>/…"""
    listen: list[str] = ["tcp/127.0.0.1:0"]
    """Zenoh endpoints to listen on (loopback by default; DESIGN.md safety rules)."""
    connect: list[str] = []
    """Zenoh endpoints to connect to (other machines' services or a router)."""
    window_ticks: int = Field(4, ge=1, le=64)
    """Headless lockstep: how many ticks the flight may run ahead of the plant."""
    zenoh_config: str | None = None
    """A Zenoh json5 file merged over the defaults (TLS, access control; docs/security.md)."""
    faults: FaultConfig = FaultConfig()
    """Fault injection for tests (off by default)."""
    key_file: str | None = None
    """A file holding the run key as 64 hex digits, readable by its owner only (mode 0600;
    `openssl rand -hex 32 > run.key && chmod 600 run.key`). Needed when services run on other
    machines (`rms run --only`, `rms service`): they must all hold the same key. Without it the
    launcher makes a fresh key for every run (app/bus/auth.py, docs/security.md)."""

    @field_validator("key_file")
    @classmethod
    def _key_file_holds_a_key(cls, path: str | None) -> str | None:
        if path is not None:
            read_key_file(path)
        return path
