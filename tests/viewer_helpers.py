"""Helpers of the viewer tests: consistent messages of a robot posture, an MCAP recording in the
recorder's format, a free TCP port."""

from __future__ import annotations

import json
import math
import socket
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from app.messages import (
    Command,
    Cue,
    Header,
    PlannerStatus,
    PlantState,
    Reference,
    json_schema,
    to_json,
)

ZERO3 = (0.0, 0.0, 0.0)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


LOOP_RADIUS_M = 1000.0
LOOP_RATE_RAD_S = 2.0


def loop_position(t_s: float) -> tuple[float, float, float]:
    """A point of a loop flown north (radius LOOP_RADIUS_M, LOOP_RATE_RAD_S round it), m in L."""
    a = LOOP_RATE_RAD_S * t_s
    return (LOOP_RADIUS_M * math.sin(a), 0.0, LOOP_RADIUS_M * (1.0 - math.cos(a)))


def messages_at(robot, q, tick: int, dt_s: float = 0.004, bank_rad: float = 0.0,
                status: PlannerStatus = PlannerStatus.TRACKING) -> list[Header]:  # fmt: skip
    """Cue, reference, command and plant state of one tick with the robot at `q`."""
    p_WH, q_WH = (tuple(float(v) for v in a) for a in robot.head_pose(np.asarray(q, float)))
    head = dict(tick=tick, t_s=tick * dt_s, stamp_ns=0)
    joints = tuple(float(v) for v in q)
    zeros7 = (0.0,) * 7
    bank_rad = float(bank_rad)
    half = bank_rad / 2
    return [
        Cue(
            **head,
            f_A=(0.0, 0.0, 9.81),
            omega_A=(0.3, 0.0, 0.0),
            omega_dot_A=ZERO3,
            q_LA=(math.cos(half), math.sin(half), 0.0, 0.0),
            euler_rad=(bank_rad, 0.0, 0.0),
            euler_rate_rad_s=(0.3, 0.0, 0.0),
            altitude_m=1500.0,
            airspeed_mps=120.0,
            load_factor=1.0,
            phase="roll",
            position_L=loop_position(tick * dt_s),
        ),  # fmt: skip
        Reference(
            **head,
            p_WH=(p_WH[0], p_WH[1], p_WH[2] + 0.3),
            q_WH=q_WH,
            v_WH=ZERO3,
            omega_WH=ZERO3,
            f_H=(0.0, 0.0, 9.81),
        ),  # fmt: skip
        Command(
            **head,
            q=joints,
            qd=zeros7,
            qdd=zeros7,
            tau=zeros7,
            status=status,
            solve_time_us=120.0,
            active_constraints=(),
        ),  # fmt: skip
        PlantState(
            **head,
            q=joints,
            qd=(0.5,) * 7,
            tau=(1000.0,) * 7,
            p_WH=p_WH,
            q_WH=q_WH,
            f_H=(0.0, 0.1, 9.8),
            omega_H=(0.25, 0.0, 0.0),
        ),  # fmt: skip
    ]


def write_recording(path: Path, messages: list[Header]) -> Path:
    """An MCAP file in the recorder's format: one channel per topic (topic string), JSON
    messages with a JSON Schema named after the class, log_time = t_s in ns."""
    channels: dict[type, int] = {}
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        for msg in messages:
            cls = type(msg)
            if cls not in channels:
                schema_json = json.dumps(json_schema(cls)).encode()
                schema = writer.register_schema(cls.__name__, "jsonschema", schema_json)
                channels[cls] = writer.register_channel(cls.topic, "json", schema)
            t_ns = round(msg.t_s * 1e9)
            writer.add_message(channels[cls], log_time=t_ns, data=to_json(msg), publish_time=t_ns)
        writer.finish()
    return path
