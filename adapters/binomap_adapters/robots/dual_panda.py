"""``dual_panda``: two Franka Pandas facing each other across a table (opposing-arm platform).

World frame: origin on the floor under the table centre, x away from the demonstrator, y left,
z up, so the task frame is the world frame shifted onto the table top (axis order ``+x +y +z``).
The left arm stands on +y facing -y, the right arm on -y facing +y. The bases sit on pedestals
``BASE_ABOVE_TABLE_M`` above the table top so that the hand can be both vertical (pointing down)
and horizontal at table height (at floor level a Panda cannot hold its hand horizontal there).
"""

from __future__ import annotations

import numpy as np

from binomap_adapters.robots.common import data_path, translation, yaw_pose
from binomap_core.robot.description import (
    ArmSpec,
    BoxSpec,
    Embodiment,
    GripperSpec,
    RobotAdapter,
    WorkspaceBox,
)
from binomap_core.robot.frames import TaskFrameMapping, rigid

TABLE_TOP_M = 0.60
"""Height of the table top above the floor [m]."""
TABLE_SIZE_M = (0.80, 0.60, 0.05)
"""Table extents x, y, thickness [m]."""
BASE_OFFSET_Y_M = 0.60
"""Distance of each base from the table centre along y [m]."""
BASE_ABOVE_TABLE_M = 0.10
"""Height of the bases above the table top [m]."""
PANDA_TCP_M = 0.1034
"""Flange (panda_hand) to the fingertip centre of the closed fingers [m]."""
FINGER_HALF_EXTENTS_M = (0.010, 0.021, 0.0)
"""Half extents of the closed fingers' contact box along TCP x, y, z [m], measured by ray casts
against the closed fingers in PyBullet (near the tip)."""
PALM_ABOVE_TCP_M = 0.05
"""Height above the TCP from which the Panda hand sticks out past the closed fingers' side faces by
more than the fingers' 10 mm half depth: it sticks out 4 mm at 35 mm, 8 mm at 40 mm, 10 mm at 50 mm,
21 mm at 100 mm and 34 mm at panda_link7 (ray casts in PyBullet) [m]."""

JAW_WIDTHS_M = (-0.0022, 0.0778)
"""Gap between the two finger links' collision meshes closed and fully open (0.04 m per finger),
measured in PyBullet; it is linear in the finger joints. Closed, the meshes overlap by 2.2 mm;
open, they stand 77.8 mm apart (Franka's datasheet: 80 mm between the pads) [m]."""

JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
"""Franka's "ready" pose: hand pointing down about 0.31 m in front of the base and 0.5 m above the
table, at the workspace's outer edge; the two hands are about 0.39 m apart and collision-free [rad]."""


def panda_arm() -> ArmSpec:
    """One Panda arm with its hand; limits from the URDF and a conservative share of Franka's
    datasheet accelerations and jerks."""
    return ArmSpec(
        joint_names=JOINTS,
        lower=np.array([-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671]),
        upper=np.array([2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671]),
        max_velocity=np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]),
        max_acceleration=np.array([7.5, 3.75, 5.0, 6.25, 7.5, 10.0, 10.0]),
        max_jerk=np.array([375.0, 187.5, 250.0, 312.5, 375.0, 500.0, 500.0]),
        ee_frame="panda_hand",
        tcp_offset=translation(PANDA_TCP_M),
        home=np.array(HOME),
        gripper=GripperSpec(
            joint_names=("panda_finger_joint1", "panda_finger_joint2"),
            closed=np.zeros(2),
            opened=np.array([0.04, 0.04]),
            max_opening_m=0.08,
            widths_m=np.array(JAW_WIDTHS_M),
            jaw_links=("panda_leftfinger", "panda_rightfinger"),
        ),
        finger_half_extents_m=np.array(FINGER_HALF_EXTENTS_M),
        palm_above_tcp_m=PALM_ABOVE_TCP_M,
    )


class DualPanda(RobotAdapter):
    """Two Pandas facing each other across a table."""

    name = "dual_panda"

    def build_embodiment(self) -> Embodiment:
        urdf = data_path("franka_panda/panda.urdf")
        z_base = TABLE_TOP_M + BASE_ABOVE_TABLE_M
        table = BoxSpec(
            "table",
            np.array(TABLE_SIZE_M),
            yaw_pose(0.0, 0.0, TABLE_TOP_M - TABLE_SIZE_M[2] / 2.0, 0.0),
        )
        pedestals = tuple(
            BoxSpec(
                f"{arm}_pedestal",
                np.array([0.2, 0.2, z_base]),
                yaw_pose(0.0, sign * BASE_OFFSET_Y_M, z_base / 2, 0.0),
            )
            for arm, sign in (("left", 1.0), ("right", -1.0))
        )
        return Embodiment(
            name=self.name,
            urdfs={"left": urdf, "right": urdf},
            base_poses={
                "left": yaw_pose(0.0, BASE_OFFSET_Y_M, z_base, -np.pi / 2),
                "right": yaw_pose(0.0, -BASE_OFFSET_Y_M, z_base, np.pi / 2),
            },
            arms={"left": panda_arm(), "right": panda_arm()},
            table=table,
            mounts=pedestals,
            workspaces={
                "left": WorkspaceBox(np.array([-0.15, 0.0, 0.02]), np.array([0.15, 0.25, 0.25])),
                "right": WorkspaceBox(np.array([-0.15, -0.25, 0.02]), np.array([0.15, 0.0, 0.25])),
            },
            task_frame=TaskFrameMapping(T_world_task=rigid(np.eye(3), np.array([0.0, 0.0, TABLE_TOP_M]))),
        )
