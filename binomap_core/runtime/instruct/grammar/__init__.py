"""The ``grammar`` task planner: a deterministic semantic parser over the catalogue, no model
(``docs/planners.md``)."""

from __future__ import annotations

from binomap_core.runtime.instruct.grammar.planner import GrammarPlanner

__all__ = ["GrammarPlanner"]
