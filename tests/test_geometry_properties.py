"""Hypothesis properties of the geometry: Eq. 2's plane fit, SLERP anchors, Eq. 4 and Eq. 5."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from binomap_core.geometry.cloud import characteristic_dimension
from binomap_core.models import BimanualPrimitive, ObjectGeometry, PoseTrajectory
from binomap_core.stages.contact import ContactSettings, make_candidate, scale_about
from binomap_core.stages.refine import RefineSettings, fit_plane, refine_arm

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


@PROPERTY
@given(seed=SEEDS, dx=st.floats(-0.5, 0.5), dy=st.floats(-0.5, 0.5))
def test_characteristic_dimension_invariant_to_translation(seed: int, dx: float, dy: float) -> None:
    rng = np.random.default_rng(seed)
    cloud = _box_cloud(rng)
    direction = np.array([0.0, 1.0, 0.0])
    base = characteristic_dimension(cloud, direction)
    moved = characteristic_dimension(cloud + np.array([dx, dy, 0.0]), direction)
    assert abs(base - moved) < 1e-9


def _random_path(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.cumsum(rng.normal(0.0, 0.01, (n, 3)), axis=0) + rng.uniform(-0.3, 0.3, 3)


@PROPERTY
@given(seed=SEEDS, n=st.integers(2, 40))
def test_eq4_with_unit_scale_is_the_identity(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    support, primary = _random_path(rng, n), _random_path(rng, n)
    np.testing.assert_allclose(scale_about(support, primary, 1.0), primary, rtol=0, atol=1e-15)
    mid = 0.5 * (support + primary)
    np.testing.assert_allclose(scale_about(mid, primary, 1.0), primary, rtol=0, atol=1e-15)


@PROPERTY
@given(seed=SEEDS, scale=st.floats(0.5, 1.5))
def test_eq4_scales_distances_to_the_support_arm(seed: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    support, primary = _random_path(rng, 10), _random_path(rng, 10)
    moved = scale_about(support, primary, scale)
    np.testing.assert_allclose(
        np.linalg.norm(moved - support, axis=1), scale * np.linalg.norm(primary - support, axis=1), atol=1e-12
    )


@PROPERTY
@given(seed=SEEDS, shift=st.floats(0.0, 0.02))
def test_primary_support_candidate_keeps_the_support_arm(seed: int, shift: float) -> None:
    rng = np.random.default_rng(seed)
    n = 12
    t = np.linspace(0.0, 1.0, n)
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    left = PoseTrajectory(times=t, positions=_random_path(rng, n) + np.array([0, 0.15, 0]), quaternions=quats)
    right = PoseTrajectory(
        times=t, positions=_random_path(rng, n) - np.array([0, 0.15, 0]), quaternions=quats
    )
    cloud = rng.uniform(-0.04, 0.04, (300, 3)) + 0.5 * (left.positions[0] + right.positions[0])
    geometry = ObjectGeometry(centroid=cloud.mean(0), extents=[0.08] * 3, characteristic_dimension_m=0.08,
                              direction=[0, 1, 0], slice_height_m=0.0)  # fmt: skip
    prim = BimanualPrimitive(skill="pivoting", category="primary_support", primary_arm="right", left=left,
                             right=right, base_object=geometry, base_cloud=cloud)  # fmt: skip
    made = make_candidate(
        prim, cloud, 0.005 + shift, "primary_support", ContactSettings(correct_support=False)
    )
    assert np.array_equal(made.primitive.left.positions, prim.left.positions)  # Eq. 4 as written
    np.testing.assert_allclose(
        made.primitive.right.positions, scale_about(left.positions, right.positions, made.scale), atol=1e-12
    )


@PROPERTY
@given(seed=SEEDS, n=st.integers(12, 60), anchors=st.integers(0, 4))
def test_slerp_path_hits_its_anchors_and_stays_unit_norm(seed: int, n: int, anchors: int) -> None:
    rng = np.random.default_rng(seed)
    times = np.sort(rng.uniform(0.0, 3.0, n)) + np.arange(n) * 1e-3
    raw = PoseTrajectory(
        times=times,
        positions=_random_path(rng, n),
        quaternions=Rotation.random(n, random_state=rng).as_quat(),
    )
    config = RefineSettings(n_anchors=anchors, anchor_half_window=0)
    refined, report = refine_arm(raw, times, config)
    assert np.allclose(np.linalg.norm(refined.quaternions, axis=1), 1.0, atol=1e-12)
    assert len(report.anchor_times_s) >= 2
    for t_anchor in report.anchor_times_s:
        i = int(np.flatnonzero(times == t_anchor)[0])
        assert (Rotation.from_quat(refined.quaternions[i]) * raw.rotations()[i].inv()).magnitude() < 1e-9
