"""The robot-adapter conformance suite. Run it with ``pytest --binomap-robot NAME`` or
``binomap conformance NAME``; every test takes the robot named on the command line."""

from __future__ import annotations

import itertools

import numpy as np
import pybullet
import pytest
from scipy.spatial.transform import Rotation

from binomap_adapters.sim.backend import SimBackend
from binomap_core import plugins
from binomap_core.errors import UnreachablePose, UnsafeTrajectory
from binomap_core.models import ARMS, Arm, PoseTrajectory
from binomap_core.robot.description import RobotAdapter
from binomap_planners.collision import QUERY_RANGE_M, CollisionWorld, check_collisions, collision_world
from binomap_planners.ik import BimanualIK
from binomap_planners.pipeline import PlannedMotion, WorldMotion, plan_joint_trajectory

FK_TOLERANCE_M = 1e-4
REACH_TOLERANCE_M = 1e-3
REACH_TOLERANCE_RAD = np.radians(0.5)
PATH_WAYPOINTS = 200
VERTICAL_HEIGHTS_M = (0.03, 0.15)
HORIZONTAL_HEIGHTS_M = (0.06, 0.15)
HOME_ARM_GAP_M = 0.05
"""Smallest distance between the two arms at home: the hands must be well apart [m]."""
JAW_GAP_TOLERANCE_M = 1e-3
"""How close the jaws' measured gap must come to the width a gripper command asked for [m]."""
GRIP_FORCES_N = (10.0, 40.0)
"""Jaw forces the force-limited close is checked at [N]."""
GRIP_FORCE_TOLERANCE = 0.15
"""Largest relative error of the force each jaw presses a held block with [-]."""
GRIP_HOLD_S = 0.1
"""How long the jaws hold the block before its contact forces are read [s]."""


def hand_frame(v_x: np.ndarray, v_y: np.ndarray) -> np.ndarray:
    """Algorithm 1's hand frame [v_x v_y v_x×v_y] as a 3x3 rotation (v_y approach, v_x closing)."""
    return np.column_stack([v_x, v_y, np.cross(v_x, v_y)])


def grid_orientations(arm: Arm) -> dict[str, tuple[np.ndarray, tuple[float, ...]]]:
    """Hand orientations (task frame) the skills need, with the heights they are tested at [m]."""
    side = 1.0 if arm == "left" else -1.0
    x, y, z = np.eye(3)
    return {
        "vertical": (hand_frame(x, -z), VERTICAL_HEIGHTS_M),
        "horizontal_inward": (hand_frame(x, -side * y), HORIZONTAL_HEIGHTS_M),
        "horizontal_forward": (hand_frame(y, x), HORIZONTAL_HEIGHTS_M),
    }


def hand_pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


@pytest.fixture(scope="session")
def robot(robot_name: str) -> RobotAdapter:
    adapter: RobotAdapter = plugins.get("robot", robot_name)
    return adapter


@pytest.fixture(scope="session")
def ik(robot: RobotAdapter) -> BimanualIK:
    return BimanualIK(robot)


@pytest.fixture(scope="session")
def sim(robot: RobotAdapter) -> SimBackend:
    return SimBackend(robot)


def bimanual_path(robot: RobotAdapter, n: int = PATH_WAYPOINTS, inward_m: float = 0.0) -> WorldMotion:
    """A 200-waypoint bimanual sweep in the task frame: both hands pitched 45° down towards each
    other, moving forward and back over the placement region while rising and lowering."""
    t = np.linspace(0.0, 6.0, n)
    s = np.linspace(0.0, 2.0 * np.pi, n)
    motion = {}
    for arm in ARMS:
        side = 1.0 if arm == "left" else -1.0
        v_y = np.array([0.0, -side, -1.0]) / np.sqrt(2.0)
        R = hand_frame(np.array([1.0, 0.0, 0.0]), v_y)
        poses = np.stack(
            [
                hand_pose(
                    R,
                    np.array(
                        [
                            0.12 * np.sin(a),
                            side * (0.06 - inward_m * np.sin(a / 2)),
                            0.10 + 0.05 * np.sin(2 * a),
                        ]
                    ),
                )
                for a in s
            ]
        )
        motion[arm] = PoseTrajectory.from_matrices(t, robot.hand_to_tcp_world(poses))
    return WorldMotion(motion["left"], motion["right"])


@pytest.fixture(scope="session")
def planned(robot: RobotAdapter, ik: BimanualIK) -> PlannedMotion:
    return plan_joint_trajectory(robot, bimanual_path(robot), ik=ik)


def test_adapter_loads_and_limits_are_sane(robot: RobotAdapter) -> None:
    emb = robot.embodiment
    assert emb.name == robot.name
    for arm in ARMS:
        spec = emb.arms[arm]
        assert spec.dof >= 6
        assert np.all(spec.upper - spec.lower > 0.5), "a joint range is below 0.5 rad"
        assert np.all(spec.max_velocity <= 10.0) and np.all(spec.max_acceleration <= 100.0)
        assert np.all(spec.max_jerk <= 20000.0)
        assert 0.03 <= float(np.linalg.norm(spec.tcp_offset[:3, 3])) <= 0.3, "TCP offset should be 3-30 cm"
        box = emb.workspaces[arm]
        side = 1.0 if arm == "left" else -1.0
        assert side * box.upper[1] > 0.0 or side * box.lower[1] > 0.0, f"{arm} workspace is on the wrong side"
        base_task = np.linalg.inv(robot.task_to_world()) @ emb.base_poses[arm].matrix()
        assert side * base_task[1, 3] > 0.0, (
            f"the {arm} arm's base must be on the {arm} (y {'+' if side > 0 else '-'}) side"
        )


def test_forward_kinematics_placo_matches_pybullet(
    robot: RobotAdapter, ik: BimanualIK, sim: SimBackend
) -> None:
    rng = np.random.default_rng(7)
    for arm in ARMS:
        spec = robot.embodiment.arms[arm]
        for _ in range(5):
            q = rng.uniform(spec.lower, spec.upper)
            sim.set_arm_joints(arm, q)
            T_pb = sim.link_pose(arm) @ spec.tcp_offset
            T_pl = ik.arms[arm].fk(q)
            assert np.linalg.norm(T_pb[:3, 3] - T_pl[:3, 3]) < FK_TOLERANCE_M
            assert np.allclose(T_pb[:3, :3], T_pl[:3, :3], atol=1e-5)
    sim.reset(0)


def test_reachability_grid_vertical_and_horizontal_at_table_height(
    robot: RobotAdapter, ik: BimanualIK
) -> None:
    failures = []
    count = 0
    for arm in ARMS:
        box = robot.embodiment.workspaces[arm]
        xs = np.linspace(box.lower[0], box.upper[0], 3)
        ys = np.linspace(box.lower[1], box.upper[1], 3)
        for name, (R, heights) in grid_orientations(arm).items():
            for x, y, z in itertools.product(xs, ys, heights):
                count += 1
                target = robot.hand_to_tcp_world(hand_pose(R, np.array([x, y, z]))[None])
                try:
                    q = ik.arms[arm].solve_path(target).q[0]
                except UnreachablePose as exc:
                    failures.append(f"{arm} {name} ({x:+.2f}, {y:+.2f}, {z:.2f}): {exc}")
                    continue
                T = ik.arms[arm].fk(q)
                err_p = float(np.linalg.norm(T[:3, 3] - target[0, :3, 3]))
                err_o = float(np.arccos(np.clip((np.trace(T[:3, :3].T @ target[0, :3, :3]) - 1) / 2, -1, 1)))
                if err_p > REACH_TOLERANCE_M or err_o > REACH_TOLERANCE_RAD:
                    failures.append(f"{arm} {name} ({x:+.2f}, {y:+.2f}, {z:.2f}): {err_p * 1e3:.2f} mm")
    assert count >= 100
    assert not failures, f"{len(failures)}/{count} grid poses unreachable:\n" + "\n".join(failures)


def structural_self_distance(world: CollisionWorld, arm: Arm) -> float:
    """Smallest distance [m] (capped at the query range) between two links of ``arm`` with at least
    two of its joints between them, at the world's current configuration."""
    c, body = world.client, world.bodies[arm]
    dists = [
        p[8]
        for a, b in world.structural_pairs(arm)
        for p in c.getClosestPoints(body, body, QUERY_RANGE_M, linkIndexA=a, linkIndexB=b)
    ]
    return min(dists, default=QUERY_RANGE_M)


def test_home_is_collision_free(robot: RobotAdapter) -> None:
    world = collision_world(robot)
    for arm in ARMS:
        world.set_configuration(arm, robot.embodiment.arms[arm].home)
    gap = world.distance(world.bodies["left"], world.bodies["right"])
    assert gap >= HOME_ARM_GAP_M, f"the arms are {gap * 1e3:.1f} mm apart at home"
    for arm in ARMS:
        assert world.distance(world.bodies[arm], world.table) > 0.0, (
            f"the {arm} arm touches the table at home"
        )
        d = structural_self_distance(world, arm)
        assert d > 0.0, f"the {arm} arm collides with itself at home ({d * 1e3:.1f} mm)"


def test_200_waypoint_path_maps_without_joint_jumps(
    robot: RobotAdapter, ik: BimanualIK, planned: PlannedMotion
) -> None:
    for arm in ARMS:
        q = planned.ik[arm].q
        assert q.shape == (PATH_WAYPOINTS, robot.embodiment.arms[arm].dof)
        assert float(np.max(np.abs(np.diff(q, axis=0)))) <= ik.settings.max_joint_step_rad
        assert float(np.max(planned.ik[arm].position_residual_m)) <= ik.settings.position_tolerance_m


def test_sampled_trajectory_respects_limits(robot: RobotAdapter, planned: PlannedMotion) -> None:
    traj = planned.trajectory
    dt = np.diff(traj.times)
    for arm in ARMS:
        spec = robot.embodiment.arms[arm]
        a = traj.arms[arm]
        assert np.all(a.positions >= spec.lower - 1e-6) and np.all(a.positions <= spec.upper + 1e-6)
        assert np.all(np.abs(a.velocities) <= spec.max_velocity * (1 + 1e-6))
        assert np.all(np.abs(a.accelerations) <= spec.max_acceleration * (1 + 1e-6))
        jerk = np.abs(np.diff(a.accelerations, axis=0)) / dt[:, None]
        assert np.all(jerk <= spec.max_jerk * (1 + 1e-6))


def test_execution_tracks_the_trajectory(sim: SimBackend, planned: PlannedMotion) -> None:
    sim.reset(0)
    for arm in ARMS:
        sim.set_arm_joints(arm, planned.trajectory.arms[arm].positions[0])
    log = sim.execute(planned.trajectory)
    assert len(log.times) == len(planned.trajectory.times)
    assert log.max_tracking_error_rad() < 0.05
    for arm in ARMS:
        end = log.tcp_poses[arm][-1, :3]
        assert np.linalg.norm(end - planned.tcp_targets[arm][-1, :3, 3]) < 0.01


def test_both_arms_share_the_same_timestamps(planned: PlannedMotion) -> None:
    traj = planned.trajectory
    assert set(traj.arms) == set(ARMS)
    assert all(len(traj.arms[a].positions) == len(traj.times) for a in ARMS)
    assert np.all(np.diff(traj.times) > 0.0)
    for arm in ARMS:
        assert np.allclose(traj.arms[arm].positions[-1], planned.ik[arm].q[-1], atol=1e-9)
        assert np.allclose(traj.arms[arm].velocities[[0, -1]], 0.0, atol=1e-9)


def test_same_input_gives_same_output(robot: RobotAdapter, ik: BimanualIK, planned: PlannedMotion) -> None:
    again = plan_joint_trajectory(robot, bimanual_path(robot), ik=BimanualIK(robot, ik.settings))
    assert again.trajectory == planned.trajectory


def test_task_frame_mapping_round_trips(robot: RobotAdapter) -> None:
    rng = np.random.default_rng(3)
    from scipy.spatial.transform import Rotation

    poses = np.tile(np.eye(4), (10, 1, 1))
    poses[:, :3, :3] = Rotation.random(10, random_state=rng).as_matrix()
    poses[:, :3, 3] = rng.uniform(-0.2, 0.2, (10, 3))
    shift = hand_pose(Rotation.from_euler("z", 0.3).as_matrix(), np.array([0.05, -0.03, 0.0]))
    for origin in (None, shift):
        world = robot.hand_to_tcp_world(poses, origin)
        assert np.allclose(robot.tcp_world_to_hand(world, origin), poses, atol=1e-12)
    T = robot.task_to_world()
    assert np.isclose(T[2, 3], robot.embodiment.table.top_height_m)
    assert np.allclose(T[:3, 2], [0.0, 0.0, 1.0]), "task z must be world up"
    down = robot.hand_to_tcp_world(hand_pose(hand_frame(np.eye(3)[0], -np.eye(3)[2]), np.zeros(3))[None])[0]
    assert np.allclose(down[:3, 2], [0.0, 0.0, -1.0]), "v_y must map to the TCP approach axis"


def test_arms_driven_into_each_other_are_caught(robot: RobotAdapter, ik: BimanualIK) -> None:
    crash = plan_joint_trajectory(robot, bimanual_path(robot, n=40, inward_m=0.08), ik=ik, check=False)
    with pytest.raises(UnsafeTrajectory, match="arm_arm_collision"):
        check_collisions(robot, crash.trajectory)


def test_unreachable_target_names_arm_and_waypoint(robot: RobotAdapter, ik: BimanualIK) -> None:
    path = bimanual_path(robot)
    far = path.right.positions.copy()
    far[3] += np.array([3.0, 0.0, 0.0])
    bad = WorldMotion(
        path.left, PoseTrajectory(times=path.right.times, positions=far, quaternions=path.right.quaternions)
    )
    with pytest.raises(UnreachablePose) as info:
        plan_joint_trajectory(robot, bad, ik=ik)
    assert info.value.arm == "right" and info.value.index == 3
    assert "\n" not in str(info.value) and "right arm" in str(info.value) and "waypoint 3" in str(info.value)


def jaw_gap(sim: SimBackend, arm: Arm) -> float:
    """The gap between ``arm``'s two jaw links' collision shapes, measured in PyBullet [m]."""
    jaws = sim.jaw_links(arm)
    assert jaws is not None, f"the {arm} gripper declares no jaw_links (GripperSpec.jaw_links)"
    body = sim.robots[arm]
    points = sim.client.getClosestPoints(body, body, 0.5, linkIndexA=jaws[0], linkIndexB=jaws[1])
    return float(min(p[8] for p in points))


def test_gripper_opens_to_its_opened_width(robot: RobotAdapter, sim: SimBackend) -> None:
    sim.reset(0)
    for arm in ARMS:
        opened = robot.embodiment.arms[arm].gripper.width_at(1.0)
        state = sim.open_gripper(arm)
        gap = jaw_gap(sim, arm)
        assert abs(gap - opened) <= JAW_GAP_TOLERANCE_M, (
            f"{arm} jaws open {gap * 1e3:.1f} mm apart, not {opened * 1e3:.1f}"
        )
        assert abs(state.width_m - gap) <= JAW_GAP_TOLERANCE_M and not state.blocked


def test_gripper_closes_to_a_commanded_width(robot: RobotAdapter, sim: SimBackend) -> None:
    sim.reset(0)
    for arm in ARMS:
        opened = robot.embodiment.arms[arm].gripper.width_at(1.0)
        sim.open_gripper(arm)
        for fraction in (0.6, 0.25):
            state = sim.close_gripper(arm, fraction * opened)
            gap = jaw_gap(sim, arm)
            assert abs(gap - fraction * opened) <= JAW_GAP_TOLERANCE_M, (
                f"{arm} jaws closed to {gap * 1e3:.1f} mm, not {fraction * opened * 1e3:.1f}"
            )
            assert not state.blocked


def block_between_jaws(sim: SimBackend, arm: Arm, width_m: float) -> int:
    """A static block ``width_m`` [m] wide along the jaws' closing axis, 2 cm deep, centred 5 mm
    above ``arm``'s TCP along the approach axis; returns its body id."""
    c, body = sim.client, sim.robots[arm]
    jaws = sim.jaw_links(arm)
    assert jaws is not None
    a, b = (np.array(c.getLinkState(body, j)[4]) for j in jaws)
    T = sim.tcp_pose(arm).matrix()
    x = (b - a) / np.linalg.norm(b - a)
    z = T[:3, 2] - x * float(T[:3, 2] @ x)
    z /= np.linalg.norm(z)
    quat = Rotation.from_matrix(np.column_stack([x, np.cross(z, x), z])).as_quat()
    shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[width_m / 2.0, 0.01, 0.01])
    block: int = c.createMultiBody(0.0, shape, -1, (T[:3, 3] - 0.005 * z).tolist(), quat.tolist())
    return block


def test_gripper_squeezes_with_a_commanded_force(robot: RobotAdapter, sim: SimBackend) -> None:
    sim.reset(0)
    try:
        for arm in ARMS:
            sim.open_gripper(arm)
            block = block_between_jaws(sim, arm, 0.5 * robot.embodiment.arms[arm].gripper.width_at(1.0))
            jaws = sim.jaw_links(arm)
            assert jaws is not None
            for force in GRIP_FORCES_N:
                state = sim.close_gripper(arm, force_n=force)
                assert state.blocked, f"the {arm} jaws did not stop on the block"
                sim.step(round(GRIP_HOLD_S / sim.physics.timestep_s))
                for link in jaws:
                    points = sim.client.getContactPoints(bodyA=sim.robots[arm], bodyB=block, linkIndexA=link)
                    held = sum(p[9] for p in points)
                    assert abs(held - force) <= GRIP_FORCE_TOLERANCE * force, (
                        f"the {arm} jaw presses the block with {held:.1f} N, not {force:.0f} N"
                    )
                sim.open_gripper(arm)
            sim.client.removeBody(block)
    finally:
        sim.reset(0)
