"""One way to open a Zenoh session (loopback by default: docs/conventions.md#safety-rules).

Peer mode, multicast scouting off, listening on the configured endpoints (loopback only unless the
user asks) and connecting to the configured ones. A peer with no `listen` endpoint would listen
on every interface, so one is always set.
"""

from __future__ import annotations

import json
import socket

import zenoh

from app.bus.config import BusConfig


def zenoh_config(bus: BusConfig) -> zenoh.Config:
    """The Zenoh configuration of a session of this project.

    `bus.zenoh_config`, a Zenoh json5 file (TLS certificates, access control; docs/security.md),
    is read first; mode, scouting and the endpoints of `bus` are then set over it."""
    config = zenoh.Config.from_file(bus.zenoh_config) if bus.zenoh_config else zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps(bus.listen or ["tcp/127.0.0.1:0"]))
    config.insert_json5("connect/endpoints", json.dumps(bus.connect))
    return config


def open_session(bus: BusConfig) -> zenoh.Session:
    """Open a Zenoh peer session configured by `bus`."""
    return zenoh.open(zenoh_config(bus))


def free_port() -> int:
    """A TCP port of the loopback interface that is free now (for an endpoint or a viewer)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]
