"""Cross-embodiment: a primitive verified on one robot is fitted to another robot's fingers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.models import BimanualPrimitive, PoseTrajectory, Provenance
from binomap_core.runtime.learn import IDLE_HAND_FRAME
from binomap_core.stages.contact import inter_arm_unit
from binomap_core.stages.embodiment import fit_to_fingers
from tests.test_contact_adjust import _primitive


def _learned_on(robot: str | None) -> BimanualPrimitive:
    """The contact tests' pivoting primitive, hands pointing down with the jaws closing along x (the
    fingers' depth faces the object along the inter-arm line), verified on ``robot``."""
    contact = {"rule": "primary_support"} if robot is None else {"rule": "primary_support", "robot": robot}
    prim = _primitive()
    down = Rotation.from_matrix(IDLE_HAND_FRAME).as_quat()
    arms = {
        a: PoseTrajectory(
            times=prim.arm(a).times,
            positions=prim.arm(a).positions,
            quaternions=np.tile(down, (len(prim.times), 1)),
        )
        for a in ("left", "right")
    }
    return prim.model_copy(update={**arms, "provenance": Provenance(stage_settings={"contact": contact})})


def _finger_half_depth(robot: str) -> float:
    return float(plugins.get("robot", robot).embodiment.arms["left"].finger_half_extents_m[0])


def test_the_learning_robot_and_unrecorded_primitives_are_unchanged() -> None:
    for prim, robot in ((_learned_on("dual_panda"), "dual_panda"), (_learned_on(None), "dual_xarm6")):
        assert fit_to_fingers(prim, robot) is prim


def test_thicker_fingers_move_both_contact_arms_out_along_the_inter_arm_line() -> None:
    prim = _learned_on("dual_panda")
    fitted = fit_to_fingers(prim, "dual_xarm6")
    unit = inter_arm_unit(prim)  # left -> right
    out = {"left": -unit, "right": unit}
    for arm in ("left", "right"):
        shift = fitted.arm(arm).positions - prim.arm(arm).positions
        assert np.allclose(shift, shift[0])  # a translation: the motion keeps its shape
        assert float(shift[0] @ out[arm]) > 0.0  # away from the object
    thicker = _finger_half_depth("dual_xarm6") - _finger_half_depth("dual_panda")
    spread = np.linalg.norm(fitted.right.positions[0] - fitted.left.positions[0]) - np.linalg.norm(
        prim.right.positions[0] - prim.left.positions[0]
    )
    assert thicker > 0.0
    assert spread == pytest.approx(2.0 * thicker, abs=1e-3)


def test_the_xarm_stands_on_mirrored_shoulders_above_its_torso() -> None:
    """dual_xarm6's bases are mirror images about the torso's middle, 25 cm above the table, each
    base's axis (its z) tipped outward and towards the table; the torso's top is below both."""
    from binomap_adapters.robots.dual_xarm6 import TABLE_TOP_M, UPRIGHT_MOUNT, DualXarm6

    emb = DualXarm6().embodiment
    left, right = (emb.base_poses[a] for a in ("left", "right"))
    assert np.allclose(left.position * [-1.0, 1.0, 1.0], right.position)
    assert left.position[2] == pytest.approx(TABLE_TOP_M + 0.25)
    axes = {a: emb.base_poses[a].matrix()[:3, 2] for a in ("left", "right")}
    assert axes["left"][0] < -0.5 and axes["right"][0] > 0.5  # rolled outward (world x is the right)
    assert axes["left"][1] > 0.3 and axes["right"][1] > 0.3  # pitched forward, towards the table
    (torso,) = emb.mounts
    assert torso.pose.position[2] + 0.5 * torso.size[2] < left.position[2]
    upright = DualXarm6(UPRIGHT_MOUNT).embodiment.base_poses["right"]
    assert np.allclose(upright.matrix()[:3, 2], [0.0, 0.0, 1.0])
    assert upright.position[2] == pytest.approx(TABLE_TOP_M + 0.05)
