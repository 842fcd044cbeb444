"""Constraints of the planner QP (paper section III), one file each."""

from app.planner.constraints.acceleration import AccelerationLimit
from app.planner.constraints.base import BoxLimit, RowLimit
from app.planner.constraints.hardware_stop import HardwareStopLimit
from app.planner.constraints.position import PositionLimit
from app.planner.constraints.speed import SpeedLimit
from app.planner.constraints.torque import TorqueLimit

__all__ = [
    "AccelerationLimit",
    "BoxLimit",
    "HardwareStopLimit",
    "PositionLimit",
    "RowLimit",
    "SpeedLimit",
    "TorqueLimit",
]
