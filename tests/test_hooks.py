"""One test per hookspec (a meta-test below enforces it), and the docs entry of every hook."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import pytest

from binomap_core import hookspecs, plugins

from .test_plugins import Thing, _plugin, _registry

DOCS = Path(__file__).resolve().parents[1] / "docs" / "hooks.md"
HOOKS = sorted(n for n, f in vars(hookspecs).items() if n.startswith("binomap_") and inspect.isfunction(f))


def _roundtrip(hook: str) -> None:
    kind = next(k for k, h in plugins.KINDS.items() if h == hook)
    thing = Thing(f"test-{kind}")
    reg = _registry(kind, _plugin(hook, thing))
    assert reg.get(thing.name) is thing
    assert reg.registration(thing.name).kind == kind


def test_hook_binomap_skills() -> None:
    _roundtrip("binomap_skills")


def test_hook_binomap_size_rules() -> None:
    _roundtrip("binomap_size_rules")
    builtin = plugins.collect("size_rule", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["approach_shift", "pivot_frame", "primary_scale", "proportional", "symmetric"]


def test_hook_binomap_height_rules() -> None:
    _roundtrip("binomap_height_rules")
    builtin = plugins.collect("height_rule", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["scale", "shift", "turned"]


def test_hook_binomap_depth_rules() -> None:
    _roundtrip("binomap_depth_rules")
    builtin = plugins.collect("depth_rule", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["offset", "scale"]


def test_hook_binomap_robots() -> None:
    _roundtrip("binomap_robots")


def test_hook_binomap_object_categories() -> None:
    _roundtrip("binomap_object_categories")


def test_hook_binomap_perception_backends() -> None:
    _roundtrip("binomap_perception_backends")


def test_hook_binomap_grasp_generators() -> None:
    _roundtrip("binomap_grasp_generators")
    builtin = plugins.collect("grasp_generator", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["antipodal"]


def test_hook_binomap_task_planners() -> None:
    _roundtrip("binomap_task_planners")
    builtin = plugins.collect("task_planner", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["grammar", "transformers"]


def test_hook_binomap_hand_trackers() -> None:
    _roundtrip("binomap_hand_trackers")


def test_hook_binomap_contact_verifiers() -> None:
    _roundtrip("binomap_contact_verifiers")


def test_hook_binomap_composer_steps() -> None:
    _roundtrip("binomap_composer_steps")
    builtin = plugins.collect("composer_step", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == [
        "check",
        "disturb",
        "for_each",
        "grasp",
        "include",
        "lift",
        "move",
        "perceive",
        "place",
        "pour",
        "release",
        "sequence",
        "skill",
    ]


def test_hook_binomap_composer_predicates() -> None:
    _roundtrip("binomap_composer_predicates")
    builtin = plugins.collect("composer_predicate", plugins.build_plugin_manager(load_entry_points=False))
    assert builtin.names() == ["at_rest", "contains", "held", "lifted", "on_table", "on_top", "upright"]


def test_hook_binomap_task_pairs() -> None:
    _roundtrip("binomap_task_pairs")


def test_hook_binomap_nominal_motions() -> None:
    _roundtrip("binomap_nominal_motions")


def test_every_kind_has_a_hookspec() -> None:
    assert sorted(plugins.KINDS.values()) == HOOKS


@pytest.mark.parametrize("hook", HOOKS)
def test_every_hookspec_has_a_test(hook: str) -> None:
    assert callable(getattr(sys.modules[__name__], f"test_hook_{hook}", None)), f"no test_hook_{hook}"


@pytest.mark.parametrize("hook", HOOKS)
def test_every_hookspec_is_documented(hook: str) -> None:
    text = DOCS.read_text()
    signature = f"{hook}{inspect.signature(getattr(hookspecs, hook))}".replace("'", "")
    assert f"### `{hook}`" in text, f"docs/hooks.md has no section for {hook}"
    assert signature in text, f"docs/hooks.md does not show the signature {signature}"


def test_a_skill_package_registers_its_skill_pairs_motions_and_rules() -> None:
    from dataclasses import replace

    from binomap_core.skill.package import SkillPackage
    from binomap_core.stages.adapt.size_rules import SizeRule
    from binomap_skills.pushing.skill import PushingSkill

    class Shoving(PushingSkill):
        name = "shoving"
        task_pairs = ("shoving-heavy_basket",)
        size_rule = "shove"

    base = plugins.get("task_pair", "pushing-heavy_basket")
    pair = replace(base, name="shoving-heavy_basket", skill="shoving")
    rule = SizeRule("shove", plugins.get("size_rule", "symmetric").resize, "as symmetric")
    pm = plugins.build_plugin_manager(
        (SkillPackage(Shoving, task_pairs=[pair], size_rules=[rule]),), load_entry_points=False
    )
    assert "shoving" in plugins.collect("skill", pm)
    assert plugins.collect("task_pair", pm).get("shoving-heavy_basket") is pair
    assert plugins.collect("size_rule", pm).get("shove") is rule
    assert "shoving-heavy_basket" not in plugins.collect("nominal_motion", pm)
