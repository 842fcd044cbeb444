"""Bus and runtime parameters (`[bus]` table of a scenario)."""

from pydantic import Field

from app.config import Config


class BusConfig(Config):
    run: str = Field("default", pattern=r"^[A-Za-z0-9_\-]+$")
    """Run name: topics are rms/<run>/…"""
    listen: list[str] = ["tcp/127.0.0.1:0"]
    """Zenoh endpoints to listen on (loopback by default; DESIGN.md safety rules)."""
    connect: list[str] = []
    """Zenoh endpoints to connect to (other machines' services or a router)."""
    window_ticks: int = Field(4, ge=1, le=64)
    """Headless lockstep: how many ticks the flight may run ahead of the plant."""
