"""Benchmark the robot adapters: IK per waypoint per arm, ruckig per segment, a 200-waypoint
bimanual primitive -> timed JointTrajectory (no safety checks), and simulation speed (camera off,
with logging and per-step contact recording; also with the pre-execution safety check).

Run: ``.venv/bin/python benchmarks/bench_adapters.py`` (prints a markdown table and JSON).
"""

from __future__ import annotations

import json
import time

import numpy as np

import binomap_core.sensing.bullet  # noqa: F401  (first: PyBullet imported without its banner)
from binomap_adapters.conformance.suite import PATH_WAYPOINTS, bimanual_path
from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.models import ARMS
from binomap_planners.ik import BimanualIK
from binomap_planners.pipeline import plan_joint_trajectory, tcp_targets
from binomap_planners.timing import time_joint_path

REPEATS = 5
SIM_STEPS = 2400


def bench(name: str) -> dict[str, float]:
    robot = plugins.get("robot", name)
    ik = BimanualIK(robot)
    motion = bimanual_path(robot)
    targets = tcp_targets(robot, motion)
    ik.solve(targets)
    ik_s = []
    for _ in range(REPEATS):
        tic = time.perf_counter()
        res = ik.solve(targets)
        ik_s.append((time.perf_counter() - tic) / (2 * PATH_WAYPOINTS))
    timed = time_joint_path(robot, {a: res[a].q for a in ARMS}, motion.left.times)
    plan_s = []
    for _ in range(REPEATS):
        tic = time.perf_counter()
        planned = plan_joint_trajectory(robot, motion, ik=ik, check=False)
        plan_s.append(time.perf_counter() - tic)
    sim = SimBackend(robot)
    tic = time.perf_counter()
    sim.step(SIM_STEPS)
    idle = time.perf_counter() - tic
    sim.reset(0)
    for arm in ARMS:
        sim.set_arm_joints(arm, planned.trajectory.arms[arm].positions[0])
    # Physics + logging only: the safety layer that wraps every execute() is benchmarked apart.
    tic = time.perf_counter()
    log = type(sim).execute.__wrapped__(sim, planned.trajectory)
    run = time.perf_counter() - tic
    steps = round(float(log.times[-1]) / sim.physics.timestep_s)
    sim.check(planned.trajectory)  # builds the cached collision world outside the timing
    sim.reset(0)
    for arm in ARMS:
        sim.set_arm_joints(arm, planned.trajectory.arms[arm].positions[0])
    tic = time.perf_counter()
    sim.execute(planned.trajectory)
    run_checked = time.perf_counter() - tic
    sim.close()
    return {
        "ik_ms_per_waypoint_per_arm": 1e3 * float(np.median(ik_s)),
        "ruckig_us_per_segment": 1e6 * timed.calculation_time_s / (PATH_WAYPOINTS - 1),
        "plan_200_waypoints_ms": 1e3 * float(np.median(plan_s)),
        "sim_steps_per_s_idle": SIM_STEPS / idle,
        "sim_steps_per_s_executing": steps / run,
        "sim_real_time_factor_executing": steps * sim.physics.timestep_s / run,
        "sim_real_time_factor_executing_with_safety_check": steps * sim.physics.timestep_s / run_checked,
    }


def main() -> None:
    results = {name: bench(name) for name in ("dual_panda", "dual_xarm6")}
    keys = list(next(iter(results.values())))
    print("| metric | " + " | ".join(results) + " |")
    print("|---|" + "---|" * len(results))
    for k in keys:
        print(f"| {k} | " + " | ".join(f"{results[n][k]:.3g}" for n in results) + " |")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
