"""Base classes shared by every binomap data model and file type."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


class FrozenModel(BaseModel):
    """A frozen, strictly validated model whose equality compares arrays element-wise."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return _equal(dict(self), dict(other))

    def __hash__(self) -> int:  # frozen models are hashable by identity of their content shape
        return hash((type(self).__name__, tuple(dict(self).keys())))


class VersionedFile(FrozenModel):
    """A model that is saved as a file: it carries ``kind`` and ``schema_version``.

    Subclasses set ``KIND`` and ``SCHEMA_VERSION``. Built in code, both default to the class's
    values; read from a file, both must be present (:func:`binomap_core.io.parse_model`) and a
    loader refuses any other version.
    """

    KIND: ClassVar[str] = ""
    SCHEMA_VERSION: ClassVar[int] = 1

    kind: str = Field(default="", validate_default=True)
    schema_version: int = Field(default=0, validate_default=True)

    @field_validator("kind")
    @classmethod
    def _check_kind(cls, value: str) -> str:
        if value == "":
            return cls.KIND
        if value != cls.KIND:
            raise ValueError(f"kind must be '{cls.KIND}', got '{value}'")
        return value

    @field_validator("schema_version")
    @classmethod
    def _check_version(cls, value: int) -> int:
        if value == 0:
            return cls.SCHEMA_VERSION
        if value != cls.SCHEMA_VERSION:
            raise ValueError(
                f"unknown schema_version {value} for a {cls.KIND} file (this binomap reads version "
                f"{cls.SCHEMA_VERSION})"
            )
        return value
