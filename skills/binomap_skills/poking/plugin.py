"""Registers the poking skill, its task pairs and its nominal motions through the ``binomap``
plugin manager, with the same hooks a third-party skill uses."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """The poking skill."""
    from binomap_skills.poking.skill import PokingSkill

    return [PokingSkill()]


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """Its task pairs."""
    from binomap_skills.poking.pairs import task_pairs

    return list(task_pairs())


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """The nominal motion of each of its task pairs (for the synthetic demonstrator only)."""
    from binomap_core.nominal.model import NominalMotion
    from binomap_skills.poking import nominal

    return [
        NominalMotion(
            "poking-cup",
            nominal.cup,
            "fingertip into the mouth, hook the inner wall, turn about the bottom edge",
        ),
        NominalMotion("poking-mug", nominal.mug, "as the cup; the handle stays clear of the hand"),
    ]
