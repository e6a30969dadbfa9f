"""Registers the wrapping skill, its task pairs and its nominal motions through the ``binomap``
plugin manager, with the same hooks a third-party skill uses."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """The wrapping skill."""
    from binomap_skills.wrapping.skill import WrappingSkill

    return [WrappingSkill()]


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """Its task pairs."""
    from binomap_skills.wrapping.pairs import task_pairs

    return list(task_pairs())


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """The nominal motion of each of its task pairs (for the synthetic demonstrator only)."""
    from binomap_core.nominal.model import NominalMotion
    from binomap_skills.wrapping import nominal

    return [
        NominalMotion(
            "wrapping-basket",
            nominal.basket,
            "squeeze the side walls, turn 80 deg, let it fall onto its end; again",
            nominal.basket_for_hand,
        ),
        NominalMotion(
            "wrapping-ball",
            nominal.ball,
            "squeeze below the equator with the finger side faces, lift, carry, set down",
        ),
    ]
