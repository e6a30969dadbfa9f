"""What a benchmark result keeps of the primitive it ran: where it lies, its content hash, whether
the run learned it, and which learning components were off when it was learned."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.benchmark.learning import ablations_of

PRIMITIVE_SUFFIX = ".primitive.json"
"""Suffix of the learned primitive's file written beside a result file."""


def primitive_sha256(primitive: BimanualPrimitive) -> str:
    """Hex SHA-256 of the primitive's content (its canonical pydantic JSON).

    The same for the primitive in memory and for any file it was saved to and read back (the round
    trip keeps every bit), whatever the file's indentation or whether its arrays lie in a sidecar;
    it is not the hash of a file's bytes."""
    return hashlib.sha256(primitive.model_dump_json().encode()).hexdigest()


def learned_primitive_path(out: Path) -> Path:
    """Where a result written to ``out`` keeps the primitive its run learned: ``out`` with the
    suffix :data:`PRIMITIVE_SUFFIX` (``bench.json`` -> ``bench.primitive.json``)."""
    return out.with_suffix(PRIMITIVE_SUFFIX)


@dataclass(frozen=True)
class PrimitiveRecord:
    """The primitive a result ran.

    Fields:
        sha256: :func:`primitive_sha256` of it.
        path: the file it was read from, or the one the run wrote it to; ``None`` when the run
            learned it and wrote no result file, so it is kept nowhere.
        learned: the run learned it (otherwise it was read from ``path``).
        ablated: the learning components that were off when it was learned (:func:`ablations_of`;
            empty: the full method); ``None`` when it records no learning (a designed motion).
    """

    sha256: str
    path: Path | None
    learned: bool
    ablated: tuple[str, ...] | None

    @classmethod
    def of(cls, primitive: BimanualPrimitive, path: Path | None, learned: bool) -> PrimitiveRecord:
        """The record of ``primitive``, kept at ``path``."""
        return cls(primitive_sha256(primitive), path, learned, ablations_of(primitive))

    def to_dict(self) -> dict[str, Any]:
        """The record as JSON: ``path`` a string or null, ``ablated`` a list, left out when ``None``."""
        data: dict[str, Any] = {
            "sha256": self.sha256,
            "path": None if self.path is None else str(self.path),
            "learned": self.learned,
        }
        if self.ablated is not None:
            data["ablated"] = list(self.ablated)
        return data
