"""The composer's predicates, judged on the state of real PyBullet scenes built from scene files
(a bowl inverted or upright on the table, falling or at rest, a box on a box), and on states in
which arms hold an object (built directly: no arm is needed to judge one)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pybullet as p
import pytest

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.models import Pose
from binomap_core.models.outcome import Outcome
from binomap_core.objects import get_category
from binomap_core.runtime.compose import Predicate, PredicateArgs
from binomap_core.scenes.model import SceneFile, load_scene
from binomap_core.scenes.predicates import settle
from binomap_core.scenes.state import BodyState, Contact, WorldState, read_body
from binomap_core.scenes.world import build_scene
from tests.conftest import REPO

SCENE = REPO / "examples" / "scenes" / "default.yaml"


def _predicate(name: str) -> Predicate:
    found: Predicate = plugins.get("composer_predicate", name)
    return found


def _judge(name: str, state: WorldState, obj: str, other: str | None = None) -> tuple[bool, Outcome]:
    verdict = _predicate(name).judge(state, PredicateArgs(obj, other))
    return verdict.success, verdict.outcome


@contextmanager
def _scene(scene: SceneFile) -> Iterator[tuple[int, dict[int, str]]]:
    """A robot-less PyBullet client with ``scene`` built; yields it and its body labels."""
    cid = p.connect(p.DIRECT)
    try:
        bodies = build_scene(cid, scene)
        labels = {bodies.table_id: "table", **{o.body_id: n for n, o in bodies.objects.items()}}
        yield cid, labels
    finally:
        p.disconnect(cid)


def _state(cid: int, labels: dict[int, str], scene: SceneFile) -> WorldState:
    bodies = {name: read_body(cid, body, labels) for body, name in labels.items() if name != "table"}
    return WorldState(bodies, scene.table.top_height_m, {})


@pytest.fixture(scope="module")
def inverted_bowl() -> WorldState:
    """The default scene's inverted bowl, settled (at most 2 s of simulated time)."""
    scene = load_scene(SCENE)
    with _scene(scene) as (cid, labels):
        assert settle(cid, list(labels)[1:], scene.physics.timestep_s, 0.25, 2.0).at_rest
        return _state(cid, labels, scene)


def test_an_inverted_bowl_on_the_table_is_not_upright_but_on_the_table_and_at_rest(
    inverted_bowl: WorldState,
) -> None:
    verdict = _predicate("upright").judge(inverted_bowl, PredicateArgs("bowl"))
    assert not verdict.success and verdict.outcome is Outcome.NOT_UPRIGHT
    assert verdict.evidence.angle_deg is not None and verdict.evidence.angle_deg > 170.0
    assert _judge("on_table", inverted_bowl, "bowl") == (True, Outcome.SUCCESS)
    assert _judge("at_rest", inverted_bowl, "bowl") == (True, Outcome.SUCCESS)
    assert _judge("held", inverted_bowl, "bowl") == (False, Outcome.NOT_HELD)
    assert _judge("lifted", inverted_bowl, "bowl") == (False, Outcome.NOT_LIFTED)


def test_an_upright_bowl_is_upright() -> None:
    scene = load_scene(SCENE)
    bowl = scene.objects[0].model_copy(update={"state": "upright"})
    scene = scene.model_copy(update={"objects": [bowl]})
    with _scene(scene) as (cid, labels):
        settle(cid, list(labels)[1:], scene.physics.timestep_s, 0.25, 2.0)
        verdict = _predicate("upright").judge(_state(cid, labels, scene), PredicateArgs("bowl"))
    assert verdict.success and verdict.evidence.angle_deg is not None and verdict.evidence.angle_deg < 5.0


def test_a_falling_bowl_is_not_at_rest_nor_on_the_table_until_it_lands() -> None:
    scene = load_scene(SCENE)
    with _scene(scene.model_copy(update={"objects": []})) as (cid, labels):
        cat = get_category("bowl")
        above = Pose(position=[0.55, 0.0, scene.table.top_height_m + 0.05], quaternion=[0, 0, 0, 1])
        labels[cat.spawn(cid, cat.base, above)] = "bowl"
        for _ in range(20):
            p.stepSimulation(physicsClientId=cid)
        falling = _state(cid, labels, scene)
        moving = _predicate("at_rest").judge(falling, PredicateArgs("bowl"))
        assert not moving.success and moving.outcome is Outcome.NOT_AT_REST
        assert moving.evidence.value is not None and moving.evidence.value > 0.1
        assert _judge("on_table", falling, "bowl") == (False, Outcome.NOT_ON_TABLE)
        settle(cid, [b for b, n in labels.items() if n == "bowl"], scene.physics.timestep_s, 0.25, 2.0)
        landed = _state(cid, labels, scene)
    assert _judge("at_rest", landed, "bowl") == (True, Outcome.SUCCESS)
    assert _judge("on_table", landed, "bowl") == (True, Outcome.SUCCESS)


def test_a_box_on_a_box_is_on_top_of_it_and_not_on_the_table() -> None:
    scene = load_scene(SCENE)
    lower = scene.objects[0].model_copy(update={"name": "lower", "category": "box", "state": "face_down"})
    scene = scene.model_copy(update={"objects": [lower]})
    with _scene(scene) as (cid, labels):
        cat = get_category("box")
        top = scene.table.top_height_m + cat.base["thickness"] + 0.001
        upper = cat.spawn(
            cid, cat.base, Pose(position=[0.55, 0.0, top], quaternion=[0, 0, 0, 1]), state="face_down"
        )
        labels[upper] = "upper"
        settle(cid, list(labels)[1:], scene.physics.timestep_s, 0.25, 2.0)
        state = _state(cid, labels, scene)
    assert _judge("on_top", state, "upper", "lower") == (True, Outcome.SUCCESS)
    assert _judge("on_top", state, "lower", "upper") == (False, Outcome.NOT_ON_TOP)
    assert _judge("on_table", state, "upper") == (False, Outcome.NOT_ON_TABLE)
    assert _judge("on_table", state, "lower") == (True, Outcome.SUCCESS)


def _held_state(bottom_above_table_m: float, supports: tuple[str, ...]) -> WorldState:
    """One object touched by both arms, held up by ``supports``, its bottom that high [m]."""
    contacts = tuple(Contact(label, 5.0, label in supports) for label in ("left_arm", "right_arm", "table"))
    body = BodyState(
        "cup",
        np.eye(4),
        np.zeros(3),
        np.zeros(3),
        0.75 + bottom_above_table_m,
        tuple(c for c in contacts if c.other != "table" or "table" in supports),
    )
    return WorldState({"cup": body}, 0.75, {"left": 0.02, "right": 0.02})


def test_an_object_the_arms_carry_is_held_and_lifted_once_clear_of_the_table() -> None:
    carried = _held_state(0.03, ("left_arm", "right_arm"))
    assert _judge("held", carried, "cup") == (True, Outcome.SUCCESS)
    lifted = _predicate("lifted").judge(carried, PredicateArgs("cup"))
    assert lifted.success and lifted.evidence.value == pytest.approx(0.03)
    assert lifted.evidence.arms == ("left", "right")
    low = _held_state(0.001, ("left_arm", "right_arm"))
    assert _judge("held", low, "cup") == (True, Outcome.SUCCESS)
    assert _judge("lifted", low, "cup") == (False, Outcome.NOT_LIFTED)
    pushed = _held_state(0.0, ("table",))
    assert _judge("held", pushed, "cup") == (False, Outcome.NOT_HELD)


def test_a_predicate_takes_one_object_or_a_relation() -> None:
    assert [p.name for p in plugins.registry("composer_predicate") if p.obj.relation] == [
        "contains",
        "on_top",
    ]
    with pytest.raises(ConfigError, match="arguments must be"):
        Predicate("between", _predicate("upright").judge, "three objects", ("object", "a", "b"))
