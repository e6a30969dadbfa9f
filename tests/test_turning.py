"""Stage 3's pivot_frame size rule: hands that ride a lying box as it turns about its bottom edge."""

from __future__ import annotations

import numpy as np
import pytest

from binomap_core.errors import InputError
from binomap_core.geometry.cloud import measure_geometry
from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.skill.adapt import ADAPT_KEY, adapt_category
from binomap_core.stages.turning import BodyMap, map_in_turning_frame, turn_angles
from tests.test_adapt import box_cloud

LYING_BOX_M = (0.20, 0.14, 0.04)
"""Length (x), width (y, the measuring direction) and thickness (z) of the base box [m]."""
OUTWARD = np.array([0.0, 1.0, 0.0])
PIVOT = np.array([0.0, 0.07, 0.0])
"""The box's bottom edge on the support's (left, +y) side."""
TURN = np.radians(np.linspace(0.0, -85.0, 40))
PRIMARY_BODY = (-0.148, 0.030)
SUPPORT_BODY = (0.005, 0.041)
"""Fixed points of the turning box (a along OUTWARD, b up, from the pivot edge) the hands ride [m]."""


def riding(body: tuple[float, float], pivot: np.ndarray = PIVOT, angles: np.ndarray = TURN) -> np.ndarray:
    """World positions (T,3) of a point fixed at ``body`` on a box turned by ``angles`` about the edge
    through ``pivot``."""
    a, b = body
    c, s = np.cos(angles), np.sin(angles)
    out = np.tile(pivot, (len(angles), 1))
    out[:, 1] += c * a - s * b
    out[:, 2] += s * a + c * b
    return out


def wider_thicker_box() -> np.ndarray:
    """A box 2 cm wider and 1 cm thicker than the base (N,3) [m]."""
    return box_cloud((LYING_BOX_M[0], 0.16, 0.05), step=0.002)


def _traj(positions: np.ndarray) -> PoseTrajectory:
    n = len(positions)
    return PoseTrajectory(
        times=np.linspace(0.0, 2.0, n), positions=positions, quaternions=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    )


def lying_box_primitive() -> BimanualPrimitive:
    cloud = box_cloud(LYING_BOX_M, step=0.002)
    geo = measure_geometry(cloud, OUTWARD, 0.6 * LYING_BOX_M[2], category="box")
    return BimanualPrimitive(
        skill="pivoting",
        category="primary_support",
        primary_arm="right",
        left=_traj(riding(SUPPORT_BODY)),
        right=_traj(riding(PRIMARY_BODY)),
        base_object=geo,
        base_cloud=cloud,
        hyperparameters={"size_rule": "pivot_frame"},
    )


def test_a_hand_riding_the_box_measures_its_turn() -> None:
    angles = turn_angles(riding(PRIMARY_BODY), PIVOT, OUTWARD)
    np.testing.assert_allclose(angles, TURN, atol=1e-12)


def test_the_identity_body_map_leaves_a_path_unchanged() -> None:
    path = riding(SUPPORT_BODY) + np.array([0.03, 0.0, 0.0])
    same = map_in_turning_frame(path, PIVOT, PIVOT, OUTWARD, TURN, BodyMap())
    np.testing.assert_allclose(same, path, atol=1e-12)


def test_a_body_shift_is_vertical_once_the_box_stands() -> None:
    path = riding(PRIMARY_BODY)
    moved = map_in_turning_frame(path, PIVOT, PIVOT, OUTWARD, TURN, BodyMap(shift_a_m=-0.02))
    # Lying (0 deg) the shift is horizontal, away from the pivot; at -85 deg nearly all of it is up.
    np.testing.assert_allclose(moved[0] - path[0], [0.0, -0.02, 0.0], atol=1e-12)
    up = moved[-1] - path[-1]
    assert up[2] == pytest.approx(0.02 * np.sin(np.radians(85.0)), abs=1e-12)


def test_pivot_frame_rides_the_same_points_of_a_wider_thicker_box() -> None:
    base = lying_box_primitive()
    out = adapt_category(base, wider_thicker_box())
    rec = out.provenance.stage_settings[ADAPT_KEY]
    delta, ratio = float(rec["applied_delta_m"]), float(rec["height_ratio"])
    assert rec["size_rule"] == rec["height_rule"] == "pivot_frame"
    assert delta == pytest.approx(0.02, abs=1e-3)
    assert ratio == pytest.approx(1.25, abs=1e-3)
    new_pivot = PIVOT + 0.5 * delta * OUTWARD
    # The primary keeps its offset from the near face (which is delta further out) and its height
    # fraction; the support keeps its offset from the far top corner.
    primary = riding((PRIMARY_BODY[0] - delta, ratio * PRIMARY_BODY[1]), new_pivot)
    support = riding((SUPPORT_BODY[0], SUPPORT_BODY[1] + (ratio - 1.0) * LYING_BOX_M[2]), new_pivot)
    np.testing.assert_allclose(out.right.positions, primary, atol=1e-9)
    np.testing.assert_allclose(out.left.positions, support, atol=1e-9)
    np.testing.assert_allclose(out.right.quaternions, base.right.quaternions, atol=0)


def test_pivot_frame_needs_a_primary_arm() -> None:
    base = lying_box_primitive().model_copy(update={"primary_arm": None})
    with pytest.raises(InputError, match="primary_arm"):
        adapt_category(base, wider_thicker_box())


def _with_low_end(body: np.ndarray, end_m: float) -> np.ndarray:
    """``body`` with a low block (2 cm high) sticking out ``end_m`` [m] past its -y face, moved so that
    its bounding-box centre is the body's (as the instance level leaves it) (N,3) [m]."""
    xs, ys, zs = np.meshgrid(
        np.arange(-0.02, 0.0201, 0.002),
        np.arange(-0.07 - end_m, -0.0699, 0.002),
        np.arange(0.0, 0.0201, 0.002),
    )
    cloud = np.vstack([body, np.stack([xs.ravel(), ys.ravel(), zs.ravel()], axis=1)])
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    return cloud - [0.0, 0.5 * (lo[1] + hi[1]), 0.0]


def test_pivot_frame_follows_the_whole_length_that_the_slice_misses() -> None:
    # A bottle's cap end lies below the slice at the contact height: Eq. 5's delta is 0, but the
    # near end the primary rides is 1 cm further out.
    body = box_cloud(LYING_BOX_M, step=0.002)
    base_cloud = _with_low_end(body, 0.02)
    base = lying_box_primitive().model_copy(update={"base_cloud": base_cloud})
    out = adapt_category(base, _with_low_end(body, 0.03))
    rec = out.provenance.stage_settings[ADAPT_KEY]
    assert float(rec["delta_size_m"]) == pytest.approx(0.0, abs=1e-9)
    assert float(rec["applied_delta_m"]) == pytest.approx(0.01, abs=1e-9)
    moved = out.right.positions[0] - base.right.positions[0]
    np.testing.assert_allclose(moved, [0.0, -0.005, 0.0], atol=1e-9)
    np.testing.assert_allclose(out.left.positions[0] - base.left.positions[0], [0.0, 0.005, 0.0], atol=1e-9)
