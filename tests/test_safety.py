"""The safety layer: a table of injected faults, each caught before anything executes."""

from __future__ import annotations

import numpy as np
import pytest

from binomap_adapters.backend import ExecutionBackend, ExecutionLog, GripperState
from binomap_adapters.conformance.suite import bimanual_path, hand_frame, hand_pose
from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.errors import BinomapError, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, ArmJoints, JointTrajectory, Pose, PoseTrajectory
from binomap_core.robot.description import RobotAdapter
from binomap_planners.collision import collision_world
from binomap_planners.ik import BimanualIK
from binomap_planners.pipeline import WorldMotion, plan_joint_trajectory
from binomap_planners.safety import SafetySettings, check_trajectory, dense_configurations

ROBOTS = ("dual_panda", "dual_xarm6")
SELF_COLLIDING = {
    # a folded left arm found by a seeded search: a link touches its own base
    "dual_panda": [0.813, -0.844, -2.724, -3.09, 1.859, 3.481, 0.633],
    "dual_xarm6": [1.45, -0.465, 0.18, 6.042, 1.621, 1.891],
}


@pytest.fixture(scope="session", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> RobotAdapter:
    adapter: RobotAdapter = plugins.get("robot", request.param)
    return adapter


@pytest.fixture(scope="session")
def ik(robot: RobotAdapter) -> BimanualIK:
    return BimanualIK(robot)


@pytest.fixture(scope="session")
def sweep(robot: RobotAdapter, ik: BimanualIK) -> JointTrajectory:
    """The conformance suite's clean bimanual sweep, planned without the collision check."""
    return plan_joint_trajectory(robot, bimanual_path(robot, n=60), ik=ik, check=False).trajectory


def _joints(robot: RobotAdapter, t: np.ndarray, q: dict[str, np.ndarray]) -> JointTrajectory:
    arms = {}
    for arm in ARMS:
        v = np.gradient(q[arm], t, axis=0)
        arms[arm] = ArmJoints(
            joint_names=list(robot.embodiment.arms[arm].joint_names),
            positions=q[arm],
            velocities=v,
            accelerations=np.gradient(v, t, axis=0),
        )
    return JointTrajectory(times=t, arms=arms, robot=robot.name)


def _hold(robot: RobotAdapter, rate_hz: float = 100.0, edit=None) -> JointTrajectory:  # type: ignore[no-untyped-def]
    """Both arms at home for 1 s; ``edit(t, q_left)`` injects a fault into the left arm."""
    t = np.arange(0.0, 1.0 + 1e-9, 1.0 / rate_hz)
    q = {a: np.tile(robot.embodiment.arms[a].home, (len(t), 1)) for a in ARMS}
    if edit is not None:
        edit(t, q["left"])
    return _joints(robot, t, q)


def _line(robot: RobotAdapter, ik: BimanualIK, z_end: float, y: float = 0.10) -> JointTrajectory:
    """Both hands pointing down, descending (or rising) from 0.10 m to ``z_end`` [m] over 2 s."""
    t = np.linspace(0.0, 2.0, 25)
    motion = {}
    for arm in ARMS:
        side = 1.0 if arm == "left" else -1.0
        R = hand_frame(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]))
        z = np.linspace(0.10, z_end if arm == "left" else 0.10, len(t))
        poses = np.stack([hand_pose(R, np.array([0.0, side * y, zi])) for zi in z])
        motion[arm] = PoseTrajectory.from_matrices(t, robot.hand_to_tcp_world(poses))
    return plan_joint_trajectory(
        robot, WorldMotion(motion["left"], motion["right"]), ik=ik, check=False
    ).trajectory


def _caught(
    robot: RobotAdapter, traj: JointTrajectory, settings: SafetySettings | None = None
) -> UnsafeTrajectory:
    with pytest.raises(UnsafeTrajectory) as info:
        check_trajectory(robot, traj, settings)
    return info.value


def test_clean_trajectory_passes_with_margins(robot: RobotAdapter, sweep: JointTrajectory) -> None:
    report = check_trajectory(robot, sweep)
    assert report.safe and not report.overridden
    names = {c.check for c in report.checks}
    assert names >= {"position_limit", "velocity_limit", "acceleration_limit", "jerk_limit", "workspace"}
    assert names >= {"arm_arm_collision", "inter_arm_gap", "arm_table_collision"}
    assert all(c.margin >= -1e-6 * max(1.0, abs(c.limit)) for c in report.checks), report.checks
    assert report.configurations_checked >= 2


def test_fault_joint_jump_past_its_limit(robot: RobotAdapter) -> None:
    upper = robot.embodiment.arms["left"].upper[0]

    def jump(t: np.ndarray, q: np.ndarray) -> None:
        q[50:53, 0] = upper + 0.05

    err = _caught(robot, _hold(robot, edit=jump))
    assert (err.check, err.arm) == ("position_limit", "left")
    assert (
        err.time_s == pytest.approx(0.5) and err.value == pytest.approx(upper + 0.05) and err.limit == upper
    )


def test_fault_velocity_spike(robot: RobotAdapter) -> None:
    def spike(t: np.ndarray, q: np.ndarray) -> None:
        q[50, 0] += 0.05  # 5 rad/s for one sample, well inside the position limits

    err = _caught(robot, _hold(robot, edit=spike))
    assert (err.check, err.arm) == ("velocity_limit", "left") and 0.49 <= err.time_s <= 0.5
    assert (abs(err.value) >= 2.5 and "panda_joint1" in str(err)) or "joint1" in str(err)


def test_sampled_values_are_checked_not_only_the_declared_ones(robot: RobotAdapter) -> None:
    def spike(t: np.ndarray, q: np.ndarray) -> None:
        q[50, 0] += 0.05

    bad = _hold(robot, edit=spike)
    calm = {a: replace_arm(bad.arms[a]) for a in ARMS}
    err = _caught(robot, JointTrajectory(times=bad.times, arms=calm, robot=robot.name))
    assert (err.check, err.time_s, err.value) == ("velocity_limit", pytest.approx(0.5), pytest.approx(5.0))


def replace_arm(arm: ArmJoints) -> ArmJoints:
    """``arm`` with its declared velocities and accelerations zeroed."""
    zeros = np.zeros_like(arm.positions)
    return ArmJoints(
        joint_names=arm.joint_names, positions=arm.positions, velocities=zeros, accelerations=zeros
    )


def test_fault_acceleration_spike(robot: RobotAdapter) -> None:
    def velocity_step(t: np.ndarray, q: np.ndarray) -> None:
        q[:, 0] += np.maximum(t - 0.5, 0.0) * 1.0  # 1 rad/s from rest at once

    err = _caught(robot, _hold(robot, edit=velocity_step))
    assert (err.check, err.arm) == ("acceleration_limit", "left")
    assert 0.49 <= err.time_s <= 0.52 and abs(err.value) > err.limit


def test_fault_jerk_spike(robot: RobotAdapter) -> None:
    a0 = 0.5 * robot.embodiment.arms["left"].max_acceleration[0]

    def acceleration_step(t: np.ndarray, q: np.ndarray) -> None:
        q[:, 0] += 0.5 * a0 * np.maximum(t - 0.5, 0.0) ** 2

    err = _caught(robot, _hold(robot, rate_hz=500.0, edit=acceleration_step))
    assert (err.check, err.arm) == ("jerk_limit", "left")
    assert 0.498 <= err.time_s <= 0.51 and abs(err.value) > err.limit


def test_fault_arms_crossing(robot: RobotAdapter, ik: BimanualIK) -> None:
    crash = plan_joint_trajectory(
        robot, bimanual_path(robot, n=40, inward_m=0.08), ik=ik, check=False
    ).trajectory
    err = _caught(robot, crash, SafetySettings(min_arm_gap_m=0.0))
    assert (err.check, err.arm) == ("arm_arm_collision", "both") and err.value < 0.0
    gap = _caught(robot, crash)
    assert gap.check == "inter_arm_gap" and 0.0 <= gap.value < gap.limit and gap.time_s <= err.time_s


def test_fault_tcp_dipping_into_the_table(robot: RobotAdapter, ik: BimanualIK) -> None:
    dip = _line(robot, ik, z_end=-0.03)
    err = _caught(robot, dip)
    assert (err.check, err.arm) == ("workspace", "left") and err.value > 0.0
    table = _caught(robot, dip, SafetySettings(min_tcp_height_m=-0.5))
    assert (table.check, table.arm) == ("arm_table_collision", "left") and table.value < 0.0


def test_fault_workspace_exit(robot: RobotAdapter, ik: BimanualIK) -> None:
    settings = SafetySettings(workspace_headroom_m=0.10)
    box_top = robot.embodiment.workspaces["left"].upper[2] + settings.workspace_headroom_m
    err = _caught(robot, _line(robot, ik, z_end=box_top + 0.05), settings)
    assert (err.check, err.arm) == ("workspace", "left")
    assert 0.0 < err.value <= 0.06 and "task-frame" in str(err)


def test_fault_self_collision(robot: RobotAdapter) -> None:
    def fold(t: np.ndarray, q: np.ndarray) -> None:
        q[:] = SELF_COLLIDING[robot.name]

    err = _caught(
        robot, _hold(robot, edit=fold), SafetySettings(workspace_margin_m=5.0, workspace_headroom_m=5.0)
    )
    assert (err.check, err.arm, err.time_s) == ("self_collision", "left", 0.0) and err.value <= 0.0


def test_fault_tcp_too_fast_near_the_object(robot: RobotAdapter, sweep: JointTrajectory) -> None:
    world = collision_world(robot)
    world.set_configuration("left", sweep.arms["left"].positions[len(sweep.times) // 2])
    near = Pose(position=world.link_points("left")[-1], quaternion=[0.0, 0.0, 0.0, 1.0])
    err = _caught(robot, sweep, SafetySettings(object_pose=near, max_tcp_speed_near_object_mps=0.01))
    assert err.check == "tcp_speed_near_object" and err.value > 0.01
    far = Pose(position=near.position + np.array([0.0, 0.0, 2.0]), quaternion=near.quaternion)
    report = check_trajectory(
        robot, sweep, SafetySettings(object_pose=far, max_tcp_speed_near_object_mps=0.01)
    )
    assert [c.worst for c in report.checks if c.check == "tcp_speed_near_object"] == [0.0, 0.0]


def test_collision_samples_are_dense_enough_for_a_1cm_obstacle(
    robot: RobotAdapter, sweep: JointTrajectory
) -> None:
    sparse_idx = np.unique(np.r_[np.arange(0, len(sweep.times), 40), len(sweep.times) - 1])
    sparse = JointTrajectory(
        times=sweep.times[sparse_idx],
        arms={
            a: ArmJoints(
                joint_names=sweep.arms[a].joint_names,
                positions=sweep.arms[a].positions[sparse_idx],
                velocities=sweep.arms[a].velocities[sparse_idx],
                accelerations=sweep.arms[a].accelerations[sparse_idx],
            )
            for a in ARMS
        },
    )
    dense = dense_configurations(robot, sparse, 0.005)
    assert len(dense.times) > len(sparse.times)
    world = collision_world(robot)
    moved = 0.0
    previous = None
    for k in range(len(dense.times)):
        pts = []
        for arm in ARMS:
            world.set_configuration(arm, dense.q[arm][k])
            pts.append(world.link_points(arm))
        now = np.vstack(pts)
        if previous is not None:
            moved = max(moved, float(np.linalg.norm(now - previous, axis=1).max()))
        previous = now
    assert moved < 0.0075, f"a link moved {moved * 1000:.1f} mm between two checked configurations"


def test_a_collision_between_two_distant_samples_is_caught(robot: RobotAdapter) -> None:
    """Two samples 3 s apart, both collision-free, whose joint-space path hits something on the
    way (found by a seeded search): the interpolated configurations catch it."""
    loose = SafetySettings(workspace_margin_m=5.0, workspace_headroom_m=5.0, min_tcp_height_m=-5.0)
    spec = robot.embodiment.arms["left"]
    home = {a: robot.embodiment.arms[a].home for a in ARMS}
    t = np.array([0.0, 3.0])

    def held(q_left: np.ndarray) -> JointTrajectory:
        return _joints(robot, t, {"left": np.stack([q_left, q_left]), "right": np.stack([home["right"]] * 2)})

    def safe(traj: JointTrajectory) -> bool:
        try:
            check_trajectory(robot, traj, loose)
        except UnsafeTrajectory:
            return False
        return True

    rng = np.random.default_rng(5)
    for _ in range(2000):
        q_a = np.clip(home["left"] + rng.uniform(-2.5, 2.5, spec.dof), spec.lower, spec.upper)
        q_b = np.clip(home["left"] + rng.uniform(-2.5, 2.5, spec.dof), spec.lower, spec.upper)
        if safe(held(q_a)) and safe(held(q_b)) and not safe(held((q_a + q_b) / 2)):
            break
    else:
        pytest.fail("no pair of free configurations with a colliding midpoint found")
    traj = _joints(robot, t, {"left": np.stack([q_a, q_b]), "right": np.stack([home["right"]] * 2)})
    err = _caught(robot, traj, loose)
    assert err.check.endswith(("collision", "gap")) and 0.0 < err.time_s < 3.0


class _FakeRealArms(ExecutionBackend):
    """A 'real' backend that records whether anything was sent."""

    def __init__(self, adapter: RobotAdapter) -> None:
        self.adapter = adapter
        self.sent = 0

    def reset(self, seed: int = 0) -> None:
        self.sent = 0

    def execute(self, trajectory: JointTrajectory) -> ExecutionLog:
        self.sent += 1
        return ExecutionLog(np.zeros(0), {}, {}, {}, ())

    def stop(self) -> None:
        self.sent = -1

    def open_gripper(self, arm: Arm) -> GripperState:
        return GripperState(0.08, 0.08)

    def close_gripper(
        self, arm: Arm, width_m: float | None = None, force_n: float | None = None
    ) -> GripperState:
        return GripperState(width_m or 0.0, width_m or 0.0)


def test_every_backend_checks_before_executing_and_real_ones_cannot_override(
    robot: RobotAdapter, sweep: JointTrajectory
) -> None:
    def spike(t: np.ndarray, q: np.ndarray) -> None:
        q[50, 0] += 0.05

    bad = _hold(robot, edit=spike)
    real = _FakeRealArms(robot)
    assert real.kind == "real"
    with pytest.raises(UnsafeTrajectory, match="velocity_limit"):
        real.execute(bad)
    assert real.sent == 0
    real.safety = SafetySettings(allow_override=True)
    with pytest.raises(BinomapError, match="cannot be overridden on a real backend"):
        real.execute(bad)
    assert real.sent == 0
    real.safety = SafetySettings()
    real.execute(sweep)
    assert real.sent == 1


def test_simulation_refuses_unsafe_trajectories_unless_overridden(robot: RobotAdapter) -> None:
    def spike(t: np.ndarray, q: np.ndarray) -> None:
        q[50, 0] += 0.05

    bad = _hold(robot, edit=spike)
    sim = SimBackend(robot)
    try:
        assert sim.kind == "simulation"
        with pytest.raises(UnsafeTrajectory, match="velocity_limit"):
            sim.execute(bad)
        assert sim.time_s == 0.0, "the simulation stepped before the check"
        sim.safety = SafetySettings(allow_override=True)
        report = sim.check(bad)
        assert report.overridden and report.violations[0].check == "velocity_limit" and not report.safe
        log = sim.execute(bad)
        assert len(log.times) == len(bad.times)
    finally:
        sim.close()


def test_a_backend_must_declare_a_known_kind() -> None:
    with pytest.raises(TypeError, match="kind"):
        type("Odd", (_FakeRealArms,), {"kind": "hardware"})


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError):
        SafetySettings(max_step_m=0.0)
    with pytest.raises(ValueError):
        SafetySettings(min_arm_gap_m=1.0)
