"""Export a :class:`JointTrajectory` for a real controller: CSV, or JSON shaped like ROS 2
``trajectory_msgs/msg/JointTrajectory``. Joint columns are named ``<arm>/<joint>``."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any, Literal

import numpy as np

from binomap_core.errors import ConfigError
from binomap_core.io import write_json, write_text
from binomap_core.models import JointTrajectory

Format = Literal["csv", "ros2"]
FORMATS: tuple[Format, ...] = ("csv", "ros2")


def joint_columns(trajectory: JointTrajectory) -> list[str]:
    """Column names ``<arm>/<joint>`` of every arm, in arm order."""
    return [f"{arm}/{j}" for arm, a in trajectory.arms.items() for j in a.joint_names]


def _stack(trajectory: JointTrajectory, what: str) -> np.ndarray:
    return np.concatenate([getattr(a, what) for a in trajectory.arms.values()], axis=1)


def to_csv(trajectory: JointTrajectory) -> str:
    """CSV text: ``time_s``, then ``pos:``/``vel:``/``acc:`` columns per joint [s, rad, rad/s, rad/s^2]."""
    cols = joint_columns(trajectory)
    header = ["time_s"] + [f"{k}:{c}" for k in ("pos", "vel", "acc") for c in cols]
    data = np.column_stack(
        [
            trajectory.times,
            _stack(trajectory, "positions"),
            _stack(trajectory, "velocities"),
            _stack(trajectory, "accelerations"),
        ]
    )
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in data:
        buf.write(",".join(repr(float(v)) for v in row) + "\n")
    return buf.getvalue()


def _duration(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def to_ros2(trajectory: JointTrajectory, frame_id: str = "world") -> dict[str, Any]:
    """A dict shaped like ROS 2 ``trajectory_msgs/msg/JointTrajectory`` (header stamp zero:
    start on receipt), ``time_from_start`` relative to the first sample."""
    P, V, A = (_stack(trajectory, w) for w in ("positions", "velocities", "accelerations"))
    t0 = float(trajectory.times[0])
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
        "joint_names": joint_columns(trajectory),
        "points": [
            {
                "positions": P[k].tolist(),
                "velocities": V[k].tolist(),
                "accelerations": A[k].tolist(),
                "effort": [],
                "time_from_start": _duration(float(t) - t0),
            }
            for k, t in enumerate(trajectory.times)
        ],
    }


def export_trajectory(
    trajectory: JointTrajectory, path: str | Path, fmt: Format, *, force: bool = False
) -> None:
    """Write ``trajectory`` to ``path`` atomically as ``csv`` or ``ros2`` JSON.

    Raises:
        ConfigError: unknown format.
        OutputExistsError: ``path`` exists and ``force`` is false.
    """
    if fmt == "csv":
        write_text(path, to_csv(trajectory), force=force)
    elif fmt == "ros2":
        write_json(path, to_ros2(trajectory), force=force)
    else:
        raise ConfigError(f"unknown export format '{fmt}'", field="format", choices=FORMATS, value=fmt)
