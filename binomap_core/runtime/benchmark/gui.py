"""A rollout runner that shows its runs in a PyBullet window (``binomap execute --gui``)."""

from __future__ import annotations

from binomap_adapters.sim.backend import PhysicsSettings, SimBackend
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.tasks.model import TaskPair


class GuiRunner(RolloutRunner):
    """A rollout runner whose backends open a PyBullet GUI window (``--gui``)."""

    def backend(self, pair: TaskPair) -> SimBackend:
        """The pair's backend with a window (one per physics setting)."""
        key = (pair.timestep_s, pair.solver_iterations)
        windows: dict[tuple[float, int], SimBackend] = self.__dict__.setdefault("_windows", {})
        if key not in windows:
            physics = PhysicsSettings(timestep_s=pair.timestep_s, solver_iterations=pair.solver_iterations)
            windows[key] = SimBackend(self.adapter, physics, gui=True)
        return windows[key]

    def close(self) -> None:
        """Close every window."""
        for b in self.__dict__.pop("_windows", {}).values():
            b.close()
        super().close()
