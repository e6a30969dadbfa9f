"""Executing a joint trajectory with frames rendered along the way, without changing its physics."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from binomap_adapters.backend import ExecutionLog
from binomap_adapters.sim.backend import SimBackend
from binomap_core.models import JointTrajectory

Guard = Callable[[float], bool]
"""A guarded move's stop condition: called after every physics step with the time since the
motion's start [s]; the motion stops once it returns True."""


def either(first: Guard, second: Guard) -> Guard:
    """A guard that holds when ``first`` does, or else when ``second`` does (``second`` is not
    asked once ``first`` holds, so ``first`` sees every step as it would alone)."""
    return lambda t: first(t) or second(t)


class Recorder(Protocol):
    """Something that renders a frame of the world when asked (a video's frame recorder)."""

    def capture(self) -> None:
        """Render one frame now."""


def execute_recorded(
    backend: SimBackend,
    traj: JointTrajectory,
    frame_period_s: float | None,
    recorder: Recorder | None,
    until: Guard | None = None,
) -> ExecutionLog:
    """Execute ``traj`` in one run of the backend; with a recorder, a frame first and then one after
    the first physics step at or past every ``frame_period_s`` [s]. With ``until``, the execution
    stops (the arms hold where they are) after the first physics step at which ``until(t)`` is true:
    a guarded move, e.g. a descent that ends when the carried object touches down.

    The frames are rendered between physics steps, so the rollout is the one that runs without a
    video (splitting the execution into chunks would repeat each chunk's first step).

    Returns the log of the whole execution.
    """
    recording = recorder is not None and frame_period_s is not None
    if not recording and until is None:
        return backend.execute(traj)
    period = frame_period_s or 0.0
    due = period

    def after_step(t: float) -> None:
        nonlocal due
        if recording and t >= due - 1e-9:
            assert recorder is not None
            recorder.capture()
            while due <= t + 1e-9:
                due += period
        if until is not None and until(t):
            backend.stop()

    if recording:
        assert recorder is not None
        recorder.capture()
    return backend.execute(traj, after_step=after_step)
