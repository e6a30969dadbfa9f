"""Object geometry as measured from a point cloud."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel


class ObjectGeometry(FrozenModel):
    """What stages 2 and 3 know about an object.

    Fields:
        centroid: (3,) centroid of the object's cloud in the task frame [m].
        extents: (3,) axis-aligned extents of the cloud along x, y, z [m].
        characteristic_dimension_m: Eq. 5's maximum extent along ``direction`` on the slice [m].
        direction: (3,) unit vector the characteristic dimension is measured along (the inter-arm
            direction) [-].
        slice_height_m: height above the table of the horizontal slice it was measured on [m].
        category: the object category name, if known.
        size: the instance's size parameters [m], if known.
    """

    centroid: FloatArray
    extents: FloatArray
    characteristic_dimension_m: float = Field(ge=0.0, allow_inf_nan=False)
    direction: FloatArray
    slice_height_m: float = Field(allow_inf_nan=False)
    category: str | None = None
    size: dict[str, float] = Field(default_factory=dict)

    @field_validator("centroid", "extents")
    @classmethod
    def _vec3(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (3,), "vector")
        return v

    @field_validator("direction")
    @classmethod
    def _unit(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (3,), "direction")
        if abs(float(np.linalg.norm(v)) - 1.0) > 1e-6:
            raise ValueError("direction must be a unit vector")
        return v
