"""The planner's fallback for symmetric jaws: an arm that cannot follow its path is planned again
turned half about its approach axis."""

from __future__ import annotations

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import UnreachablePose
from binomap_core.models import ARMS, PoseTrajectory
from binomap_planners.ik import BimanualIK
from binomap_planners.pipeline import (
    HALF_TURN_ABOUT_APPROACH,
    WorldMotion,
    plan_joint_trajectory,
    tcp_targets,
)


@pytest.fixture(scope="module")
def setup() -> tuple:
    adapter = plugins.get("robot", "dual_panda")
    ik = BimanualIK(adapter)
    times = np.linspace(0.0, 1.0, 6)
    trajs = {}
    for arm in ARMS:
        home = ik.arms[arm].fk(adapter.embodiment.arms[arm].home)
        mats = np.stack([home.copy() for _ in times])
        mats[:, 2, 3] -= np.linspace(0.0, 0.05, len(times))
        trajs[arm] = PoseTrajectory.from_matrices(times, mats)
    return adapter, ik, WorldMotion(trajs["left"], trajs["right"])


def test_turned_targets_keep_position_and_approach(setup: tuple) -> None:
    adapter, _, motion = setup
    plain = tcp_targets(adapter, motion)
    turned = tcp_targets(adapter, motion, turned=frozenset({"right"}))
    np.testing.assert_array_equal(turned["left"], plain["left"])
    np.testing.assert_allclose(turned["right"][:, :3, 3], plain["right"][:, :3, 3])
    np.testing.assert_allclose(turned["right"][:, :3, 2], plain["right"][:, :3, 2])
    np.testing.assert_allclose(turned["right"][:, :3, 1], -plain["right"][:, :3, 1])
    assert np.allclose(HALF_TURN_ABOUT_APPROACH @ HALF_TURN_ABOUT_APPROACH, np.eye(4))


def test_failing_arm_is_retried_turned(setup: tuple, monkeypatch: pytest.MonkeyPatch) -> None:
    adapter, ik, motion = setup
    seen: list[np.ndarray] = []
    solve = ik.solve

    def flaky(targets: dict, seed_q: dict | None = None) -> dict:
        seen.append(targets["right"].copy())
        if len(seen) == 1:
            raise UnreachablePose("right", 2, targets["right"][2], 0.01, 0.0)
        return solve(targets, seed_q)

    monkeypatch.setattr(ik, "solve", flaky)
    planned = plan_joint_trajectory(adapter, motion, ik=ik, check=False)
    assert len(seen) == 2
    np.testing.assert_allclose(seen[1], seen[0] @ HALF_TURN_ABOUT_APPROACH)
    np.testing.assert_allclose(planned.tcp_targets["right"], seen[1])


def test_an_arm_is_turned_only_once(setup: tuple, monkeypatch: pytest.MonkeyPatch) -> None:
    adapter, ik, motion = setup

    def never(targets: dict, seed_q: dict | None = None) -> dict:
        raise UnreachablePose("left", 1, targets["left"][1], 0.01, 0.0)

    monkeypatch.setattr(ik, "solve", never)
    with pytest.raises(UnreachablePose, match="left arm cannot reach waypoint 1"):
        plan_joint_trajectory(adapter, motion, ik=ik, check=False)
