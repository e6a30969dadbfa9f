"""Executing a joint trajectory with frames rendered along the way, without changing its physics."""

from __future__ import annotations

from binomap_adapters.backend import ContactRecord
from binomap_adapters.sim.backend import SimBackend
from binomap_core.models import JointTrajectory
from binomap_core.runtime.execution.video import FrameRecorder


def execute_recorded(
    backend: SimBackend, traj: JointTrajectory, frame_period_s: float | None, recorder: FrameRecorder | None
) -> tuple[ContactRecord, ...]:
    """Execute ``traj`` in one run of the backend; with a recorder, a frame first and then one after
    the first physics step at or past every ``frame_period_s`` [s].

    The frames are rendered between physics steps, so the rollout is the one that runs without a
    video (splitting the execution into chunks would repeat each chunk's first step).

    Returns the contacts of the whole execution (peak force per body pair [N]).
    """
    if recorder is None or frame_period_s is None:
        return backend.execute(traj).contacts
    period = frame_period_s
    due = period

    def after_step(t: float) -> None:
        nonlocal due
        if t >= due - 1e-9:
            recorder.capture()
            while due <= t + 1e-9:
                due += period

    recorder.capture()
    return backend.execute(traj, after_step=after_step).contacts
