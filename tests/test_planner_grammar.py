"""The grammar task planner: phrasings of the applications and single skills, the preconditions it
inserts, its refusals with their reasons, unknown verbs with the closest known ones, and the
verbs a skill plugin adds. Observations are built from the scene files as written (no physics)."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import yaml

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.models import SkillCategory
from binomap_core.plugins import hookimpl
from binomap_core.runtime.compose import Catalog, load_task, task_json_schema
from binomap_core.runtime.instruct import Critique, PlanRefused, PlanRequest, Refusal
from binomap_core.runtime.instruct.base import SceneObservation
from binomap_core.runtime.instruct.grammar import GrammarPlanner
from binomap_core.runtime.instruct.observe import declared_observation
from binomap_core.runtime.instruct.pipeline import plan_instruction
from binomap_core.tasks.model import NARROW, TaskPair
from binomap_core.tasks.predicates import UprightGoal
from binomap_skills.pivoting.skill import PivotingSkill
from binomap_skills.poking.skill import PokingSkill

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples" / "tasks"
PRIMITIVES = REPO / "out" / "primitives"
BALL_SCENE = REPO / "benchmarks" / "planner" / "scenes" / "ball_mug_pitcher.yaml"
CATALOG = Catalog.build()
SCHEMA = task_json_schema()
REARRANGEMENT = [  # rearrangement.yaml's, without its move home after the flips (the last flip's bowl is grasped first)
    "pivoting bowl_small",
    "pivoting bowl_large",
    "pivoting bowl_base",
    "grasp bowl_base",
    "lift bowl_base",
    "place bowl_base onto bowl_large",
    "release bowl_base",
    "move home",
    "grasp bowl_small",
    "lift bowl_small",
    "place bowl_small onto bowl_base",
    "release bowl_small",
    "move home",
]
PRE_GRASPING = ["wrapping basket", "grasp basket", "lift basket"]
ERROR_RECOVERY = [
    "poking mug",
    "move home",
    "grasp pitcher",
    "lift pitcher",
    "pour pitcher into mug",
    "place pitcher on table",
    "release pitcher",
]


@cache
def _as_written(scene_path: Path) -> SceneObservation:
    return declared_observation(scene_path)


def declared(scene_path: Path, **states: str) -> SceneObservation:
    """The scene's objects as its file writes them, as the ``sim`` backend would observe them
    before anything settles (no physics); ``states`` overrides objects' states."""
    seen = _as_written(scene_path)
    objects = tuple(replace(o, state=states.get(o.name, o.state)) for o in seen.objects)
    return replace(seen, objects=objects)


def request(
    text: str, scene: str | Path | SceneObservation, task_dir: Path = EXAMPLES, **kw: Any
) -> PlanRequest:
    observation = (
        scene
        if isinstance(scene, SceneObservation)
        else declared(Path(scene) if isinstance(scene, Path) else EXAMPLES / scene)
    )
    return PlanRequest(
        text, observation, kw.pop("catalog", CATALOG), SCHEMA, task_dir, primitives_dir=PRIMITIVES, **kw
    )


def proposed(text: str, scene: str | Path | SceneObservation) -> list[dict[str, Any]]:
    return [dict(s) for s in GrammarPlanner().propose(request(text, scene)).steps]


def sequence(text: str, scene: str | Path | SceneObservation, tmp: Path) -> list[str]:
    """The motions of the planned task, as loaded by load_task (primitives not required)."""
    req = request(text, scene, task_dir=tmp)
    return list(plan_instruction(GrammarPlanner(), req).sequence)


def refusal(text: str, scene: str | Path | SceneObservation) -> PlanRefused:
    with pytest.raises(PlanRefused) as info:
        GrammarPlanner().propose(request(text, scene))
    return info.value


@pytest.mark.parametrize(
    ("instruction", "scene", "example", "unsaid"),
    [
        # rearrangement.yaml goes home after the flips; the planner does not, since the arms last
        # flipped bowl_base, the bowl its first grasp takes
        ("flip all the bowls and stack them", "rearrangement_scene.yaml", "rearrangement.yaml", (2,)),
        (
            "turn the basket over and pick it up with both hands",
            "pre_grasping_scene.yaml",
            "pre_grasping.yaml",
            (),
        ),
        ("stand the mug up and pour the pitcher into it", "mug_and_pitcher.yaml", "error_recovery.yaml", ()),
    ],
)
def test_the_applications_become_their_hand_written_tasks(
    instruction: str, scene: str, example: str, unsaid: tuple[int, ...]
) -> None:
    written = yaml.safe_load((EXAMPLES / example).read_text())
    task = GrammarPlanner().propose(request(instruction, scene))
    assert [dict(s) for s in task.steps] == [s for i, s in enumerate(written["steps"]) if i not in unsaid]
    assert task.scene == written["scene"] and task.robot is None


@pytest.mark.parametrize(
    ("instruction", "scene", "expected"),
    [
        ("stack the bowls", "rearrangement_scene.yaml", REARRANGEMENT),
        ("stack the bowls after flipping them", "rearrangement_scene.yaml", REARRANGEMENT),
        ("before stacking the bowls, flip them", "rearrangement_scene.yaml", REARRANGEMENT),
        ("first flip each bowl, then nest them into each other", "rearrangement_scene.yaml", REARRANGEMENT),
        (
            "flip the bowls over, then stack them with the largest at the bottom",
            "rearrangement_scene.yaml",
            REARRANGEMENT,
        ),
        (
            "turn over the small and the large bowl",
            "rearrangement_scene.yaml",
            ["pivoting bowl_small", "pivoting bowl_large"],
        ),
        (
            "flip the medium bowl and the little one",
            "rearrangement_scene.yaml",
            ["pivoting bowl_base", "pivoting bowl_small"],
        ),
        ("flip the biggest orange bowl", "rearrangement_scene.yaml", ["pivoting bowl_large"]),
        ("flip the bowl in the middle", "three_bowls.yaml", ["pivoting bowl_b"]),
        ("flip the far bowl, then the near one", "three_bowls.yaml", ["pivoting bowl_a", "pivoting bowl_c"]),
        ("flip bowl_b and then bowl_a", "two_bowls.yaml", ["pivoting bowl_b", "pivoting bowl_a"]),
        ("pick up the basket with both hands", "pre_grasping_scene.yaml", PRE_GRASPING),
        ("grasp the basket", "pre_grasping_scene.yaml", ["wrapping basket", "grasp basket"]),
        ("pour the jug into the mug", "mug_and_pitcher.yaml", ERROR_RECOVERY),
        ("fill the mug with water", "mug_and_pitcher.yaml", ERROR_RECOVERY),
        ("please set the toppled cup upright", "toppled_cup.yaml", ["poking cup"]),
        ("flip the cup", "toppled_cup.yaml", ["poking cup"]),
    ],
)
def test_phrasings_become_their_step_sequence(
    instruction: str, scene: str, expected: list[str], tmp_path: Path
) -> None:
    assert sequence(instruction, scene, tmp_path) == expected


def test_a_grasp_of_an_inverted_basket_is_preceded_by_the_wrap_that_turns_it_up() -> None:
    steps = proposed("grasp the basket", "pre_grasping_scene.yaml")
    assert [next(iter(s)) for s in steps] == ["skill", "grasp"]
    assert steps[0]["skill"] == "wrapping" and steps[0]["post"] == [
        {"predicate": "upright", "object": "basket"}
    ]
    assert steps[1] == {"grasp": "basket", "force_n": 8.0, "retry": 1}  # soft walls: a gentle squeeze


def test_a_place_into_an_inverted_bowl_flips_both_bowls_first(tmp_path: Path) -> None:
    assert sequence("put the small bowl into the base bowl", "rearrangement_scene.yaml", tmp_path) == [
        "pivoting bowl_small",
        "pivoting bowl_base",
        "move home",
        "grasp bowl_small",
        "lift bowl_small",
        "place bowl_small onto bowl_base",
        "release bowl_small",
    ]


def test_all_of_a_category_is_perceived_and_gone_over_but_some_are_named_one_by_one() -> None:
    every = proposed("flip all three bowls", "three_bowls.yaml")
    assert every[0] == {"perceive": "the inverted bowls", "category": "bowl", "as": "bowls", "all": True}
    assert every[1]["for_each"] == "bowls" and every[1]["steps"][0]["object"] == "{bowl}"
    two = proposed("flip bowl_a and bowl_c", "three_bowls.yaml")
    assert [s["object"] for s in two] == ["bowl_a", "bowl_c"]


def test_an_upright_object_is_skipped_and_refused_when_nothing_is_left() -> None:
    scene = declared(EXAMPLES / "two_bowls.yaml", bowl_a="upright")
    steps = proposed("flip both bowls", scene)
    assert [s.get("object") for s in steps] == ["bowl_b"]  # one by one: the list would hold bowl_a
    refused = refusal("flip bowl_a", scene)
    assert refused.kind is Refusal.INFEASIBLE and "bowl_a is upright already" in str(refused)


@pytest.mark.parametrize(
    ("instruction", "scene", "kind", "reason"),
    [
        ("juggle the bowls", "rearrangement_scene.yaml", Refusal.UNKNOWN_VERB, "unknown verb 'juggle'"),
        ("flip the red bowl", "rearrangement_scene.yaml", Refusal.NOT_PERCEIVED, "bowl_large is orange"),
        ("stack the cups", "rearrangement_scene.yaml", Refusal.NOT_PERCEIVED, "nothing perceived is a cup"),
        ("flip the four bowls", "rearrangement_scene.yaml", Refusal.NOT_PERCEIVED, "names 4, but 3 bowls"),
        (
            "flip the bowl",
            "rearrangement_scene.yaml",
            Refusal.AMBIGUOUS,
            "may be any of bowl_small, bowl_large, bowl_base",
        ),
        ("flip it", "rearrangement_scene.yaml", Refusal.AMBIGUOUS, "stands for nothing named before"),
        ("flip the small bowl", "three_bowls.yaml", Refusal.NOT_PERCEIVED, "no bowl perceived is small"),
        ("flip the left bowl", "three_bowls.yaml", Refusal.AMBIGUOUS, "cannot be told apart by place"),
        ("stack the ball on the mug", BALL_SCENE, Refusal.INFEASIBLE, "does not fit into the mug"),
        ("pour the ball into the mug", BALL_SCENE, Refusal.INFEASIBLE, "holds nothing to pour"),
        ("pour the pitcher into the ball", BALL_SCENE, Refusal.INFEASIBLE, "not an open container"),
        ("push the mug", "mug_and_pitcher.yaml", Refusal.INFEASIBLE, "it serves: heavy_basket"),
        ("poke the bowls", "rearrangement_scene.yaml", Refusal.INFEASIBLE, "it serves: cup, mug"),
        (
            "stack the bowls with the smallest at the bottom",
            "rearrangement_scene.yaml",
            Refusal.INFEASIBLE,
            "does not fit",
        ),
        ("flip the pitcher", "mug_and_pitcher.yaml", Refusal.INFEASIBLE, "upright already"),
        ("release the mug", "mug_and_pitcher.yaml", Refusal.INFEASIBLE, "not held"),
    ],
)
def test_what_cannot_be_done_is_refused_with_its_reason(
    instruction: str, scene: str | Path, kind: Refusal, reason: str
) -> None:
    refused = refusal(instruction, scene)
    assert refused.kind is kind
    assert reason in str(refused) and str(refused).startswith(f"cannot plan '{instruction}'")
    assert "\n" not in str(refused)


def test_an_unknown_verb_names_the_closest_known_ones() -> None:
    message = str(refusal("flep the bowls", "rearrangement_scene.yaml"))
    assert "unknown verb 'flep' (the closest known: flip" in message


def test_a_critique_of_an_unreachable_grasp_is_repaired_with_both_arms() -> None:
    req = request("pour the pitcher into the mug", "mug_and_pitcher.yaml")
    first = GrammarPlanner().propose(req)
    grasp = next(s for s in first.steps if "grasp" in s)
    assert "arms" not in grasp
    critique = Critique({}, ("step 'steps[2]' (grasp pitcher): no grasp can reach it: no candidate",))
    again = GrammarPlanner().propose(req, (critique,))
    assert next(s for s in again.steps if "grasp" in s)["arms"] == "both"


def test_the_grammar_takes_no_options() -> None:
    with pytest.raises(ConfigError, match="takes no option 'model'"):
        GrammarPlanner().propose(request("poke the cup", "toppled_cup.yaml", options={"model": "x"}))


def test_the_written_task_loads_and_names_the_primitive_relative_to_its_folder(tmp_path: Path) -> None:
    req = request("poke the cup", "toppled_cup.yaml", task_dir=tmp_path / "tasks")
    result = plan_instruction(GrammarPlanner(), req)
    path = tmp_path / "tasks" / "poke.yaml"
    path.write_text(result.text)
    task = load_task(path, require_primitives=False)
    assert task.scene_path.resolve() == (EXAMPLES / "toppled_cup.yaml").resolve()
    primitive = result.mapping["steps"][0]["primitive"]
    assert "{robot}" in primitive and not Path(primitive).is_absolute()
    assert (path.parent / primitive.replace("{robot}", "dual_panda")).resolve() == (
        PRIMITIVES / "dual_panda" / "poking-cup.json"
    ).resolve()
    assert result.text.startswith("kind: task\n")  # no header asked for


def test_skill_verbs_are_lower_case_words() -> None:
    class Shouting(PivotingSkill):
        name = "shouting"
        verbs = ("Flip  Over",)

    with pytest.raises(ConfigError, match="verbs must be lower-case words"):
        Shouting()


def test_a_skill_plugin_adds_its_own_verbs() -> None:
    class Bonking(PokingSkill):
        name = "bonking"
        task_pairs = ("bonking-cup",)
        verbs = ("bonk", "knock upright")

    pair = TaskPair(
        "bonking-cup",
        "bonking",
        SkillCategory.SINGLE_ARM,
        "right",
        "cup",
        "toppled",
        UprightGoal(),
        NARROW,
        "bonk",
    )

    def binomap_skills() -> list[Any]:
        return [Bonking()]

    def binomap_task_pairs() -> list[Any]:
        return [pair]

    plugin = SimpleNamespace(
        binomap_skills=hookimpl(binomap_skills), binomap_task_pairs=hookimpl(binomap_task_pairs)
    )
    catalog = Catalog.build(plugins.build_plugin_manager(extra_plugins=(plugin,), load_entry_points=False))
    for text in ("bonk the cup", "knock the cup upright"):
        task = GrammarPlanner().propose(request(text, "toppled_cup.yaml", catalog=catalog))
        assert [dict(s)["skill"] for s in task.steps] == ["bonking"]
