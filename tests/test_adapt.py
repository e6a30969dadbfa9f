"""Stage 3 (adaptation) on synthetic primitives and clouds: placement (dx, dy, yaw by ICP), Eq. 5's
δ_size, the size rules, the height rule, the records in provenance, and the errors."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from binomap_core.errors import ConfigError, InputError, PerceptionError, UnknownPluginError
from binomap_core.geometry.cloud import measure_geometry
from binomap_core.models import BimanualPrimitive, PoseTrajectory
from binomap_core.skill.adapt import ADAPT_KEY, adapt, adapt_category, adapt_instance
from binomap_core.stages.adapt.following import object_turns, scale_height, turned_height_ratios
from binomap_core.stages.adapt.measure import SizeMeasure
from binomap_core.stages.adapt.placement import PlanarMotion, least_equivalent_yaw, move_primitive
from binomap_core.stages.adapt.settings import AdaptSettings
from binomap_core.stages.adapt.size_rules import shift_approach

BOWL_RADIUS_M = 0.06
BOWL_SLICE_M = 0.6 * BOWL_RADIUS_M
BOX_SIZE_M = (0.04, 0.14, 0.20)


def bowl_cloud(radius: float = BOWL_RADIUS_M, centre_xy: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """An inverted hemispherical bowl's dome (N,3) on the table [m]: 1 deg by 0.5 mm samples."""
    phi = np.radians(np.arange(0.0, 360.0, 1.0))
    z = np.arange(0.0, radius, 0.0005)
    zz, pp = np.meshgrid(z, phi)
    rr = np.sqrt(radius**2 - zz**2)
    pts = np.stack([rr * np.cos(pp) + centre_xy[0], rr * np.sin(pp) + centre_xy[1], zz], axis=-1)
    return pts.reshape(-1, 3)


def box_cloud(size: tuple[float, float, float] = BOX_SIZE_M, step: float = 0.004) -> np.ndarray:
    """The surface of an upright box (thickness x, width y, height z), footprint centred [m]."""
    X, Y, Z = size
    xs, ys = (np.arange(-a / 2, a / 2 + 1e-9, step) for a in (X, Y))
    zs = np.arange(0.0, Z + 1e-9, step)
    faces = []
    for x in (-X / 2, X / 2):
        yy, zz = np.meshgrid(ys, zs)
        faces.append(np.stack([np.full(yy.size, x), yy.ravel(), zz.ravel()], axis=1))
    for y in (-Y / 2, Y / 2):
        xx, zz = np.meshgrid(xs, zs)
        faces.append(np.stack([xx.ravel(), np.full(xx.size, y), zz.ravel()], axis=1))
    xx, yy = np.meshgrid(xs, ys)
    faces.append(np.stack([xx.ravel(), yy.ravel(), np.full(xx.size, Z)], axis=1))
    return np.vstack(faces)


def _trajectory(positions: np.ndarray, twist_rad: float = 0.4) -> PoseTrajectory:
    n = len(positions)
    quats = Rotation.from_euler(
        "xz", np.stack([np.linspace(0.0, twist_rad, n), np.full(n, 0.3)], axis=1)
    ).as_quat()
    return PoseTrajectory(times=np.linspace(0.0, 2.0, n), positions=positions, quaternions=quats)


def synthetic_primitive(
    skill: str,
    cloud: np.ndarray,
    category: str,
    slice_height_m: float,
    kind: str = "primary_support",
    primary_arm: str | None = "right",
    n: int = 30,
) -> BimanualPrimitive:
    """A primitive whose arms start 1 cm off o_base's slice on +-y and move in the x = const planes."""
    geo = measure_geometry(cloud, np.array([0.0, 1.0, 0.0]), slice_height_m, category=category)
    c = geo.centroid
    half = 0.5 * geo.characteristic_dimension_m + 0.01
    t = np.linspace(0.0, 1.0, n)
    left = np.stack(
        [np.full(n, c[0]), c[1] + half + 0.005 * np.sin(3 * t), slice_height_m + 0.01 * t], axis=1
    )
    right = np.stack([np.full(n, c[0]), c[1] - half + 0.03 * t, slice_height_m + 0.05 * t], axis=1)
    return BimanualPrimitive(
        skill=skill,
        category=kind,
        primary_arm=primary_arm,
        left=_trajectory(left),
        right=_trajectory(right, -0.4),
        base_object=geo,
        base_cloud=cloud,
    )


def bowl_primitive(skill: str = "pivoting") -> BimanualPrimitive:
    kinds = {
        "pivoting": ("primary_support", "right"),
        "wrapping": ("cooperative", None),
        "poking": ("single_arm", "right"),
    }
    kind, arm = kinds[skill]
    return synthetic_primitive(skill, bowl_cloud(), "bowl", BOWL_SLICE_M, kind, arm)


def paper_pivot() -> BimanualPrimitive:
    """A pivoting bowl primitive that names the paper's Eq. 4 size rule, ``primary_scale``."""
    return bowl_primitive("pivoting").model_copy(update={"hyperparameters": {"size_rule": "primary_scale"}})


def assert_same_motion(a: BimanualPrimitive, b: BimanualPrimitive, tol: float) -> None:
    for arm in ("left", "right"):
        np.testing.assert_allclose(a.arm(arm).positions, b.arm(arm).positions, atol=tol, rtol=0)
        np.testing.assert_allclose(
            a.arm(arm).rotations().as_matrix(), b.arm(arm).rotations().as_matrix(), atol=tol, rtol=0
        )


def record(primitive: BimanualPrimitive) -> dict[str, float | int | str | bool]:
    return primitive.provenance.stage_settings[ADAPT_KEY]


# --------------------------------------------------------------------------------- placement
@settings(max_examples=60, deadline=None)
@given(
    dx=st.floats(-0.3, 0.3),
    dy=st.floats(-0.3, 0.3),
    yaw=st.floats(-math.pi, math.pi),
    cx=st.floats(-0.2, 0.2),
    cy=st.floats(-0.2, 0.2),
)
def test_placement_then_its_inverse_is_the_identity(
    dx: float, dy: float, yaw: float, cx: float, cy: float
) -> None:
    original = PRIMITIVE
    motion = PlanarMotion(dx, dy, yaw, (cx, cy))
    back = move_primitive(move_primitive(original, motion), motion.inverse())
    assert_same_motion(back, original, 1e-9)
    np.testing.assert_allclose(back.base_object.centroid, original.base_object.centroid, atol=1e-9, rtol=0)
    np.testing.assert_allclose(back.base_object.direction, original.base_object.direction, atol=1e-9, rtol=0)
    assert back.base_cloud is not None and original.base_cloud is not None
    np.testing.assert_allclose(back.base_cloud, original.base_cloud, atol=1e-9, rtol=0)


PRIMITIVE = synthetic_primitive("pivoting", box_cloud(), "box", 0.1)


def test_moved_and_rotated_box_gives_dx_dy_yaw() -> None:
    base = synthetic_primitive("pivoting", box_cloud(), "box", 0.1)
    truth = PlanarMotion(0.025, -0.015, math.radians(12.0), (0.0, 0.0))
    T = truth.matrix()
    o_new = box_cloud() @ T[:3, :3].T + T[:3, 3]
    out = adapt_instance(base, o_new)
    rec = record(out)
    assert rec["placement"] == "translate_yaw" and rec["placement_method"] == "icp"
    centroid = np.asarray(base.base_cloud).mean(axis=0)
    moved_centroid = T[:3, :3] @ centroid + T[:3, 3]
    assert float(rec["dx_m"]) == pytest.approx(moved_centroid[0] - centroid[0], abs=1e-3)
    assert float(rec["dy_m"]) == pytest.approx(moved_centroid[1] - centroid[1], abs=1e-3)
    assert float(rec["yaw_rad"]) == pytest.approx(math.radians(12.0), abs=math.radians(0.5))
    assert_same_motion(out, move_primitive(base, truth), 3e-3)


def test_body_of_revolution_gets_no_yaw() -> None:
    base = bowl_primitive()
    rotated = Rotation.from_euler("z", 0.5).apply(bowl_cloud()) + np.array([0.02, 0.01, 0.0])
    rec = record(adapt_instance(base, rotated))
    assert rec["placement"] == "translate" and rec["yaw_rad"] == 0.0
    assert float(rec["dx_m"]) == pytest.approx(0.02, abs=1e-3)
    assert float(rec["dy_m"]) == pytest.approx(0.01, abs=1e-3)


def test_yaw_needs_two_clouds() -> None:
    no_cloud = PRIMITIVE.model_copy(update={"base_cloud": None})
    with pytest.raises(InputError, match="needs two clouds"):
        adapt_instance(no_cloud, box_cloud())


def test_geometry_input_moves_by_the_centroids() -> None:
    base = bowl_primitive().model_copy(update={"base_cloud": None})
    moved = base.base_object.model_copy(
        update={"centroid": base.base_object.centroid + np.array([0.03, -0.02, 0.0])}
    )
    out = adapt(base, moved)
    rec = record(out)
    assert rec["placement_method"] == "centroid" and rec["level"] == "both"
    assert float(rec["dx_m"]) == pytest.approx(0.03) and float(rec["dy_m"]) == pytest.approx(-0.02)
    assert float(rec["delta_size_m"]) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(
        out.left.positions, base.left.positions + np.array([0.03, -0.02, 0.0]), atol=1e-12
    )


# -------------------------------------------------------------------------------------- size
def test_bowl_scaled_by_1_2_gives_delta_size_of_0_2_d() -> None:
    base = paper_pivot()
    d = base.base_object.characteristic_dimension_m
    out = adapt_category(base, 1.2 * bowl_cloud())
    rec = record(out)
    assert float(rec["delta_size_m"]) == pytest.approx(0.2 * d, abs=0.002)
    assert float(rec["height_ratio"]) == pytest.approx(1.2, abs=0.01)
    assert float(rec["new_slice_m"]) == pytest.approx(1.2 * BOWL_SLICE_M, abs=0.001)
    assert rec["size_rule"] == "primary_scale" and rec["size_clamped"] is False
    assert out.base_object.characteristic_dimension_m == pytest.approx(1.2 * d, abs=0.002)
    assert out.base_cloud is not None and len(out.base_cloud) == len(bowl_cloud())


def test_contact_height_follows_the_new_object() -> None:
    """The default rule moves each arm by (ratio - 1) times its first height: the contact lands at
    the same fraction of the new height, the motion above it keeps its shape."""
    base = bowl_primitive("wrapping")
    out = adapt_category(base, 0.8 * bowl_cloud())
    ratio = float(record(out)["height_ratio"])
    assert ratio == pytest.approx(0.8, abs=0.01) and record(out)["height_rule"] == "shift"
    for arm in ("left", "right"):
        z = base.arm(arm).positions[:, 2]
        moved = out.arm(arm).positions[:, 2]
        assert moved[0] == pytest.approx(ratio * z[0], abs=1e-12)
        np.testing.assert_allclose(np.diff(moved), np.diff(z), atol=1e-12)


def test_scale_rule_scales_every_height_above_its_floor() -> None:
    base = bowl_primitive("wrapping")
    scaled = AdaptSettings(height_rule="scale")
    out = adapt_category(base, 0.8 * bowl_cloud(), settings=scaled)
    ratio = float(record(out)["height_ratio"])
    for arm in ("left", "right"):
        z = base.arm(arm).positions[:, 2]
        assert z.min() * ratio > AdaptSettings().min_height_m  # the default floor leaves it alone
        np.testing.assert_allclose(out.arm(arm).positions[:, 2], ratio * z, atol=1e-12)
        high = replace(scaled, min_height_m=float(z.max()))
        low = adapt_category(base, 0.8 * bowl_cloud(), settings=high)
        # a floor above the whole motion: no waypoint is lowered
        np.testing.assert_allclose(low.arm(arm).positions[:, 2], z, atol=1e-12)
        mid = float(np.median(z))
        part = adapt_category(base, 0.8 * bowl_cloud(), settings=replace(scaled, min_height_m=mid))
        expected = np.maximum(ratio * z, np.minimum(z, mid))
        np.testing.assert_allclose(part.arm(arm).positions[:, 2], expected, atol=1e-12)


@pytest.mark.parametrize(
    ("key", "registered"),
    [
        ("size_rule", "approach_shift, pivot_frame, primary_scale, proportional, symmetric"),
        ("height_rule", "scale, shift, turned"),
        ("depth_rule", "offset, scale"),
    ],
)
def test_an_unknown_rule_name_is_a_config_error_listing_the_registered_ones(
    key: str, registered: str
) -> None:
    """Every rule is looked up before anything is measured, so a misspelt height rule is refused
    even for a size rule (pivoting's ``pivot_frame``) that follows the height itself."""
    base = bowl_primitive("pivoting").model_copy(update={"hyperparameters": {key: "stretch"}})
    kind = key.replace("_", " ")
    with pytest.raises(
        ConfigError, match=rf"field '{key}': unknown {kind} 'stretch' \(valid: {registered}\)"
    ):
        adapt_category(base, bowl_cloud())


def test_a_taller_object_raises_every_waypoint() -> None:
    base = bowl_primitive("wrapping")
    for rule in ("shift", "scale"):
        out = adapt_category(base, 1.2 * bowl_cloud(), settings=AdaptSettings(height_rule=rule))
        for arm in ("left", "right"):
            assert np.all(out.arm(arm).positions[:, 2] > base.arm(arm).positions[:, 2])


def test_an_arm_behind_a_longer_object_follows_its_far_wall() -> None:
    """Depth rule: a hand 2 cm behind the far wall of a 20 cm long box stays 2 cm behind the far wall
    of a 24 cm one (E_new / E_base across the measuring direction); a hand beside it keeps its place."""
    cloud = box_cloud((0.20, 0.14, 0.10), step=0.002)
    beside = synthetic_primitive("wrapping", cloud, "box", 0.05, "cooperative", None)
    longer = box_cloud((0.24, 0.14, 0.10), step=0.002)
    kept = adapt_category(beside, longer)
    assert float(record(kept)["depth_ratio"]) == pytest.approx(1.2, abs=0.03)
    for arm in ("left", "right"):
        np.testing.assert_allclose(kept.arm(arm).positions[:, 0], beside.arm(arm).positions[:, 0], atol=1e-6)
    # both hands 2 cm behind the wall at x = -0.10, as in a push
    behind = beside.model_copy(
        update={
            a: beside.arm(a).with_positions(beside.arm(a).positions - [0.12, 0.0, 0.0])
            for a in ("left", "right")
        }
    )
    out = adapt_category(behind, longer)
    for arm in ("left", "right"):
        moved = out.arm(arm).positions[:, 0] - behind.arm(arm).positions[:, 0]
        np.testing.assert_allclose(moved, -0.12 * 0.2, atol=0.004)


def test_scale_depth_rule_scales_every_offset_across_the_direction() -> None:
    cloud = box_cloud((0.20, 0.14, 0.10), step=0.002)
    base = synthetic_primitive("wrapping", cloud, "box", 0.05, "cooperative", None)
    sweep = np.outer(np.linspace(-0.12, 0.05, len(base.left.times)), [1.0, 0.0, 0.0])
    base = base.model_copy(
        update={a: base.arm(a).with_positions(base.arm(a).positions + sweep) for a in ("left", "right")}
    )
    out = adapt_category(
        base, box_cloud((0.24, 0.14, 0.10), step=0.002), settings=AdaptSettings(depth_rule="scale")
    )
    ratio = float(record(out)["depth_ratio"])
    assert ratio == pytest.approx(1.2, abs=0.03) and record(out)["depth_rule"] == "scale"
    c = float(base.base_object.centroid[0])
    for arm in ("left", "right"):
        x = base.arm(arm).positions[:, 0]
        np.testing.assert_allclose(out.arm(arm).positions[:, 0] - c, ratio * (x - c), atol=1e-9)


def test_symmetric_rule_keeps_the_midpoint_and_widens_every_gap_by_delta() -> None:
    base = bowl_primitive("wrapping")
    out = adapt_category(base, 1.25 * bowl_cloud())
    delta = float(record(out)["applied_delta_m"])
    assert delta > 0.02
    mid = 0.5 * (base.left.positions + base.right.positions)
    mid_new = 0.5 * (out.left.positions + out.right.positions)
    np.testing.assert_allclose(mid_new[:, :2], mid[:, :2], atol=1e-12)
    gaps = (base.left.positions - base.right.positions)[:, 1]
    new_gaps = (out.left.positions - out.right.positions)[:, 1]
    np.testing.assert_allclose(new_gaps, gaps + delta, atol=1e-12)


def test_symmetric_squeeze_closes_the_hands_past_delta_and_no_further_than_the_bound() -> None:
    base = bowl_primitive("wrapping")
    plain = record(adapt_category(base, 1.25 * bowl_cloud()))
    out = adapt_category(base, 1.25 * bowl_cloud(), settings=AdaptSettings(squeeze_m=0.004))
    rec = record(out)
    assert float(rec["applied_delta_m"]) == pytest.approx(float(plain["applied_delta_m"]) - 0.004, abs=1e-12)
    assert rec["size_clamped"] is False
    gaps = (base.left.positions - base.right.positions)[:, 1]
    new_gaps = (out.left.positions - out.right.positions)[:, 1]
    np.testing.assert_allclose(new_gaps, gaps + float(rec["applied_delta_m"]), atol=1e-12)
    # The bound still holds: a squeeze never closes a gap below min_gap_m.
    tight = AdaptSettings(min_gap_m=float(gaps.min()), squeeze_m=0.05)
    held = record(adapt_category(base, bowl_cloud(), settings=tight))
    assert held["size_clamped"] is True and float(held["applied_delta_m"]) >= -1e-9
    with pytest.raises(ValueError, match="squeeze_m"):
        AdaptSettings(squeeze_m=-0.001)


def test_proportional_rule_scales_the_first_gap_by_the_dimension_ratio() -> None:
    base = bowl_primitive("wrapping").model_copy(update={"hyperparameters": {"size_rule": "proportional"}})
    out = adapt_category(base, 0.8 * bowl_cloud())
    rec = record(out)
    ratio = float(rec["new_dimension_m"]) / float(rec["base_dimension_m"])
    assert rec["size_rule"] == "proportional" and ratio == pytest.approx(0.8, abs=0.02)
    gaps = (base.left.positions - base.right.positions)[:, 1]
    new_gaps = (out.left.positions - out.right.positions)[:, 1]
    assert new_gaps[0] == pytest.approx(ratio * gaps[0], abs=1e-9)
    # the midpoint stays, and every waypoint moves with the first (the motion keeps its shape)
    np.testing.assert_allclose(new_gaps - gaps, new_gaps[0] - gaps[0], atol=1e-12)
    mid = 0.5 * (out.left.positions + out.right.positions)[:, :2]
    np.testing.assert_allclose(mid, 0.5 * (base.left.positions + base.right.positions)[:, :2], atol=1e-12)


def test_primary_scale_keeps_the_support_arm_and_scales_the_primary() -> None:
    base = paper_pivot()
    out = adapt_category(
        base, 1.2 * bowl_cloud(), settings=AdaptSettings(max_height_ratio_change=0.01, height_rule="scale")
    )
    rec = record(out)
    s, delta = float(rec["scale"]), float(rec["applied_delta_m"])
    ratio = float(rec["height_ratio"])
    support_new, support = out.left.positions, base.left.positions
    # The support arm's motion keeps its shape: a constant shift of delta/2 away from the centre.
    offset = support_new - support * [1.0, 1.0, ratio]
    np.testing.assert_allclose(offset, np.tile([0.0, 0.5 * delta, 0.0], (len(offset), 1)), atol=1e-12)
    np.testing.assert_allclose(out.left.quaternions, base.left.quaternions, atol=0)
    # The primary arm is Eq. 4 about the support arm (in the plane; heights scale by the ratio).
    rel = (base.right.positions - base.left.positions) * s
    expected = (base.left.positions + np.array([0.0, 0.5 * delta, 0.0]) + rel)[:, :2]
    np.testing.assert_allclose(out.right.positions[:, :2], expected, atol=1e-12)
    span = float(np.linalg.norm(base.right.positions[0] - base.left.positions[0]))
    assert s == pytest.approx((span + float(rec["delta_size_m"])) / span)


def test_poking_shifts_the_arm_along_its_approach_and_scales_its_arc() -> None:
    base = bowl_primitive("poking")
    out = adapt_category(
        base, 1.2 * bowl_cloud(), settings=AdaptSettings(max_height_ratio_change=0.01, height_rule="scale")
    )
    rec = record(out)
    delta, ratio = float(rec["applied_delta_m"]), float(rec["height_ratio"])
    assert rec["size_rule"] == "approach_shift" and delta == pytest.approx(
        0.2 * base.base_object.characteristic_dimension_m, abs=0.002
    )
    approach = np.array([0.0, 1.0, 0.0])  # the right arm starts on -y of the bowl
    P = base.right.positions
    arc = 1.0 + delta / base.base_object.characteristic_dimension_m
    assert float(rec["scale"]) == pytest.approx(arc, abs=1e-12)
    expected = P[0] - 0.5 * delta * approach + arc * (P - P[0])
    np.testing.assert_allclose(out.right.positions, expected * [1, 1, ratio], atol=1e-12)
    flat = adapt_category(
        base,
        1.2 * bowl_cloud(),
        settings=AdaptSettings(max_height_ratio_change=0.01, height_rule="scale", arc_scale=False),
    )
    translated = P - 0.5 * delta * approach
    np.testing.assert_allclose(flat.right.positions, translated * [1, 1, ratio], atol=1e-12)
    assert out.left == base.left  # the idle arm stays parked


def _tipping_poke(length: float = 0.1, height: float = 0.08, turn_deg: float = 80.0) -> BimanualPrimitive:
    """A poke whose right hand rides the top of a lying box's near end (y = -length/2) round its far
    bottom edge (y = +length/2, on the table) by ``turn_deg``; the box lies along +y, the approach."""
    cloud = box_cloud((0.06, length, height))
    base = synthetic_primitive("poking", cloud, "box", 0.5 * height, "single_arm", "right")
    edge = np.array([0.0, 0.5 * length, 0.0])
    theta = np.radians(np.linspace(0.0, turn_deg, len(base.times)))
    lever = np.array([-length, height])  # the hand from the edge: back along y, up
    c, s = np.cos(theta), np.sin(theta)
    a, b = c * lever[0] + s * lever[1], -s * lever[0] + c * lever[1]  # turning up and over to +y
    right = np.stack([np.zeros_like(a), edge[1] + a, edge[2] + b], axis=1)
    return base.model_copy(update={"right": base.right.with_positions(right)})


def test_tip_carry_carries_the_hand_on_with_the_tipping_object() -> None:
    base = _tipping_poke()
    approach = np.array([0.0, 1.0, 0.0])
    on = AdaptSettings(tip_carry=True, arc_scale=False)
    off = replace(on, tip_carry=False)
    delta, height_change = 0.02, 0.01  # 2 cm longer, lying 1 cm higher
    size = SizeMeasure(0.1, 0.1 + delta, 0.04, 0.045, 0.08, 0.08 + height_change)
    carried = shift_approach(base, delta, approach, on, size).primitive.right.positions
    translated = shift_approach(base, delta, approach, off, size).primitive.right.positions
    np.testing.assert_allclose(translated, base.right.positions - 0.5 * delta * approach, atol=1e-12)
    moved = (carried - translated) @ approach
    theta = np.radians(np.linspace(0.0, 80.0, len(base.times)))
    expected = delta * (1.0 - np.cos(theta)) + 0.5 * height_change * np.sin(theta)
    np.testing.assert_allclose(moved, expected, atol=1e-9)
    np.testing.assert_allclose(carried[:, [0, 2]], translated[:, [0, 2]], atol=1e-12)
    # The contact itself is where approach_shift puts it; the end is carried past the far edge's
    # move (delta / 2) by the change of the stood object's half width.
    assert moved[0] == pytest.approx(0.0, abs=1e-12) and moved[-1] > 0.5 * delta
    # Without both objects' measures there is nothing to carry by.
    np.testing.assert_allclose(
        shift_approach(base, delta, approach, on).primitive.right.positions, translated, atol=0
    )


def test_tip_carry_never_draws_the_hand_back() -> None:
    base = _tipping_poke()
    approach = np.array([0.0, 1.0, 0.0])
    on = AdaptSettings(tip_carry=True, arc_scale=False)
    size = SizeMeasure(0.1, 0.085, 0.04, 0.034, 0.08, 0.068)  # a smaller box
    carried = shift_approach(base, -0.015, approach, on, size).primitive.right.positions
    off = shift_approach(base, -0.015, approach, replace(on, tip_carry=False), size)
    np.testing.assert_allclose(carried, off.primitive.right.positions, atol=0)


def test_shrinking_never_closes_the_gap_below_the_bound() -> None:
    base = bowl_primitive("wrapping")
    bound = AdaptSettings(min_gap_m=0.07)
    out = adapt_category(base, 0.5 * bowl_cloud(), settings=bound)
    rec = record(out)
    assert rec["size_clamped"] is True and float(rec["applied_delta_m"]) > float(rec["delta_size_m"])
    gaps = (out.left.positions - out.right.positions)[:, 1]
    assert float(gaps.min()) == pytest.approx(0.07, abs=1e-9)


def test_moved_and_resized_object_combines_both_levels() -> None:
    base = bowl_primitive("wrapping")
    o_new = 1.1 * bowl_cloud() + [0.03, -0.02, 0.0]
    out = adapt(base, o_new)
    rec = record(out)
    assert rec["level"] == "both" and "dx_m" in rec and "delta_size_m" in rec
    assert float(rec["delta_size_m"]) == pytest.approx(
        0.1 * base.base_object.characteristic_dimension_m, abs=0.002
    )
    mid0 = 0.5 * (base.left.positions[0] + base.right.positions[0])
    mid1 = 0.5 * (out.left.positions[0] + out.right.positions[0])
    np.testing.assert_allclose(mid1[:2] - mid0[:2], [0.03, -0.02], atol=2e-3)
    assert out.base_object.centroid[:2] == pytest.approx([0.03, -0.02], abs=2e-3)


# ------------------------------------------------------------------------------------ errors
def test_empty_cloud_is_a_perception_error() -> None:
    with pytest.raises(PerceptionError, match="points"):
        adapt(bowl_primitive(), np.zeros((0, 3)))


def test_slice_missing_the_new_object_is_a_perception_error() -> None:
    flat = bowl_cloud()
    flat = flat[flat[:, 2] < 0.005]
    with pytest.raises(PerceptionError, match="slice"):
        adapt_category(bowl_primitive(), np.vstack([flat, [[0.0, 0.0, 0.2]]]))


def test_unknown_skill_lists_the_registered_ones() -> None:
    with pytest.raises(UnknownPluginError, match="pivoting, poking, pushing, wrapping"):
        adapt(bowl_primitive(), bowl_cloud(), skill="shoving")


def test_unknown_level() -> None:
    with pytest.raises(InputError, match="level"):
        adapt(bowl_primitive(), bowl_cloud(), level="galaxy")  # type: ignore[arg-type]


def test_moved_rotated_and_wider_box_combines_yaw_and_size() -> None:
    base = synthetic_primitive("wrapping", box_cloud(step=0.002), "box", 0.1, "cooperative", None)
    truth = PlanarMotion(0.02, 0.01, math.radians(10.0), (0.0, 0.0))
    T = truth.matrix()
    o_new = box_cloud((0.04, 0.16, 0.2), step=0.002) @ T[:3, :3].T + T[:3, 3]
    rec = record(adapt(base, o_new))
    assert rec["placement_method"] == "icp_footprint"
    assert float(rec["yaw_rad"]) == pytest.approx(math.radians(10.0), abs=math.radians(1.0))
    assert (float(rec["dx_m"]), float(rec["dy_m"])) == pytest.approx((0.02, 0.01), abs=2e-3)
    assert float(rec["delta_size_m"]) == pytest.approx(0.02, abs=3e-3)


def test_box_of_other_proportions_is_registered_at_its_own_size() -> None:
    """A box half as wide and 1.5 times as tall as o_base: o_base scaled by its height alone matches
    no surface; scaled by the footprint rectangles' sides too, ICP finds the yaw."""
    base = synthetic_primitive("wrapping", box_cloud(step=0.002), "box", 0.1, "cooperative", None)
    truth = PlanarMotion(-0.01, 0.02, math.radians(-15.0), (0.0, 0.0))
    T = truth.matrix()
    o_new = box_cloud((0.06, 0.08, 0.3), step=0.002) @ T[:3, :3].T + T[:3, 3]
    rec = record(adapt(base, o_new))
    assert float(rec["icp_fitness"]) > 0.5
    assert float(rec["yaw_rad"]) == pytest.approx(math.radians(-15.0), abs=math.radians(2.0))
    assert (float(rec["dx_m"]), float(rec["dy_m"])) == pytest.approx((-0.01, 0.02), abs=3e-3)


def test_least_equivalent_yaw_follows_the_symmetry_order() -> None:
    assert least_equivalent_yaw(3.1, 2) == pytest.approx(3.1 - math.pi)
    assert least_equivalent_yaw(-3.0, 2) == pytest.approx(math.pi - 3.0)
    assert least_equivalent_yaw(0.2, 2) == 0.2  # already the least: unchanged to the bit
    assert least_equivalent_yaw(3.1, 1) == pytest.approx(3.1)  # a handle or a cap sets one direction
    assert least_equivalent_yaw(-2.0, 4) == pytest.approx(math.pi / 2 - 2.0)
    with pytest.raises(ValueError, match="at least 1"):
        least_equivalent_yaw(0.1, 0)


def test_another_box_fitted_turned_by_pi_is_taken_at_its_least_turn(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fit of another size of box may prefer it turned by pi (the face-down basket's deep instance
    did, 3 of 10 trials): a box looks the same, so the motion turns by 10 deg, not by 190 deg with
    the arms swapping sides."""
    import binomap_core.stages.adapt.placement as stage3

    real = stage3.planar_displacement

    def turned_by_pi(source: np.ndarray, target: np.ndarray, **options: float) -> object:
        found = real(source, target, **options)
        return replace(found, yaw=found.yaw + math.pi)

    monkeypatch.setattr(stage3, "planar_displacement", turned_by_pi)
    base = synthetic_primitive("wrapping", box_cloud(step=0.002), "box", 0.1, "cooperative", None)
    T = PlanarMotion(0.02, 0.01, math.radians(10.0), (0.0, 0.0)).matrix()
    o_new = box_cloud((0.04, 0.16, 0.2), step=0.002) @ T[:3, :3].T + T[:3, 3]
    adapted = adapt(base, o_new)
    rec = record(adapted)
    assert float(rec["yaw_rad"]) == pytest.approx(math.radians(10.0), abs=math.radians(1.0))
    assert (float(rec["dx_m"]), float(rec["dy_m"])) == pytest.approx((0.02, 0.01), abs=2e-3)
    assert adapted.left.positions[0, 1] > adapted.right.positions[0, 1]  # the left arm stays on +y


def test_the_same_box_fitted_turned_by_pi_is_taken_at_its_least_turn(monkeypatch: pytest.MonkeyPatch) -> None:
    """ICP on the same instance's partial view may find a box turned by pi (Table D's heavy basket,
    3 of 10 trials, arms then out of reach): the box looks the same, so the motion turns by the
    least turn, and the box's middle (not the partial cloud's centroid) goes where the fit put it."""
    import binomap_core.stages.adapt.placement as stage3

    real = stage3.planar_displacement

    def turned_by_pi(source: np.ndarray, target: np.ndarray, **options: float) -> object:
        # The same fit composed with a half turn about the box's middle: as good a fit of a box.
        # About the centroid c, that turn moves c by twice its offset from the middle m: 2 (m - c).
        found = real(source, target, **options)
        offset = (source.min(axis=0) + source.max(axis=0)) - 2.0 * source.mean(axis=0)
        d = Rotation.from_euler("z", found.yaw).apply(offset)
        return replace(found, yaw=found.yaw + math.pi, dx=found.dx + d[0], dy=found.dy + d[1])

    monkeypatch.setattr(stage3, "planar_displacement", turned_by_pi)
    seen_from_plus_y = box_cloud(step=0.002)
    seen_from_plus_y = seen_from_plus_y[seen_from_plus_y[:, 1] > -BOX_SIZE_M[1] / 2 + 1e-6]
    base = synthetic_primitive("wrapping", seen_from_plus_y, "box", 0.1, "cooperative", None)
    truth = PlanarMotion(0.02, 0.01, math.radians(10.0), (0.0, 0.0))
    T = truth.matrix()
    adapted = adapt_instance(base, seen_from_plus_y @ T[:3, :3].T + T[:3, 3])
    assert float(record(adapted)["yaw_rad"]) == pytest.approx(math.radians(10.0), abs=math.radians(0.5))
    assert_same_motion(adapted, move_primitive(base, truth), 3e-3)
    assert adapted.left.positions[0, 1] > adapted.right.positions[0, 1]  # the left arm stays on +y


def test_a_single_arm_primitive_keeps_its_idle_arm_parked() -> None:
    """The object moved, turned and resized moves the poking arm, never the parked one."""
    base = synthetic_primitive("poking", box_cloud(step=0.002), "box", 0.1, "single_arm", "right")
    T = PlanarMotion(0.02, 0.01, math.radians(10.0), (0.0, 0.0)).matrix()
    o_new = box_cloud((0.04, 0.16, 0.22), step=0.002) @ T[:3, :3].T + T[:3, 3]
    for level in ("instance", "both"):
        adapted = adapt(base, o_new, level=level)
        assert adapted.left == base.left
        assert np.linalg.norm(adapted.right.positions[0] - base.right.positions[0]) > 0.01


def _turning_grips() -> BimanualPrimitive:
    """Both hands grip at +-0.1 m and turn 80 deg about y, open and turn back, grip and turn again."""
    turn = np.radians(80.0)
    pitch = np.concatenate([np.linspace(0, turn, 20), np.linspace(turn, 0, 20), np.linspace(0, turn, 20)])
    half = np.concatenate([np.full(20, 0.1), np.full(20, 0.15), np.full(20, 0.1)])
    times = np.linspace(0.0, 6.0, 60)
    arms = {}
    for name, side in (("left", 1.0), ("right", -1.0)):
        positions = np.stack([np.zeros(60), side * half, np.full(60, 0.1)], axis=1)
        quats = Rotation.from_rotvec(np.outer(pitch, [0.0, 1.0, 0.0])).as_quat()
        arms[name] = PoseTrajectory(times=times, positions=positions, quaternions=quats)
    geo = measure_geometry(box_cloud(), np.array([0.0, 1.0, 0.0]), 0.1, category="box")
    return BimanualPrimitive(skill="wrapping", category="cooperative", base_object=geo, **arms)


def test_an_object_turned_by_its_grips_settles_on_its_next_face() -> None:
    theta = np.degrees(object_turns(_turning_grips(), np.array([0.0, 1.0, 0.0])))
    assert theta[19] == pytest.approx(80.0, abs=1e-6)  # turned with the gripping hands
    assert theta[20:40] == pytest.approx(np.full(20, 90.0))  # let go: on its next face, hands turn back
    assert theta[-1] == pytest.approx(170.0, abs=1e-6)  # the second grip turns it on from there


def test_turned_heights_follow_the_vertical_extent_at_each_turn() -> None:
    """Face down the new object is twice as tall (the ratio clamped to 1.5); standing on its end, its
    height is its depth, the same as the base's."""
    base = _turning_grips()
    size = SizeMeasure(0.2, 0.2, 0.1, 0.1, 0.1, 0.2, base_depth_m=0.3, new_depth_m=0.3)
    ratios = turned_height_ratios(base, size, np.array([0.0, 1.0, 0.0]), AdaptSettings())
    out = scale_height(base, ratios)
    z0, z = base.left.positions[:, 2], out.left.positions[:, 2]
    assert z[0] == pytest.approx(1.5 * z0[0])
    assert z[20:40] == pytest.approx(z0[20:40])  # on its end: depth ratio 1
    assert np.all(np.diff(z[:20] / z0[:20]) <= 1e-12)  # the ratio falls as it turns up


def test_footprint_rectangle_of_a_yawed_box() -> None:
    from binomap_core.geometry.cloud import footprint

    R = Rotation.from_euler("z", 0.3).as_matrix()
    rect = footprint(box_cloud((0.06, 0.2, 0.05)) @ R.T)
    assert (rect.length, rect.width) == pytest.approx((0.2, 0.06), abs=1e-3)
    # the long side was along y: yaw 0.3 + pi/2, modulo pi
    assert math.cos(2 * (rect.yaw - 0.3 - math.pi / 2)) == pytest.approx(1.0, abs=1e-4)
