"""Executing a joint trajectory in chunks, so that frames can be rendered between them."""

from __future__ import annotations

import itertools

import numpy as np

from binomap_adapters.backend import ContactRecord
from binomap_adapters.sim.backend import SimBackend
from binomap_core.execution.video import FrameRecorder
from binomap_core.models import ArmJoints, JointTrajectory


def _slice(traj: JointTrajectory, start: int, stop: int) -> JointTrajectory:
    sl = slice(start, stop)
    arms = {
        name: ArmJoints(
            joint_names=list(a.joint_names),
            positions=a.positions[sl],
            velocities=a.velocities[sl],
            accelerations=a.accelerations[sl],
        )
        for name, a in traj.arms.items()
    }
    return JointTrajectory(times=traj.times[sl], arms=arms, robot=traj.robot)


def execute_in_chunks(
    backend: SimBackend, traj: JointTrajectory, frame_period_s: float | None, recorder: FrameRecorder | None
) -> tuple[ContactRecord, ...]:
    """Execute ``traj``; with a recorder, in chunks of ``frame_period_s`` [s] with a frame after each.

    Returns the contacts of the whole execution (peak force per body pair [N]).
    """
    if recorder is None or frame_period_s is None:
        return backend.execute(traj).contacts
    times = traj.times
    bounds = [0]
    while bounds[-1] < len(times) - 1:
        nxt = int(np.searchsorted(times, times[bounds[-1]] + frame_period_s))
        bounds.append(min(max(nxt, bounds[-1] + 1), len(times) - 1))
    peaks: dict[tuple[str, str], ContactRecord] = {}
    recorder.capture()
    for a, b in itertools.pairwise(bounds):
        for rec in backend.execute(_slice(traj, a, b + 1)).contacts:
            key = (rec.body_a, rec.body_b)
            if key not in peaks or rec.peak_normal_force_n > peaks[key].peak_normal_force_n:
                peaks[key] = rec
        recorder.capture()
    return tuple(peaks.values())
