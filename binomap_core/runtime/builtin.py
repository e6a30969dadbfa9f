"""The built-in plugin of binomap_core, registered through the same manager as any other."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_contact_verifiers() -> list[Any]:
    """The operator-judged verifier for real robots and the PyBullet one (the default)."""
    from binomap_core.runtime.sim_verifier import SimVerifier
    from binomap_core.verifiers import ManualVerifier

    return [ManualVerifier(), SimVerifier()]


@hookimpl
def binomap_composer_steps() -> list[Any]:
    """The task composer's step types: perceive, skill, move, check, sequence, for_each, include."""
    from binomap_core.runtime.compose.steps import BUILTIN_STEP_TYPES

    return list(BUILTIN_STEP_TYPES)


@hookimpl
def binomap_composer_predicates() -> list[Any]:
    """The task composer's predicates: upright, on_table, at_rest, held, lifted, on_top."""
    from binomap_core.runtime.compose.predicates import BUILTIN_PREDICATES

    return list(BUILTIN_PREDICATES)
