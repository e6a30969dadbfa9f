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
