"""A rollout runner that shows its runs in a PyBullet window (``binomap execute --gui``)."""

from __future__ import annotations

from binomap_adapters.sim.backend import SimBackend
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.scenes.model import PhysicsSettings


class GuiRunner(RolloutRunner):
    """A rollout runner whose backends open a PyBullet GUI window (``--gui``), one per physics setting."""

    def _new_backend(self, physics: PhysicsSettings) -> SimBackend:
        return SimBackend(self.adapter, physics, gui=True)
