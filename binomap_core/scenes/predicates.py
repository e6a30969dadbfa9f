"""Predicates on a body's pose and motion: orientation class, in-plane displacement, rest; and
settling (what a body rests on: :mod:`binomap_core.scenes.state`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pybullet as p

from binomap_core.objects.category import UP_AXIS, link_pose

Orientation = Literal["upright", "inverted", "lying", "tilted"]

DEFAULT_TOLERANCE_DEG = 15.0
"""Default tolerance of the orientation classes [deg]."""


def tilt_deg(link_T: np.ndarray) -> float:
    """Angle between the body's up axis and world +z [deg] (0 upright, 180 inverted)."""
    up = link_T[:3, :3] @ UP_AXIS
    return math.degrees(math.acos(float(np.clip(up[2], -1.0, 1.0))))


def orientation_class(link_T: np.ndarray, tolerance_deg: float = DEFAULT_TOLERANCE_DEG) -> Orientation:
    """``upright`` (tilt <= tol), ``inverted`` (>= 180 - tol), ``lying`` (within tol of 90) or ``tilted``."""
    tilt = tilt_deg(link_T)
    if tilt <= tolerance_deg:
        return "upright"
    if tilt >= 180.0 - tolerance_deg:
        return "inverted"
    if abs(tilt - 90.0) <= tolerance_deg:
        return "lying"
    return "tilted"


def body_orientation(
    client_id: int, body_id: int, tolerance_deg: float = DEFAULT_TOLERANCE_DEG
) -> Orientation:
    """:func:`orientation_class` of a body's link frame (not its centre-of-mass frame)."""
    return orientation_class(link_pose(client_id, body_id), tolerance_deg)


@dataclass(frozen=True)
class PlaneMotion:
    """In-plane displacement between two link poses: dx, dy [m] of the link origin and yaw [rad] of
    the body's x axis projected on the table."""

    dx: float
    dy: float
    yaw: float

    @property
    def distance(self) -> float:
        """In-plane distance moved [m]."""
        return math.hypot(self.dx, self.dy)


def plane_motion(before: np.ndarray, after: np.ndarray) -> PlaneMotion:
    """:class:`PlaneMotion` from 4x4 link pose ``before`` to ``after``."""
    d = after[:3, 3] - before[:3, 3]
    a, b = before[:3, 0], after[:3, 0]
    yaw = math.atan2(b[1], b[0]) - math.atan2(a[1], a[0])
    return PlaneMotion(float(d[0]), float(d[1]), math.atan2(math.sin(yaw), math.cos(yaw)))


REST_LINEAR_M_S = 0.005
"""Speed of a body's centre of mass above which it is moving [m/s]."""
REST_ANGULAR_RAD_S = 0.05
"""Rotation rate of a body above which it is moving [rad/s]."""


def is_moving(
    client_id: int,
    body_id: int,
    linear_m_s: float = REST_LINEAR_M_S,
    angular_rad_s: float = REST_ANGULAR_RAD_S,
) -> bool:
    """Whether the body's speed exceeds ``linear_m_s`` [m/s] or its rotation rate ``angular_rad_s`` [rad/s]."""
    lin, ang = p.getBaseVelocity(body_id, physicsClientId=client_id)
    return bool(np.linalg.norm(lin) > linear_m_s or np.linalg.norm(ang) > angular_rad_s)


@dataclass(frozen=True)
class SettleResult:
    """``at_rest``: every body stayed still for the rest duration; ``time_s``: simulated time [s]."""

    at_rest: bool
    time_s: float


def settle(
    client_id: int,
    body_ids: Sequence[int],
    timestep_s: float,
    rest_duration_s: float = 0.5,
    max_time_s: float = 5.0,
) -> SettleResult:
    """Step the simulation until all bodies have been at rest for ``rest_duration_s`` [s] (a round
    object balanced for an instant does not count), or ``max_time_s`` [s] has passed."""
    still, t = 0.0, 0.0
    while t < max_time_s:
        p.stepSimulation(physicsClientId=client_id)
        t += timestep_s
        still = 0.0 if any(is_moving(client_id, b) for b in body_ids) else still + timestep_s
        if still >= rest_duration_s:
            return SettleResult(True, t)
    return SettleResult(False, t)
