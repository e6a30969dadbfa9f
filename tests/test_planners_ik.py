"""placo IK: seeded path following, hard limits, one-line unreachable errors."""

from __future__ import annotations

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import UnreachablePose
from binomap_planners.ik import BimanualIK, IKSettings


@pytest.fixture(scope="module")
def ik() -> BimanualIK:
    return BimanualIK(plugins.get("robot", "dual_panda"))


def test_fk_ik_round_trip_within_limits(ik: BimanualIK) -> None:
    arm = ik.arms["left"]
    q_true = arm.spec.home + 0.1
    targets = np.stack([arm.fk(q_true + 0.01 * k) for k in range(10)])
    result = arm.solve_path(targets)
    assert np.all(result.position_residual_m <= 1e-4)
    assert np.all(result.q >= arm.spec.lower) and np.all(result.q <= arm.spec.upper)
    assert np.max(result.iterations[1:]) <= 5


def test_unreachable_waypoint_raises_with_arm_and_index(ik: BimanualIK) -> None:
    arm = ik.arms["right"]
    targets = np.stack([arm.fk(arm.spec.home)] * 3)
    targets[2, 2, 3] += 2.0
    with pytest.raises(UnreachablePose) as info:
        arm.solve_path(targets)
    assert (info.value.arm, info.value.index) == ("right", 2)
    assert info.value.position_residual_m > 0.5


def _first_waypoint(arm, target: np.ndarray, seed: np.ndarray) -> tuple[float, ...]:
    try:
        result = arm.solve_path(target[None], seed_q=seed)
    except UnreachablePose as exc:
        return (exc.position_residual_m, exc.orientation_residual_rad)
    return tuple(result.q[0])


@pytest.mark.parametrize("reach_m", [0.0, 1.5])
def test_a_remembered_first_waypoint_solve_is_the_fresh_one_to_the_bit(
    ik: BimanualIK, reach_m: float
) -> None:
    arm = ik.arms["left"]
    target = arm.fk(arm.spec.home + 0.3)
    target[0, 3] += reach_m  # 1.5 m: out of reach, every restart and homotopy runs
    seeds = [arm.spec.home - 0.4, arm.spec.home + 0.5]
    remembered = [_first_waypoint(arm, target, s) for s in seeds]
    fresh = BimanualIK(plugins.get("robot", "dual_panda")).arms["left"]
    assert [_first_waypoint(fresh, target, s) for s in reversed(seeds)] == remembered[::-1]
    assert arm._attempts  # the second seed's restarts came from the memo


def test_settings_are_validated() -> None:
    with pytest.raises(ValueError):
        IKSettings(orientation_weight=0.0)
    with pytest.raises(ValueError):
        IKSettings(max_joint_step_rad=-1.0)
