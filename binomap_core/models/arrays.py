"""Validated numpy array fields for pydantic models.

Arrays are stored as read-only ``float64`` numpy arrays, serialised as nested lists in JSON (floats
round-trip exactly through Python's ``repr``). A non-finite element is reported with its index.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import BeforeValidator, PlainSerializer, WithJsonSchema
from pydantic_core import PydanticCustomError


def as_float_array(value: Any) -> np.ndarray:
    """Convert ``value`` to a read-only float64 array, rejecting NaN, inf and non-numeric data.

    Raises:
        PydanticCustomError: ``not_numeric`` or ``not_finite`` (with the flat ``index`` of the
            first bad element in its context).
    """
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise PydanticCustomError(
            "not_numeric", "not a numeric array: {reason}", {"reason": str(exc)}
        ) from exc
    if arr.dtype == object:
        raise PydanticCustomError("not_numeric", "not a numeric array", {})
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        row = int(np.unravel_index(bad[0], arr.shape)[0]) if arr.ndim else 0
        raise PydanticCustomError(
            "not_finite",
            "index {index}: value {value} is not finite",
            {"index": row, "value": str(arr.flat[bad[0]])},
        )
    arr.setflags(write=False)
    return arr


def _to_list(arr: np.ndarray) -> list[Any]:
    out: list[Any] = arr.tolist()
    return out


FloatArray = Annotated[
    np.ndarray,
    BeforeValidator(as_float_array),
    PlainSerializer(_to_list, return_type=list, when_used="json"),
    WithJsonSchema({"type": "array", "items": {"anyOf": [{"type": "number"}, {"type": "array"}]}}),
]
"""A finite float64 numpy array of any shape; shapes are checked by the model that holds it."""


def require_shape(arr: np.ndarray, shape: tuple[int | None, ...], what: str) -> None:
    """Raise ``ValueError`` unless ``arr`` has ``shape`` (``None`` matches any length)."""
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape, strict=True)):
        want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{what} must have shape {want}, got {tuple(arr.shape)}")
