"""The persistent World a task runs in, and the layout it is built from."""

from binomap_core.runtime.world.layout import PlacedObject, WorldLayout
from binomap_core.runtime.world.world import StepResult, World

__all__ = ["PlacedObject", "StepResult", "World", "WorldLayout"]
