"""Point-cloud geometry: slices, Eq. 5, bad clouds, and in-plane displacement by ICP on rendered clouds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from binomap_core.errors import PerceptionError
from binomap_core.geometry.cloud import (
    bounds,
    characteristic_dimension,
    check_cloud,
    horizontal_slice,
    measure_geometry,
    planar_displacement,
)
from binomap_core.objects import get_category, link_pose
from binomap_core.perception.measure import TableWorld


def _ring(radius: float, z: float, n: int = 720) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.full(n, z)])


def test_characteristic_dimension_of_circle_and_rotated_rectangle():
    assert characteristic_dimension(_ring(0.05, 0.0), np.array([0, 1.0, 0])) == pytest.approx(0.1, abs=2e-4)
    # A 0.2 x 0.1 rectangle's outline: the chord parallel to its short side is 0.1 long.
    s = np.linspace(-0.5, 0.5, 400)
    outline = np.vstack(
        [np.column_stack([0.2 * s, np.full_like(s, y), np.zeros_like(s)]) for y in (-0.05, 0.05)]
        + [np.column_stack([np.full_like(s, x), 0.1 * s, np.zeros_like(s)]) for x in (-0.1, 0.1)]
    )
    assert characteristic_dimension(outline, np.array([0, 1.0, 0])) == pytest.approx(0.1, abs=1e-6)
    assert characteristic_dimension(outline, np.array([1.0, 0, 0])) == pytest.approx(0.2, abs=1e-6)


def test_slice_and_measure_geometry():
    cloud = np.vstack([_ring(0.04, z) for z in np.linspace(0, 0.1, 51)])
    sl = horizontal_slice(cloud, 0.05, 0.002)
    assert np.allclose(sl[:, 2], 0.05)
    g = measure_geometry(cloud, np.array([0, 2.0, 0]), 0.05, category="cup")
    assert g.characteristic_dimension_m == pytest.approx(0.08, abs=3e-4)
    assert np.allclose(g.direction, [0, 1, 0]) and g.category == "cup"
    assert np.allclose(
        bounds(cloud + np.array([0, 0, 0.01]), support_height_m=0.0).extents, [0.08, 0.08, 0.11], atol=1e-3
    )


@pytest.mark.parametrize(
    "bad", [np.zeros((0, 3)), np.zeros((50, 3)), np.zeros((5, 2)), np.full((20, 3), np.nan)]
)
def test_bad_clouds_raise_perception_error(bad):
    with pytest.raises(PerceptionError, match="obj"):
        check_cloud(bad, "obj")


def test_a_slice_between_a_thinned_clouds_layers_is_taken_wider():
    # A wall thinned to 3 mm voxels: rings 3 mm apart. A 2 mm slice halfway between two rings
    # holds nothing; it is taken again 4 mm thick and holds both neighbours.
    layered = np.vstack([_ring(0.04, z) for z in np.arange(0.0, 0.1, 0.003)])
    assert not (np.abs(layered[:, 2] - 0.0795) <= 0.001).any()
    sl = horizontal_slice(layered, 0.0795, 0.002)
    assert sorted(set(np.round(sl[:, 2], 4))) == [0.078, 0.081]
    assert characteristic_dimension(sl, np.array([0, 1.0, 0])) == pytest.approx(0.08, abs=3e-4)


def test_slice_above_the_object_is_a_clear_error():
    with pytest.raises(PerceptionError, match=r"slice at z = 0\.5000"):
        horizontal_slice(_ring(0.04, 0.0), 0.5)


# (category, state): yaw is checked only where it is defined (box, bottle lying, basket, mug).
CASES = [
    ("cup", "upright", False),
    ("mug", "upright", True),
    ("bowl", "upright", False),
    ("box", "upright", True),
    ("bottle", "lying", True),
    ("basket", "upright", True),
    ("ball", "upright", False),
]
MOVE = (0.03, -0.02, math.radians(25.0))


@pytest.fixture(scope="session")
def moved_clouds():
    out = {}
    with TableWorld() as world:
        x0, y0 = (float(v) for v in world.table.centre_xy_m)
        for name, state, _ in CASES:
            cat = get_category(name)
            cams = world.cameras_for(cat, cat.base)
            clouds, poses = [], []
            for dx, dy, yaw in ((0.0, 0.0, 0.0), MOVE):  # rendered without stepping: exact poses
                body = world.spawn(cat, cat.base, (x0 + dx, y0 + dy), yaw, state).body_id
                poses.append(link_pose(world.client_id, body))
                clouds.append(world.object_cloud(body, cams))
                import pybullet as p

                p.removeBody(body, physicsClientId=world.client_id)
            out[name] = (clouds, poses)
    return out


@pytest.mark.parametrize(("name", "state", "yaw_defined"), CASES)
def test_planar_displacement_from_two_clouds(moved_clouds, name, state, yaw_defined):
    (a, b), (Ta, Tb) = moved_clouds[name]
    d = planar_displacement(a, b)
    # The found motion must carry the object's origin (its axis / centre) to where it went; dx, dy
    # are the motion of the first cloud's centroid under it.
    moved_origin = d.transform @ Ta[:, 3]
    assert np.linalg.norm(moved_origin[:2] - Tb[:2, 3]) <= 0.003, (moved_origin, Tb[:3, 3])
    c = a.mean(axis=0)
    assert np.allclose([d.dx, d.dy], (d.transform[:3, :3] @ c + d.transform[:3, 3] - c)[:2], atol=1e-9)
    if yaw_defined:
        period = math.pi if name in ("box", "basket") else 2 * math.pi  # two-fold symmetric shapes
        err = (d.yaw - MOVE[2] + 0.5 * period) % period - 0.5 * period
        assert abs(math.degrees(err)) <= 2.0, math.degrees(d.yaw)


def test_icp_gives_the_same_motion_to_the_last_bit_and_leaves_open3d_threads_alone(moved_clouds):
    import open3d as o3d

    (a, b), _ = moved_clouds["box"]
    threads = o3d.utility.get_max_threads()
    runs = [planar_displacement(a, b) for _ in range(3)]
    assert len({(d.dx, d.dy, d.yaw, d.transform.tobytes()) for d in runs}) == 1
    assert o3d.utility.get_max_threads() == threads


def test_a_half_turn_symmetric_body_starts_icp_over_half_a_turn(moved_clouds):
    """A box looks the same turned by pi: four starts over half a turn (the first four of the eight
    over a whole turn, to the bit) find its yaw modulo pi as the eight do."""
    (a, b), _ = moved_clouds["box"]
    whole = planar_displacement(a, b, yaw_candidates=8)
    half = planar_displacement(a, b, yaw_candidates=4, yaw_symmetry=2)
    err = (half.yaw - whole.yaw + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    assert abs(math.degrees(err)) <= 0.5, (half.yaw, whole.yaw)
    with pytest.raises(ValueError, match="yaw_symmetry"):
        planar_displacement(a, b, yaw_symmetry=0)


def test_voxel_downsample_keeps_the_extent_with_fewer_points() -> None:
    from binomap_core.geometry.cloud import voxel_downsample

    dense = np.random.default_rng(0).uniform(-0.05, 0.05, (20000, 3))
    thin = voxel_downsample(dense, 0.01)
    assert 1000 <= len(thin) <= 11**3  # a 10 cm cube in 1 cm voxels, with the grid offset
    np.testing.assert_allclose(thin.min(axis=0), dense.min(axis=0), atol=0.006)
    np.testing.assert_allclose(thin.max(axis=0), dense.max(axis=0), atol=0.006)
