"""Time of the safety layer (:func:`check_trajectory`) on a 10 s trajectory at 100 Hz, both robots.

Run: ``.venv/bin/python benchmarks/bench_safety.py``
"""

from __future__ import annotations

import time

import numpy as np

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_adapters.conformance.suite import bimanual_path
from binomap_core import plugins
from binomap_core.models import PoseTrajectory
from binomap_planners.pipeline import WorldMotion, plan_joint_trajectory
from binomap_planners.safety import check_trajectory

REPEATS = 5


def ten_seconds(robot: object) -> WorldMotion:
    """The conformance sweep stretched to 10 s."""
    path = bimanual_path(robot)  # type: ignore[arg-type]
    t = np.linspace(0.0, 10.0, len(path.left.times))
    return WorldMotion(
        *(
            PoseTrajectory(times=t, positions=p.positions, quaternions=p.quaternions)
            for p in (path.left, path.right)
        )
    )


def main() -> None:
    for name in ("dual_panda", "dual_xarm6"):
        robot = plugins.get("robot", name)
        traj = plan_joint_trajectory(robot, ten_seconds(robot), check=False).trajectory
        check_trajectory(robot, traj)  # builds the cached kinematic world
        times = []
        for _ in range(REPEATS):
            tic = time.perf_counter()
            report = check_trajectory(robot, traj)
            times.append(time.perf_counter() - tic)
        print(
            f"{name}: {len(traj.times)} samples over {traj.duration:.2f} s, "
            f"{report.configurations_checked} collision configurations: "
            f"median {np.median(times) * 1000:.0f} ms, min {min(times) * 1000:.0f} ms ({REPEATS} runs)"
        )


if __name__ == "__main__":
    main()
