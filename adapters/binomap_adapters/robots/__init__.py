"""The built-in embodiments: ``dual_panda`` and ``dual_xarm6``."""

from binomap_adapters.robots.dual_panda import DualPanda
from binomap_adapters.robots.dual_xarm6 import DualXarm6

__all__ = ["DualPanda", "DualXarm6"]
