"""Stage 3's measurements (Eq. 5): the measuring direction, and both objects' characteristic
dimensions, heights, lengths and depths (:class:`SizeMeasure`, :func:`measure_size`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import InputError
from binomap_core.geometry.cloud import bounds, characteristic_dimension, check_cloud, horizontal_slice
from binomap_core.models import Arm, BimanualPrimitive, ObjectGeometry
from binomap_core.stages.adapt.settings import AdaptSettings, ObjectInput


def horizontal_unit(vector: np.ndarray) -> np.ndarray:
    """``vector`` (3,) with its z dropped, normalised [-].

    Raises:
        InputError: the vector is (nearly) vertical.
    """
    v = np.array(vector, dtype=np.float64)
    v[2] = 0.0
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        raise InputError(
            "the measuring direction has no horizontal component (the arms start one above the other)"
        )
    return v / n


def across(direction: np.ndarray) -> np.ndarray:
    """The horizontal unit (3,) across the horizontal ``direction`` (turned +90 deg about z) [-]."""
    return np.array([-direction[1], direction[0], 0.0])


def base_centroid(primitive: BimanualPrimitive) -> np.ndarray:
    """o_base's centre (3,) [m]: its cloud's bounding-box centre, else its geometry's centroid."""
    if primitive.base_cloud is not None:
        return np.asarray(bounds(primitive.base_cloud, 0.0, "o_base").centre)
    return np.asarray(primitive.base_object.centroid)


def object_top(obj: ObjectInput, what: str) -> float:
    """The height of the object's top above the table [m] (``what`` names it in errors)."""
    if isinstance(obj, ObjectGeometry):
        return float(obj.centroid[2] + 0.5 * obj.extents[2])
    return float(bounds(obj, 0.0, what).upper[2])


def inter_arm_direction(primitive: BimanualPrimitive) -> np.ndarray:
    """Eq. 5's direction p^L_ts - p^R_ts at the first waypoint, made horizontal (3,) [-]."""
    return horizontal_unit(primitive.left.positions[0] - primitive.right.positions[0])


def approach_direction(primitive: BimanualPrimitive, arm: Arm) -> np.ndarray:
    """Horizontal unit from ``arm``'s first waypoint towards o_base's centroid (3,) [-]."""
    return horizontal_unit(base_centroid(primitive) - primitive.arm(arm).positions[0])


@dataclass(frozen=True)
class SizeMeasure:
    """Eq. 5 on both objects: characteristic dimensions D [m], slice heights [m], heights H [m], the
    lengths L [m], the whole clouds' extents along the measuring direction (D when a geometry is
    given), and the depths E [m], their extents across it (horizontal; equal when a geometry is
    given)."""

    base_dimension_m: float
    new_dimension_m: float
    base_slice_m: float
    new_slice_m: float
    base_height_m: float
    new_height_m: float
    base_depth_m: float = 1.0
    new_depth_m: float = 1.0
    base_length_m: float = 1.0
    new_length_m: float = 1.0

    @property
    def depth_ratio(self) -> float:
        """E_new / E_base [-]."""
        return self.new_depth_m / self.base_depth_m

    @property
    def delta_size_m(self) -> float:
        """δ_size = D_new - D_base [m]."""
        return self.new_dimension_m - self.base_dimension_m

    @property
    def height_ratio(self) -> float:
        """H_new / H_base [-]."""
        return self.new_height_m / self.base_height_m


def measure_size(
    primitive: BimanualPrimitive, o_new: ObjectInput, direction: np.ndarray, settings: AdaptSettings
) -> SizeMeasure:
    """Eq. 5: the characteristic dimension of o_base (on its slice) and of o_new (on the slice at the
    same fraction of its height), along ``direction`` [-].

    Raises:
        PerceptionError: a cloud is empty, or a slice holds too few points.
        InputError: the base object's height is not positive.
    """
    geo = primitive.base_object
    base = primitive.base_cloud
    h_base = object_top(geo if base is None else base, "o_base")
    if h_base <= 0.0:
        raise InputError(f"the base object's height is {h_base:.4f} m: it must lie above the table")
    h_new = object_top(o_new, "o_new")
    base_slice = geo.slice_height_m
    new_slice = base_slice * h_new / h_base
    d_base = geo.characteristic_dimension_m if base is None else _chord(base, base_slice, direction, settings)
    if isinstance(o_new, ObjectGeometry):
        d_new = o_new.characteristic_dimension_m
    else:
        d_new = _chord(o_new, new_slice, direction, settings, "o_new")
    if base is None or isinstance(o_new, ObjectGeometry):
        return SizeMeasure(
            d_base, d_new, base_slice, new_slice, h_base, h_new, base_length_m=d_base, new_length_m=d_new
        )
    side = across(direction)
    depths = (_extent(base, side, "o_base"), _extent(o_new, side, "o_new"))
    lengths = (_extent(base, direction, "o_base"), _extent(o_new, direction, "o_new"))
    return SizeMeasure(d_base, d_new, base_slice, new_slice, h_base, h_new, *depths, *lengths)


def _extent(cloud: np.ndarray, direction: np.ndarray, what: str) -> float:
    """The extent of the whole cloud along ``direction`` [m] (for the depth too: a slice of o_base's
    stored, thinned cloud can hold too few points to span the object)."""
    along = check_cloud(cloud, what) @ direction
    return float(along.max() - along.min())


def _chord(
    cloud: np.ndarray, height_m: float, direction: np.ndarray, settings: AdaptSettings, what: str = "o_base"
) -> float:
    """The longest chord along ``direction`` of the cloud's slice at ``height_m`` (Eq. 5) [m]."""
    return characteristic_dimension(
        horizontal_slice(cloud, height_m, settings.slice_thickness_m, what), direction
    )
