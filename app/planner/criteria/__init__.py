"""Criteria of the planner QP (paper section IV), one file each, stacked as eq. 35."""

from app.planner.criteria.base import Criterion
from app.planner.criteria.joint_tracking import JointTracking
from app.planner.criteria.nullspace_damping import NullspaceDamping
from app.planner.criteria.posture import PostureTask
from app.planner.criteria.regularization import Regularization
from app.planner.criteria.tracking import HeadTracking

__all__ = [
    "Criterion",
    "HeadTracking",
    "JointTracking",
    "NullspaceDamping",
    "PostureTask",
    "Regularization",
]
