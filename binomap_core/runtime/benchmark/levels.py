"""The levels of a benchmark series (importable without the physics stack, for the CLI parser)."""

from __future__ import annotations

from typing import Literal

BenchLevel = Literal["instance", "category"]
"""instance: seeded placements of the base instance; category: the category's other instances."""
BENCH_LEVELS: tuple[BenchLevel, ...] = ("instance", "category")
