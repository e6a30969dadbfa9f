"""Task pairs: the registry, and every predicate on hand-built settled states (pass and fail)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.errors import UnknownPluginError
from binomap_core.models import SkillCategory
from binomap_core.models.outcome import Outcome
from binomap_core.objects import get_category
from binomap_core.objects.category import OBJECT_STATES
from binomap_core.scenes.region import PlacementRegion
from binomap_core.tasks import FaceGoal, PushGoal, SettledState, TargetGoal, UprightGoal, find_task_pair
from binomap_core.tasks.model import DEFAULT_FORCE_BOUND_N, TaskPair

EXPECTED = {
    "poking-cup",
    "poking-mug",
    "pivoting-bowl",
    "pivoting-box",
    "pivoting-bottle",
    "pushing-heavy_basket",
    "wrapping-ball",
    "wrapping-basket",
}


def pose(x: float = 0.0, y: float = 0.0, rotvec: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = (x, y, 0.0)
    return T


def state(final: np.ndarray, **kw: object) -> SettledState:
    args: dict[str, object] = {
        "initial_pose": pose(),
        "final_pose": final,
        "at_rest": True,
        "on_table": True,
        "body_centre": np.zeros(3),
    }
    args.update(kw)
    return SettledState(**args)  # type: ignore[arg-type]


def test_the_eight_pairs_are_registered_once_with_valid_categories_and_states() -> None:
    reg = plugins.registry("task_pair")
    assert set(reg.names()) == EXPECTED
    for entry in reg:
        pair = entry.obj
        assert pair.initial_state in OBJECT_STATES
        get_category(pair.category)
        assert (pair.primary_arm is None) == (pair.skill_category is SkillCategory.COOPERATIVE)


def test_find_task_pair_by_skill_and_object_and_unknown_lists_the_pairs() -> None:
    assert find_task_pair("pivoting", "bowl").name == "pivoting-bowl"
    with pytest.raises(UnknownPluginError, match="pivoting-bowl"):
        find_task_pair("pivoting", "teapot")


def test_task_pair_validates_its_fields() -> None:
    with pytest.raises(ValueError, match="name"):
        TaskPair(
            "bowl", "pivoting", SkillCategory.PRIMARY_SUPPORT, "right", "bowl", "inverted", UprightGoal()
        )
    with pytest.raises(ValueError, match="state"):
        TaskPair(
            "pivoting-bowl",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "bowl",
            "sideways",
            UprightGoal(),
        )
    with pytest.raises(ValueError, match="primary arm"):
        TaskPair(
            "wrapping-ball", "wrapping", SkillCategory.COOPERATIVE, "left", "ball", "upright", UprightGoal()
        )
    with pytest.raises(ValueError, match="centred on the task-frame origin"):
        TaskPair(
            "pivoting-bowl",
            "pivoting",
            SkillCategory.PRIMARY_SUPPORT,
            "right",
            "bowl",
            "inverted",
            UprightGoal(),
            PlacementRegion.centred(0.03, 0.03).shifted(0.01, 0.0),
        )


def test_upright_goal_within_20_degrees_and_fails_beyond() -> None:
    goal = UprightGoal()
    assert goal.judge(state(pose(rotvec=(math.radians(19.0), 0.0, 0.0)))).success
    verdict = goal.judge(state(pose(rotvec=(math.radians(25.0), 0.0, 0.0))))
    assert not verdict.success and verdict.outcome is Outcome.NOT_UPRIGHT
    assert verdict.evidence.angle_deg == pytest.approx(25.0) and verdict.reason == "not upright (25 deg)"
    assert not goal.judge(state(pose(rotvec=(math.pi, 0.0, 0.0)))).success


def test_face_goal_accepts_both_narrow_faces_and_rejects_lying_flat() -> None:
    goal = FaceGoal()
    assert goal.judge(state(pose())).success  # standing on its thickness x width face
    assert goal.judge(state(pose(rotvec=(math.pi / 2, 0.0, 0.0)))).success  # on its long narrow face
    flat = goal.judge(state(pose(rotvec=(0.0, math.pi / 2, 0.0))))  # body x vertical: lying on a large face
    assert not flat.success and flat.outcome is Outcome.NOT_ON_NARROW_FACE
    assert flat.evidence.angle_deg == pytest.approx(90.0)


def test_target_goal_within_2_cm() -> None:
    goal = TargetGoal((0.10, 0.0))
    assert goal.judge(state(pose(0.115, 0.01))).success
    off = goal.judge(state(pose(0.07, 0.0)))
    assert not off.success and off.outcome is Outcome.OFF_TARGET
    assert off.evidence.distance_m == pytest.approx(0.03)
    assert off.evidence.overshoot_m == pytest.approx(-0.03)  # short of the target
    past = goal.judge(state(pose(0.125, 0.015)))
    assert past.evidence.overshoot_m == pytest.approx(0.025)  # along the way; 1.5 cm across aside


def test_target_goal_measures_the_centre_of_a_rolling_ball() -> None:
    ball = get_category("ball")
    r = ball.base["radius"]
    centre = ball.centre(ball.base)
    assert centre == pytest.approx([0.0, 0.0, r])
    # carried 10 cm along +y while rolling a quarter turn about x: the centre moved (0, 0.10), the
    # link origin on the ball's surface (0, 0.10 + r, r)
    rolled = pose(0.0, 0.10 + r, (math.pi / 2, 0.0, 0.0))
    rolled[2, 3] = r
    carried = state(rolled, body_centre=centre)
    assert carried.final_centre == pytest.approx([0.0, 0.10, r])
    assert TargetGoal((0.0, 0.10)).judge(carried).success
    by_origin = TargetGoal((0.0, 0.10)).judge(state(rolled))
    assert by_origin.outcome is Outcome.OFF_TARGET and by_origin.evidence.distance_m == pytest.approx(r)


def test_push_goal_distance_yaw_and_load() -> None:
    goal = PushGoal((0.10, 0.0))
    load_ok = pose(0.10, 0.0)
    good = state(pose(0.10, 0.0), companions_final=(load_ok,), companions_supported=(True,))
    assert goal.judge(good).success
    yawed = state(
        pose(0.10, 0.0, (0.0, 0.0, math.radians(15.0))),
        companions_final=(load_ok,),
        companions_supported=(True,),
    )
    assert goal.judge(yawed).outcome is Outcome.YAWED
    assert goal.judge(yawed).evidence.angle_deg == pytest.approx(15.0)
    fell = state(pose(0.10, 0.0), companions_final=(load_ok,), companions_supported=(False,))
    assert (
        goal.judge(fell).outcome is Outcome.LOAD_OUT and goal.judge(fell).reason == "load out of the basket"
    )
    tipped = state(
        pose(0.10, 0.0),
        companions_final=(pose(0.1, 0.0, (math.radians(40.0), 0.0, 0.0)),),
        companions_supported=(True,),
    )
    assert goal.judge(tipped).outcome is Outcome.LOAD_TIPPED
    assert goal.judge(tipped).evidence.angle_deg == pytest.approx(40.0)
    short = state(pose(0.05, 0.0), companions_final=(load_ok,), companions_supported=(True,))
    assert goal.judge(short).outcome is Outcome.OFF_TARGET


@pytest.mark.parametrize(
    ("changes", "outcome", "evidence"),
    [
        (
            {"peak_force_n": DEFAULT_FORCE_BOUND_N + 1.0},
            Outcome.OVER_COMPRESSION,
            {"force_n": DEFAULT_FORCE_BOUND_N + 1.0},
        ),
        ({"at_rest": False}, Outcome.NOT_AT_REST, {}),
        ({"on_table": False}, Outcome.NOT_ON_TABLE, {}),
        ({"touching_grippers": ("left",)}, Outcome.NOT_RELEASED, {"arms": ["left"]}),
    ],
)
def test_common_conditions_fail_an_otherwise_successful_state(
    changes: dict[str, object], outcome: Outcome, evidence: dict[str, object]
) -> None:
    pair = find_task_pair("pivoting", "bowl")
    assert pair.judge(state(pose())).outcome is Outcome.SUCCESS
    verdict = pair.judge(state(pose(), **changes))
    assert not verdict.success and verdict.outcome is outcome and verdict.evidence.to_dict() == evidence
    assert verdict.reason.startswith(outcome.label)


def test_settled_state_validates_poses_and_companions() -> None:
    with pytest.raises(ValueError, match="4x4"):
        SettledState(
            initial_pose=np.eye(3), final_pose=np.eye(4), at_rest=True, on_table=True, body_centre=np.zeros(3)
        )
    with pytest.raises(ValueError, match="body_centre"):
        state(pose(), body_centre=np.zeros(2))
    with pytest.raises(ValueError, match="same length"):
        state(pose(), companions_final=(pose(),), companions_supported=())


def test_push_distance_is_along_the_objects_own_axis() -> None:
    goal = PushGoal((0.10, 0.0))
    yaw = math.radians(12.0)
    start = pose(rotvec=(0.0, 0.0, yaw))
    end = pose(0.10 * math.cos(yaw), 0.10 * math.sin(yaw), (0.0, 0.0, yaw))
    moved = SettledState(
        initial_pose=start,
        final_pose=end,
        at_rest=True,
        on_table=True,
        body_centre=np.zeros(3),
        companions_final=(end,),
        companions_supported=(True,),
    )
    assert goal.judge(moved).success
    across = SettledState(
        initial_pose=start,
        final_pose=pose(0.10, 0.0, (0.0, 0.0, yaw)),
        at_rest=True,
        on_table=True,
        body_centre=np.zeros(3),
        companions_final=(end,),
        companions_supported=(True,),
    )
    assert goal.judge(across).outcome is Outcome.OFF_TARGET
