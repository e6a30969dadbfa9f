"""The one placement-region type: sampling (bit for bit the old +-half-range sampling of the task
pairs), containment, intersection and the scene file's region."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.runtime.execution.trials import trial_seeds
from binomap_core.scenes import load_scene
from binomap_core.scenes.region import PlacementRegion, TrialPlacement
from binomap_core.tasks.model import NARROW, NARROW_YAWED
from tests.conftest import REPO


def _bits(p: TrialPlacement) -> tuple[bytes, ...]:
    return tuple(struct.pack("<d", v) for v in (p.x, p.y, p.yaw))


def _old_sample(half_x_m: float, half_y_m: float, half_yaw_rad: float, seed: int) -> TrialPlacement:
    """How trials sampled a task pair's +-half ranges before the region type."""
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, 3)
    return TrialPlacement(float(u[0] * half_x_m), float(u[1] * half_y_m), float(u[2] * half_yaw_rad))


def test_the_pairs_narrow_regions_sample_bit_for_bit_as_the_old_half_ranges() -> None:
    halves = {id(NARROW): (0.03, 0.03, 0.0), id(NARROW_YAWED): (0.03, 0.03, math.radians(15.0))}
    pairs = [e.obj for e in plugins.registry("task_pair")]
    assert {id(p.placements) for p in pairs} == set(halves)
    for pair in pairs:
        for seed in trial_seeds(0, 30) + trial_seeds(3, 5):
            new = pair.placements.sample(seed)
            assert _bits(new) == _bits(_old_sample(*halves[id(pair.placements)], seed)), pair.name


def test_sample_is_seeded_uniform_and_inside() -> None:
    region = PlacementRegion(
        x_min_m=0.4, x_max_m=0.7, y_min_m=-0.2, y_max_m=-0.1, yaw_min_rad=0.1, yaw_max_rad=0.5
    )
    draws = [region.sample(s) for s in range(400)]
    assert all(region.contains(p) for p in draws)
    assert region.sample(5) == region.sample(5) and region.sample(5) != region.sample(6)
    xs = np.array([p.x for p in draws])
    assert xs.min() < 0.42 and xs.max() > 0.68 and abs(xs.mean() - 0.55) < 0.02
    fixed = PlacementRegion(
        x_min_m=0.1, x_max_m=0.1, y_min_m=0.0, y_max_m=0.0, yaw_min_rad=0.0, yaw_max_rad=0.0
    )
    assert fixed.sample(1) == TrialPlacement(0.1, 0.0, 0.0)


def test_contains_intersection_and_shift() -> None:
    a = PlacementRegion.centred(0.08, 0.08, math.radians(30.0))
    b = PlacementRegion(x_min_m=0.05, x_max_m=0.2, y_min_m=-0.01, y_max_m=0.01, clearance_m=0.05)
    both = a.intersection(b)
    assert both == PlacementRegion(
        x_min_m=0.05,
        x_max_m=0.08,
        y_min_m=-0.01,
        y_max_m=0.01,
        yaw_min_rad=-math.radians(30.0),
        yaw_max_rad=math.radians(30.0),
        clearance_m=0.05,
    )
    assert a.contains(TrialPlacement(0.08, -0.08, 0.0)) and not a.contains(TrialPlacement(0.0, 0.0, 0.6))
    assert a.intersection(b.shifted(0.5, 0.0)) is None
    moved = a.shifted(0.55, -0.1)
    assert np.allclose(moved.centre_xy, [0.55, -0.1]) and moved.yaw_max_rad == a.yaw_max_rad
    with pytest.raises(ConfigError, match="non-negative"):
        PlacementRegion.centred(-0.01, 0.03)
    with pytest.raises(ValueError, match="ordered"):
        PlacementRegion(x_min_m=0.1, x_max_m=0.0, y_min_m=0.0, y_max_m=0.0)


def test_the_example_scene_loads_its_region_unchanged() -> None:
    scene = load_scene(REPO / "examples" / "scenes" / "default.yaml")
    assert scene.placement_region == PlacementRegion(
        x_min_m=0.48, x_max_m=0.62, y_min_m=-0.08, y_max_m=0.08, yaw_min_rad=-0.5, yaw_max_rad=0.5
    )
    assert np.allclose(scene.task_frame()[:2, 3], [0.55, 0.0])
