"""A rod driven through a world by velocity, so that contact alone knocks an object over or away.

The rod is a vertical cylinder, a dynamic body of its own. Each physics step its base velocity is
set to follow a path: the path's velocity plus a correction towards the path's position (and
towards upright), so that gravity and the contacts bend it only a little. The object it meets is
never touched from code: what moves it is the contact solver, as with the fingers. Setting the
rod's pose each step instead would push it into the object and let the solver resolve a
penetration with an impulse, not a push.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet
from scipy.spatial.transform import Rotation

from binomap_adapters.sim.backend import SimBackend
from binomap_core.runtime.world.stepping import Recorder

ROD_LABEL = "rod"
"""The rod's contact label while it exists."""
ROD_RADIUS_M = 0.01
"""The rod's radius [m]."""
ROD_LENGTH_M = 0.30
"""The rod's length [m]."""
ROD_MASS_KG = 2.0
"""The rod's mass [kg]: heavy enough that a light object barely slows it."""
TRACK_GAIN_1_S = 20.0
"""Gain of the correction towards the path's position and towards upright [1/s]."""
LIFT_M = 0.35
"""How far the rod rises at the end of its stroke, out of every contact, before it is removed [m]."""


@dataclass(frozen=True)
class RodPush:
    """What a rod's run did.

    Fields:
        touched: whether the rod touched the object.
        peak_force_n: the largest summed normal force between the rod and the object in one step [N].
        duration_s: the run's duration, stroke and lift [s].
        max_deviation_m: the largest distance of the rod's base from its path [m].
    """

    touched: bool
    peak_force_n: float
    duration_s: float
    max_deviation_m: float


def _path(start: np.ndarray, end: np.ndarray, speed_m_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The waypoints (K,3) [m] of the stroke from ``start`` to ``end`` and of the lift after it, and
    the times (K,) [s] at which the rod passes them at ``speed_m_s`` [m/s]."""
    lifted = end + np.array([0.0, 0.0, LIFT_M])
    points = np.stack([start, end, lifted])
    lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return points, np.concatenate([[0.0], np.cumsum(lengths) / speed_m_s])


def drive_rod(
    backend: SimBackend,
    target_body: int,
    start: np.ndarray,
    end: np.ndarray,
    speed_m_s: float,
    frame_period_s: float | None = None,
    recorder: Recorder | None = None,
) -> RodPush:
    """Drive a rod whose bottom end runs from ``start`` to ``end`` (world, (3,) [m]) at ``speed_m_s``
    [m/s], then lifts :data:`LIFT_M` up, and remove it; report its contacts with ``target_body``.
    With a ``recorder``, a frame every ``frame_period_s`` [s]."""
    client = backend.client
    half = 0.5 * ROD_LENGTH_M
    shape = client.createCollisionShape(pybullet.GEOM_CYLINDER, radius=ROD_RADIUS_M, height=ROD_LENGTH_M)
    look = client.createVisualShape(
        pybullet.GEOM_CYLINDER, radius=ROD_RADIUS_M, length=ROD_LENGTH_M, rgbaColor=[0.8, 0.1, 0.1, 1.0]
    )
    up = np.array([0.0, 0.0, half])
    rod = client.createMultiBody(ROD_MASS_KG, shape, look, basePosition=(start + up).tolist())
    backend.labels[rod] = ROD_LABEL
    points, times = _path(start + up, end + up, speed_m_s)
    dt = backend.physics.timestep_s
    peak, deviation, t, due = 0.0, 0.0, 0.0, 0.0
    try:
        while t < times[-1]:
            leg = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
            span = times[leg + 1] - times[leg]
            velocity = (points[leg + 1] - points[leg]) / span
            reference = points[leg] + velocity * (t - times[leg])
            position, orientation = client.getBasePositionAndOrientation(rod)
            error = reference - np.asarray(position)
            deviation = max(deviation, float(np.linalg.norm(error)))
            tilt = Rotation.from_quat(orientation).as_rotvec()
            client.resetBaseVelocity(
                rod, (velocity + TRACK_GAIN_1_S * error).tolist(), (-TRACK_GAIN_1_S * tilt).tolist()
            )
            backend.step()
            t += dt
            force = sum(c[9] for c in client.getContactPoints(rod, target_body))
            peak = max(peak, float(force))
            if recorder is not None and frame_period_s is not None and t >= due:
                recorder.capture()
                due += frame_period_s
    finally:
        client.removeBody(rod)
        backend.labels.pop(rod, None)
    return RodPush(peak > 0.0, peak, t, deviation)
