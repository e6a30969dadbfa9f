"""``dual_xarm6``: two xArm6 with grippers on the shoulders of a torso, both facing forward
(humanoid-style platform).

World frame (the torso's): origin on the floor under the torso, x to the robot's right, y
forward, z up. The task frame's x (forward) is therefore world +y and its y (left) world -x:
axis order ``+y -x +z``, the paper's axis-order adjustment for a humanoid mount.

Each arm's base sits on a shoulder 25 cm above the table, rolled 60 deg outward and pitched 35 deg
forward, towards the table: the arms hang forward and down like a humanoid's, and reach the
face-down basket's second turn, whose hands point back towards the torso 22-24 cm above the
table. Upright on the table's height (5 cm above it, as the Panda's bases are), no IK branch of an
xArm6 reaches that part of the turn: its waypoints are out of reach one by one, from 40 random
starts each. The mount was chosen by IK reach alone, before any trial ran on it
(``benchmarks/bench_mounts.py``; the README's cross-embodiment section).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_adapters.robots.common import data_path, translation, yaw_pose
from binomap_core.models import Pose
from binomap_core.robot.description import (
    ArmSpec,
    BoxSpec,
    Embodiment,
    FingerPads,
    GripperSpec,
    RobotAdapter,
    WorkspaceBox,
)
from binomap_core.robot.frames import TaskFrameMapping, rigid

TABLE_TOP_M = 0.60
"""Height of the table top above the floor [m]."""
TABLE_SIZE_M = (0.60, 0.80, 0.05)
"""Table extents along world x (sideways), world y (forward) and thickness [m]."""
TASK_FORWARD_M = 0.38
"""Distance of the task-frame origin in front of the torso [m]."""
SHOULDER_DROP_M = 0.08
"""How far the torso's top lies below the arm bases: the rolled bases overhang it [m]."""


@dataclass(frozen=True)
class ShoulderMount:
    """Where the two arm bases sit on the torso: mirror images about its middle.

    Fields:
        height_m: height of the bases (the shoulders) above the table top [m].
        half_width_m: half the distance between the two bases [m].
        roll_rad: how far each base is rolled outward, away from the torso's middle, about the
            forward axis [rad].
        pitch_rad: how far each base is pitched forward, towards the table [rad].
    """

    height_m: float = 0.25
    half_width_m: float = 0.22
    roll_rad: float = float(np.radians(60.0))
    pitch_rad: float = float(np.radians(35.0))

    def base_pose(self, side: float) -> Pose:
        """The base pose of the arm on the robot's ``side`` (-1 left, +1 right): facing forward
        (world +y), rolled outward about world y and pitched towards the table."""
        rotation = (
            Rotation.from_euler("y", side * self.roll_rad)
            * Rotation.from_euler("x", -self.pitch_rad)
            * Rotation.from_euler("z", np.pi / 2)
        )
        position = np.array([side * self.half_width_m, 0.0, TABLE_TOP_M + self.height_m])
        return Pose(position=position, quaternion=rotation.as_quat())

    def torso(self) -> BoxSpec:
        """The torso under the shoulders: its top :data:`SHOULDER_DROP_M` below the bases,
        narrower than they are apart, behind them."""
        top = TABLE_TOP_M + self.height_m - SHOULDER_DROP_M
        width = max(0.1, 2.0 * self.half_width_m - 0.14)
        return BoxSpec("torso", np.array([width, 0.16, top]), yaw_pose(0.0, -0.08, top / 2.0, 0.0))


UPRIGHT_MOUNT = ShoulderMount(height_m=0.05, half_width_m=0.28, roll_rad=0.0, pitch_rad=0.0)
"""The bases as dual_xarm6 had them before its shoulders: upright, 5 cm above the table (as the
Panda's are) and 56 cm apart. No IK branch reaches the face-down basket's second turn from them
(``benchmarks/bench_mounts.py``). The torso then was a 72 cm wide box up to the bases; this one
is :meth:`ShoulderMount.torso`'s, which the reach check does not see."""

XARM_TCP_M = 0.172
"""Flange to the centre between the closed fingertips of the xArm gripper [m]."""
FINGER_HALF_EXTENTS_M = (0.015, 0.017, 0.0)
"""Half extents of the closed fingers' contact box along TCP x, y, z [m], measured by ray casts
against the closed fingers in PyBullet (near the tip). The arm declares no ``palm_above_tcp_m``: its
gripper base sticks out 2-10 mm past those side faces from 70 mm above the TCP (up to 19 mm at 140 mm
on one side) and touches the standing basket's wall at only 25-33 N, and a grip raised as the
Panda's is puts the end of the basket's second turn out of the xArm's reach."""
FINGER_PADS = FingerPads(("left_finger", "right_finger"), lateral_friction=1.0, spinning_friction=0.1)
"""The fingers' pads: pybullet_data's xArm URDF declares no contact material for them, so PyBullet
would use a friction of 0.5. They get the values the Panda URDF declares for its fingers, so that the
two robots differ in kinematics and finger geometry, not in an undeclared default (at 0.5 a
Panda-learned squeeze slips out of the xArm's fingers)."""

JOINTS = tuple(f"joint{i}" for i in range(1, 7))
GRIPPER = (
    "drive_joint",
    "left_finger_joint",
    "left_inner_knuckle_joint",
    "right_outer_knuckle_joint",
    "right_finger_joint",
    "right_inner_knuckle_joint",
)
HOME = (0.0, -0.2, -1.2, 0.0, 1.4, 0.0)
GRIPPER_CLOSED_RAD = 0.849
"""The closed gripper's joint targets [rad]: 1 mrad inside the URDF's upper limit (0.85) of all six
gripper joints. Commanded to the limit itself, the joints rest on it and Bullet's joint-limit
constraints stay active on all twelve of them at every step, which slows the idle dual-arm world
by about a quarter (``bench_adapters.py``'s ``sim_steps_per_s_idle``). The finger links move
0.055 mm."""

JAW_WIDTHS_M = (
    -0.00023, 0.00905, 0.01838, 0.02769, 0.03693, 0.04601, 0.05487, 0.06346, 0.07170, 0.07955, 0.08693
)  # fmt: skip
"""Gap between the finger links' collision meshes at opening fractions 0, 0.1, ..., 1 (the gripper
joints from 0.849 rad to 0), measured in PyBullet; the knuckles turn the fingers on an arc, so the
gap grows by 9.3 mm per tenth near closed and by 7.4 mm near open [m]."""
JAW_EFFORT_PER_NEWTON_M = 0.104
"""Moment arm from a knuckle's driving joint to the middle of the finger pads [m] (N m per N of jaw
force): the joint's axis sits 59 mm above the gripper base, the pads' middle about 9 mm short of
the TCP (172 mm). PyBullet's tree of links has no inner knuckle closing the parallelogram, so an
object feels the knuckle's torque over the distance to where it touches: a block 5 mm short of
the TCP is squeezed with 1.00-1.13 N per newton (the conformance suite's check allows 15 %)."""
GRIPPER_MIMIC = (
    ("left_finger_joint", "drive_joint"),
    ("left_inner_knuckle_joint", "drive_joint"),
    ("right_finger_joint", "right_outer_knuckle_joint"),
    ("right_inner_knuckle_joint", "right_outer_knuckle_joint"),
)
"""The passive joints of each jaw's linkage and the knuckle joint they follow. The URDF's mimic
tags make every joint follow ``drive_joint``; in PyBullet the two jaws are separate branches of the
tree, so each jaw's outer knuckle is driven with the same force (one motor drives both on the real
gripper)."""


def xarm6_arm() -> ArmSpec:
    """One xArm6 with its gripper; limits from the URDF and UFactory's datasheet."""
    two_pi = 2.0 * np.pi
    return ArmSpec(
        joint_names=JOINTS,
        lower=np.array([-two_pi, -2.059, -3.927, -two_pi, -1.69297, -two_pi]),
        upper=np.array([two_pi, 2.0944, 0.19198, two_pi, np.pi, two_pi]),
        max_velocity=np.full(6, 3.14),
        max_acceleration=np.full(6, 10.0),
        max_jerk=np.full(6, 400.0),
        ee_frame="xarm_gripper_base_link",
        tcp_offset=translation(XARM_TCP_M),
        home=np.array(HOME),
        gripper=GripperSpec(
            joint_names=GRIPPER,
            closed=np.full(6, GRIPPER_CLOSED_RAD),
            opened=np.zeros(6),
            max_opening_m=0.085,
            widths_m=np.array(JAW_WIDTHS_M),
            jaw_links=("left_finger", "right_finger"),
            effort_per_newton=JAW_EFFORT_PER_NEWTON_M,
            mimic=GRIPPER_MIMIC,
        ),
        finger_half_extents_m=np.array(FINGER_HALF_EXTENTS_M),
        finger_pads=FINGER_PADS,
    )


class DualXarm6(RobotAdapter):
    """Two xArm6 on the shoulders of a torso, facing forward and hanging towards the table.

    Args:
        mount: where the arm bases sit (default: the humanoid-style shoulders of the module).
    """

    name = "dual_xarm6"

    def __init__(self, mount: ShoulderMount | None = None) -> None:
        self.mount = mount or ShoulderMount()

    def build_embodiment(self) -> Embodiment:
        urdf = data_path("xarm/xarm6_with_gripper.urdf")
        # Task x (forward) = world +y, task y (left) = world -x, z = z.
        R_world_task = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        table_y = TASK_FORWARD_M + 0.08
        table = BoxSpec(
            "table", np.array(TABLE_SIZE_M), yaw_pose(0.0, table_y, TABLE_TOP_M - TABLE_SIZE_M[2] / 2.0, 0.0)
        )
        return Embodiment(
            name=self.name,
            urdfs={"left": urdf, "right": urdf},
            base_poses={"left": self.mount.base_pose(-1.0), "right": self.mount.base_pose(1.0)},
            arms={"left": xarm6_arm(), "right": xarm6_arm()},
            table=table,
            mounts=(self.mount.torso(),),
            workspaces={
                "left": WorkspaceBox(np.array([-0.15, 0.0, 0.02]), np.array([0.15, 0.20, 0.25])),
                "right": WorkspaceBox(np.array([-0.15, -0.20, 0.02]), np.array([0.15, 0.0, 0.25])),
            },
            task_frame=TaskFrameMapping(
                T_world_task=rigid(R_world_task, np.array([0.0, TASK_FORWARD_M, TABLE_TOP_M]))
            ),
        )
