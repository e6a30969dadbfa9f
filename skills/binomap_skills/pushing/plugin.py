"""Registers the pushing skill, its task pairs and its nominal motions through the ``binomap``
plugin manager, with the same hooks a third-party skill uses."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """The pushing skill."""
    from binomap_skills.pushing.skill import PushingSkill

    return [PushingSkill()]


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """Its task pairs."""
    from binomap_skills.pushing.pairs import task_pairs

    return list(task_pairs())


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """The nominal motion of each of its task pairs (for the synthetic demonstrator only)."""
    from binomap_core.nominal.model import NominalMotion
    from binomap_skills.pushing import nominal

    return [
        NominalMotion("pushing-heavy_basket", nominal.heavy_basket, "both hands on the -x wall, push +x"),
    ]
