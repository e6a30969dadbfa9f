"""Nominal motions: one per pair, in the pair's skill category, on one timeline, moved by placement."""

from __future__ import annotations

import math

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.geometry.keyframes import STEP_M, STEP_RAD, HandKey, KeyTimeline, minimum_jerk, tcp_rotation
from binomap_core.models import ARMS
from binomap_core.nominal import TrialPlacement, get_nominal_motion
from binomap_core.objects import get_category
from binomap_core.tasks import get_task_pair

PAIRS = plugins.registry("task_pair").names()


def test_every_pair_has_exactly_one_nominal_motion() -> None:
    assert plugins.registry("nominal_motion").names() == PAIRS


@pytest.mark.parametrize("name", PAIRS)
def test_motion_matches_its_pair_and_follows_the_placement(name: str) -> None:
    pair = get_task_pair(name)
    size = get_category(pair.category).base
    motion = get_nominal_motion(name)
    here = motion.build(size, TrialPlacement(0.0, 0.0, 0.0))
    assert here.skill == pair.skill and here.category is pair.skill_category
    assert here.primary_arm == pair.primary_arm
    assert np.array_equal(here.left.times, here.right.times)
    there = motion.build(size, TrialPlacement(0.02, -0.01, 0.0))
    for arm in ARMS:
        shift = there.arm(arm).positions - here.arm(arm).positions
        assert np.allclose(shift, [0.02, -0.01, 0.0], atol=1e-12)
    turned = motion.build(size, TrialPlacement(0.0, 0.0, math.radians(10.0)))
    for arm in ARMS:
        r_here = np.linalg.norm(here.arm(arm).positions[:, :2], axis=1)
        r_turned = np.linalg.norm(turned.arm(arm).positions[:, :2], axis=1)
        assert np.allclose(r_here, r_turned, atol=1e-9) or pair.placements.yaw_max_rad == 0.0


@pytest.mark.parametrize(
    "name", ["pivoting-bowl", "pivoting-box", "pivoting-bottle", "pushing-heavy_basket", "poking-cup"]
)
def test_each_arm_path_is_coplanar(name: str) -> None:
    pair = get_task_pair(name)
    prim = get_nominal_motion(name).build(get_category(pair.category).base, TrialPlacement(0.0, 0.0, 0.0))
    for arm in ARMS:
        p = prim.arm(arm).positions
        centred = p - p.mean(axis=0)
        smallest = np.linalg.svd(centred, compute_uv=False)[-1] if len(p) >= 3 else 0.0
        assert smallest < 1e-9, f"{arm} arm path of {name} leaves its plane"


def test_keyframes_densify_with_bounded_steps_and_rest_at_keys() -> None:
    R = tcp_rotation(np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]))
    a, b = HandKey(np.zeros(3), R), HandKey(np.array([0.1, 0.0, 0.0]), R)
    line = KeyTimeline(a, a).to(1.0, b, b).to(1.0, a, a)
    t, mats = line.dense()
    steps = np.linalg.norm(np.diff(mats["left"][:, :3, 3], axis=0), axis=1)
    assert steps.max() <= STEP_M + 1e-12
    mid = int(np.argmin(np.abs(t - 1.0)))
    assert steps[mid - 1] < 0.25 * steps.max()  # slow near the key: the minimum-jerk law rests there
    assert np.isclose(minimum_jerk(np.array([0.0]))[0], 0.0) and np.isclose(
        minimum_jerk(np.array([1.0]))[0], 1.0
    )
    assert STEP_RAD > 0.0


def test_tcp_rotation_is_proper_and_rejects_parallel_axes() -> None:
    R = tcp_rotation(np.array([0.0, 1.0, -1.0]), np.array([1.0, 0.2, 0.0])).as_matrix()
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
    with pytest.raises(ValueError, match="parallel"):
        tcp_rotation(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 2.0]))


def test_basket_grip_keeps_a_declared_palm_above_the_walls() -> None:
    """On a hand that declares its palm, the basket's grips rise so that the palm clears the walls'
    top edge (the Panda's second grip); without one, and for motions without ``for_hand``, the
    adapter changes nothing."""
    panda, xarm = plugins.get("robot", "dual_panda"), plugins.get("robot", "dual_xarm6")
    size = get_category("basket").base
    origin = TrialPlacement(0.0, 0.0, 0.0)
    motion = get_nominal_motion("wrapping-basket")
    generic = motion.build(size, origin)
    assert np.array_equal(motion.primitive(size, origin, xarm).left.positions, generic.left.positions)
    fitted = motion.primitive(size, origin, panda)
    assert np.max(fitted.left.positions[:, 2]) > np.max(generic.left.positions[:, 2]) + 0.05
    ball = get_nominal_motion("wrapping-ball")
    assert np.array_equal(
        ball.primitive(get_category("ball").base, origin, panda).left.positions,
        ball.build(get_category("ball").base, origin).left.positions,
    )


def test_bowl_squeeze_is_fitted_to_the_fingers() -> None:
    """The bowl's fingertip faces, not the TCPs, go the same depth into the dome on both robots: the
    xArm's TCPs stay farther out by its thicker fingers."""
    motion = get_nominal_motion("pivoting-bowl")
    size, origin = get_category("bowl").base, TrialPlacement(0.0, 0.0, 0.0)
    arms = {r: plugins.get("robot", r).embodiment.arms["left"] for r in ("dual_panda", "dual_xarm6")}
    start = {r: motion.primitive(size, origin, plugins.get("robot", r)).left.positions[0] for r in arms}
    extra = float(arms["dual_xarm6"].finger_half_extents_m[0] - arms["dual_panda"].finger_half_extents_m[0])
    assert extra > 0.0
    assert start["dual_xarm6"][1] - start["dual_panda"][1] == pytest.approx(extra, abs=1e-9)
