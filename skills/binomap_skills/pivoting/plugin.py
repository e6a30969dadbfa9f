"""Registers the pivoting skill, its task pairs and its nominal motions through the ``binomap``
plugin manager, with the same hooks a third-party skill uses."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """The pivoting skill."""
    from binomap_skills.pivoting.skill import PivotingSkill

    return [PivotingSkill()]


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """Its task pairs."""
    from binomap_skills.pivoting.pairs import task_pairs

    return list(task_pairs())


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """The nominal motion of each of its task pairs (for the synthetic demonstrator only)."""
    from binomap_core.nominal.model import NominalMotion
    from binomap_skills.pivoting import nominal

    return [
        NominalMotion(
            "pivoting-bowl",
            nominal.bowl,
            "squeeze the dome low at +-y, lift, turn 75 deg about the grasp axis, set it down past tipping",
            nominal.bowl_for_hand,
        ),
        NominalMotion(
            "pivoting-box",
            nominal.box,
            "hold the top +y edge (support), push the -y side face round the +y bottom edge by 90 deg",
        ),
        NominalMotion(
            "pivoting-bottle",
            nominal.bottle,
            "hold the base's top edge (support), push the cap end round the base's lower edge by 80 deg",
        ),
    ]
