"""The four built-in skills: registration, declarations, hyperparameters, placement rules and the
motion-pattern constraints."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.models import SkillCategory
from binomap_core.runtime.learn import skill_settings
from binomap_core.skill.adapt import ADAPT_KEY, adapt_category
from binomap_core.skill.base import Skill, path_length, plane_residual
from binomap_core.skill.rules import RULE_KEYS, depth_rule, height_rule, size_rule
from binomap_core.stages.contact import RULES, ContactSettings
from binomap_core.stages.refine import RefineSettings
from tests.test_adapt import bowl_cloud, bowl_primitive

EXPECTED = {
    "poking": (SkillCategory.SINGLE_ARM, "right", "approach_shift"),
    "pivoting": (SkillCategory.PRIMARY_SUPPORT, "right", "pivot_frame"),
    "pushing": (SkillCategory.COOPERATIVE, None, "proportional"),
    "wrapping": (SkillCategory.COOPERATIVE, None, "symmetric"),
}
EFFECTIVE_RULES = {
    "poking-cup": ("single_arm", "approach_shift", "shift", "offset"),
    "poking-mug": ("single_arm", "approach_shift", "shift", "offset"),
    "pivoting-bowl": ("primary_support", "symmetric", "shift", "offset"),
    "pivoting-box": ("primary_support", "pivot_frame", "shift", "offset"),
    "pivoting-bottle": ("primary_support", "pivot_frame", "shift", "offset"),
    "pushing-heavy_basket": ("symmetric", "proportional", "shift", "offset"),
    "wrapping-ball": ("symmetric", "symmetric", "shift", "offset"),
    "wrapping-basket": ("symmetric", "symmetric", "turned", "scale"),
}
"""Each pair's contact, size, height and depth rule: its skill's, unless the pair names another."""


def skill(name: str) -> Skill:
    found: Skill = plugins.get("skill", name)
    return found


def test_the_four_skills_are_registered_by_binomap() -> None:
    reg = plugins.registry("skill")
    assert reg.names() == sorted(EXPECTED)
    for name, (category, arm, rule) in EXPECTED.items():
        s = skill(name)
        assert (s.category, s.primary_arm, s.size_rule) == (category, arm, rule)
        assert reg.registration(name).distribution == "binomap"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_task_pairs_are_registered_and_agree_with_the_skill(name: str) -> None:
    s = skill(name)
    assert s.task_pairs
    for pair_name in s.task_pairs:
        pair = plugins.get("task_pair", pair_name)
        assert (pair.skill, pair.skill_category, pair.primary_arm) == (s.name, s.category, s.primary_arm)


def test_every_task_pair_is_served_by_its_skill() -> None:
    served = {p for name in EXPECTED for p in skill(name).task_pairs}
    assert served == set(plugins.registry("task_pair").names())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_hyperparameters_are_serialisable_and_build_the_settings(name: str) -> None:
    s = skill(name)
    defaults = s.default_hyperparameters()
    assert json.loads(json.dumps(defaults)) == defaults
    assert s.contact_settings() == ContactSettings()
    assert s.contact_settings({"gamma": 0.7}).gamma == 0.7
    assert s.adapt_settings({"min_gap_m": 0.05}).min_gap_m == 0.05
    assert s.refine_settings({"anchor_half_window": 2}).anchor_half_window == 2
    assert skill_settings(name) == s.refine_settings()
    assert s.contact_rule() == {"single_arm": "single_arm", "primary_support": "primary_support"}.get(
        s.category.value, "symmetric"
    )


def test_task_pairs_override_only_the_hyperparameters_they_declare() -> None:
    # the basket turns the hands four times in its window and the bowl once, briefly: n = 3 anchors
    # flatten those turns; both hands carry the bowl (its size rule keeps their squeeze, and an
    # unseen bowl is squeezed a little tighter than its slice's chord says); the bottle
    # is lifted by friction, which needs a press
    declared = {
        name: plugins.get("task_pair", name).hyperparameter_overrides()
        for name in plugins.registry("task_pair").names()
    }
    assert {name: h for name, h in declared.items() if h} == {
        "wrapping-basket": {
            "n_anchors": 22,
            "height_rule": "turned",
            "depth_rule": "scale",
            "squeeze_m": 0.012,
        },
        "pivoting-bowl": {"n_anchors": 8, "size_rule": "symmetric", "squeeze_m": 0.004, "level_grip": True},
        "pivoting-bottle": {"press_m": 0.005, "two_sided": True},
        "poking-mug": {"arc_scale": False},
    }
    assert skill_settings("wrapping", "basket").n_anchors == 22
    assert skill_settings("pivoting", "bowl").n_anchors == 8
    assert skill_settings("wrapping", "ball") == skill_settings("wrapping") == RefineSettings()
    assert skill_settings("pivoting", "box") == skill_settings("pivoting") == RefineSettings()
    assert skill_settings(None) == RefineSettings()
    skill = plugins.get("skill", "pivoting")
    assert skill.contact_settings(declared["pivoting-bottle"]).press_m == 0.005
    assert skill.contact_settings().press_m == 0.0
    assert (
        skill.contact_settings(declared["pivoting-bottle"]).two_sided
        and not skill.contact_settings().two_sided
    )
    assert skill.adapt_settings(declared["pivoting-bowl"]).squeeze_m == 0.004
    assert skill.adapt_settings().squeeze_m == 0.0


def test_a_bad_contact_rule_is_refused() -> None:
    with pytest.raises(
        ConfigError, match=r"unknown contact_rule 'shove' \(valid: primary_support, single_arm"
    ):
        skill("pivoting").contact_rule({"contact_rule": "shove"})


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_rule_a_skill_declares_is_registered(name: str) -> None:
    rules = skill(name).rule_names()
    assert rules["contact_rule"] in RULES
    assert size_rule(rules["size_rule"]).name == rules["size_rule"]
    assert height_rule(rules["height_rule"]).name == rules["height_rule"]
    assert depth_rule(rules["depth_rule"]).name == rules["depth_rule"]


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_rule_a_skill_declares_is_one_of_its_pairs_gets(name: str) -> None:
    """A skill declares the rules its pairs use: no rule of the skill is overridden by every pair."""
    pairs = [plugins.get("task_pair", p).hyperparameter_overrides() for p in skill(name).task_pairs]
    for key in RULE_KEYS:
        assert any(key not in overrides for overrides in pairs), f"every {name} pair overrides its {key}"


def test_each_pair_gets_its_skill_s_rules_unless_it_names_others() -> None:
    got = {}
    for name in plugins.registry("task_pair").names():
        pair = plugins.get("task_pair", name)
        rules = skill(pair.skill).rule_names(pair.hyperparameter_overrides())
        got[name] = tuple(rules[key] for key in RULE_KEYS)
    assert got == EFFECTIVE_RULES


@pytest.mark.parametrize(
    ("category", "matters"),
    [
        ("box", True),
        ("bottle", True),
        ("basket", True),
        ("heavy_basket", True),
        ("mug", True),
        ("cup", False),
        ("bowl", False),
        ("ball", False),
        (None, True),
    ],
)
def test_yaw_matters_for_objects_whose_orientation_does(category: str | None, matters: bool) -> None:
    assert skill("pivoting").yaw_matters(category) is matters


def test_a_conforming_primitive_has_no_violations() -> None:
    assert skill("pivoting").check_constraints(bowl_primitive("pivoting")) == []
    assert skill("wrapping").check_constraints(bowl_primitive("wrapping")) == []


def test_violations_name_what_is_wrong() -> None:
    prim = bowl_primitive("pivoting")
    wobbly = prim.right.positions + np.stack(
        [np.zeros(30), np.zeros(30), 0.03 * np.sin(np.linspace(0, 9, 30))], 1
    )
    wobbly[:, 0] = 0.02 * np.cos(np.linspace(0, 7, 30))
    bad = prim.model_copy(update={"right": prim.right.model_copy(update={"positions": wobbly})})
    found = skill("wrapping").check_constraints(bad)
    assert any("not 'wrapping'" in v for v in found)
    assert any("category is primary_support" in v for v in found)
    assert any("right arm is not coplanar" in v for v in found)


def test_pivoting_support_must_not_outrun_the_primary() -> None:
    prim = bowl_primitive("pivoting")
    swapped = prim.model_copy(update={"left": prim.right, "right": prim.left})
    assert any("support left arm travels" in v for v in skill("pivoting").motion_constraints(swapped))


def test_poking_idle_arm_must_stay_parked() -> None:
    prim = bowl_primitive("poking")
    moving = prim.left.positions + np.linspace(0.0, 0.05, 30)[:, None] * [1.0, 0.0, 0.0]
    busy = prim.model_copy(update={"left": prim.left.model_copy(update={"positions": moving})})
    assert any("idle left arm" in v for v in skill("poking").motion_constraints(busy))
    still = prim.left.model_copy(update={"positions": np.tile(prim.left.positions[0], (30, 1))})
    assert skill("poking").motion_constraints(prim.model_copy(update={"left": still})) == []


def test_pushing_arms_push_the_same_way() -> None:
    prim = bowl_primitive("wrapping").model_copy(update={"skill": "pushing"})
    forward = np.linspace(0.0, 0.1, 30)[:, None] * [1.0, 0.0, 0.0]
    same = prim.model_copy(
        update={
            a: prim.arm(a).model_copy(update={"positions": prim.arm(a).positions[0] + forward})
            for a in ("left", "right")
        }
    )
    assert skill("pushing").motion_constraints(same) == []
    apart = same.model_copy(
        update={"right": prim.right.model_copy(update={"positions": prim.right.positions[0] - forward})}
    )
    assert any("180 deg apart" in v for v in skill("pushing").motion_constraints(apart))
    idle = same.model_copy(
        update={
            "right": prim.right.model_copy(update={"positions": np.tile(prim.right.positions[0], (30, 1))})
        }
    )
    assert any("both arms must push" in v for v in skill("pushing").motion_constraints(idle))


def test_wrapping_arms_start_on_both_sides() -> None:
    prim = bowl_primitive("wrapping")
    swapped = prim.model_copy(update={"left": prim.right, "right": prim.left})
    assert any("opposite sides" in v for v in skill("wrapping").motion_constraints(swapped))


def test_geometry_helpers() -> None:
    line = np.linspace(0.0, 1.0, 11)[:, None] * [3.0, 4.0, 0.0]
    assert path_length(line) == pytest.approx(5.0)
    assert plane_residual(line) == pytest.approx(0.0, abs=1e-12)
    cube = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    assert plane_residual(cube) > 0.2


def test_a_skill_must_be_consistent() -> None:
    class Broken(Skill):
        name = "broken"
        category = SkillCategory.COOPERATIVE
        primary_arm = "left"
        size_rule = "symmetric"

        def motion_constraints(self, primitive: object) -> list[str]:  # type: ignore[override]
            return []

    with pytest.raises(ValueError, match="cooperative skills have no primary arm"):
        Broken()


def test_a_primitive_s_size_rule_hyperparameter_picks_the_rule() -> None:
    base = bowl_primitive("pivoting")
    declared = base.model_copy(update={"hyperparameters": {"size_rule": "symmetric"}})
    for primitive, rule in ((base, "pivot_frame"), (declared, "symmetric")):
        assert skill("pivoting").rule_names(primitive.hyperparameters)["size_rule"] == rule
        adapted = adapt_category(primitive, 1.1 * bowl_cloud())
        assert adapted.provenance.stage_settings[ADAPT_KEY]["size_rule"] == rule
