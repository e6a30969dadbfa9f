"""Hypothesis properties of the geometry: Eq. 2's plane fit and Eq. 5's characteristic dimension."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from binomap_core.geometry.cloud import characteristic_dimension
from binomap_core.stages.refine import fit_plane

PROPERTY = settings(max_examples=200, deadline=None)
SEEDS = st.integers(0, 2**32 - 1)


def _noisy_plane(rng: np.random.Generator, n: int = 40) -> np.ndarray:
    u, v = rng.uniform(-0.2, 0.2, (2, n))
    return np.stack([u, v, 0.3 * u - 0.1 * v + rng.normal(0.0, 0.003, n)], axis=1)


@PROPERTY
@given(seed=SEEDS, shift=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
def test_plane_fit_is_invariant_to_rigid_motions(seed: int, shift: list[float]) -> None:
    rng = np.random.default_rng(seed)
    points = _noisy_plane(rng)
    R = Rotation.random(random_state=rng).as_matrix()
    moved = points @ R.T + np.array(shift)
    a, b = fit_plane(points), fit_plane(moved)
    assert abs(abs(float((R @ a.normal) @ b.normal)) - 1.0) < 1e-9
    assert np.allclose(R @ a.origin + shift, b.origin, atol=1e-9)
    assert abs(a.rms_residual_m - b.rms_residual_m) < 1e-9


def _box_cloud(rng: np.random.Generator) -> np.ndarray:
    size = rng.uniform(0.05, 0.2, 3)
    return rng.uniform(-size / 2, size / 2, (400, 3)) + np.array([0.0, 0.0, size[2] / 2])


@PROPERTY
@given(seed=SEEDS, yaw=st.floats(-np.pi, np.pi), dz=st.floats(-0.5, 0.5))
def test_characteristic_dimension_invariant_to_z_rotation_and_vertical_shift(
    seed: int, yaw: float, dz: float
) -> None:
    rng = np.random.default_rng(seed)
    cloud = _box_cloud(rng)
    direction = np.array([1.0, 0.3, 0.0])
    Rz = Rotation.from_euler("z", yaw).as_matrix()
    base = characteristic_dimension(cloud, direction, bin_width_m=1.0)
    turned = characteristic_dimension(
        cloud @ Rz.T + np.array([0.0, 0.0, dz]), Rz @ direction, bin_width_m=1.0
    )
    assert abs(base - turned) < 1e-9


@pytest.mark.xfail(
    strict=True,
    reason="characteristic_dimension bins strips at absolute multiples of bin_width_m across the "
    "direction, so a sideways shift regroups the points (about 1 mm on a 10 cm box)",
)
@PROPERTY
@given(seed=SEEDS, dx=st.floats(-0.5, 0.5), dy=st.floats(-0.5, 0.5))
def test_characteristic_dimension_invariant_to_translation(seed: int, dx: float, dy: float) -> None:
    rng = np.random.default_rng(seed)
    cloud = _box_cloud(rng)
    direction = np.array([0.0, 1.0, 0.0])
    base = characteristic_dimension(cloud, direction)
    moved = characteristic_dimension(cloud + np.array([dx, dy, 0.0]), direction)
    assert abs(base - moved) < 1e-9
