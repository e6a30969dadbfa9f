"""The plugin module named by the ``binomap`` entry point: skill, size rule, task pair and nominal
motion, through the same hooks the built-in skills use."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """The tilting skill."""
    from binomap_tilting.skill import TiltingSkill

    return [TiltingSkill()]


@hookimpl
def binomap_size_rules() -> list[Any]:
    """Its size rule, ``stroke_scale``."""
    from binomap_tilting.rules import STROKE_SCALE

    return [STROKE_SCALE]


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """Its task pair."""
    from binomap_tilting.pair import TILTING_BOX

    return [TILTING_BOX]


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """The pair's nominal motion (for the synthetic demonstrator only)."""
    from binomap_core.nominal import NominalMotion
    from binomap_tilting.nominal import build

    return [NominalMotion("tilting-box", build, "push the top edge along +x past the tipping point")]
