"""The four built-in skills, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_skills() -> list[Any]:
    """Poking, pivoting, pushing and wrapping."""
    from binomap_skills.pivoting import PivotingSkill
    from binomap_skills.poking import PokingSkill
    from binomap_skills.pushing import PushingSkill
    from binomap_skills.wrapping import WrappingSkill

    return [PokingSkill(), PivotingSkill(), PushingSkill(), WrappingSkill()]
