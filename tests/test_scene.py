"""Scenes: YAML loading with line numbers, the placement sampler, building and predicates."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

from binomap_core import files
from binomap_core.errors import BinomapError, InputError
from binomap_core.objects import link_pose
from binomap_core.scenes import load_scene
from binomap_core.scenes.predicates import body_orientation, plane_motion, settle
from binomap_core.scenes.state import WorldState, read_body
from binomap_core.scenes.world import build_scene, footprint_radius, sample_placements

DEFAULT = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "default.yaml"


def test_default_scene_validates_as_its_kind():
    assert files.validate_path(DEFAULT).kind == "scene"
    scene = load_scene(DEFAULT)
    assert [c.name for c in scene.resolved_cameras()] == ["front_left", "front_right"]
    assert scene.resolved_cameras()[0].intrinsics.width == 640


def test_bad_scene_names_file_field_and_line(tmp_path):
    text = DEFAULT.read_text().replace("state: inverted", "state: sideways")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    line = next(i for i, t in enumerate(text.splitlines(), 1) if "sideways" in t)
    with pytest.raises(InputError) as info:
        load_scene(bad)
    assert info.value.field == "objects.0.state" and info.value.line == line and str(bad) in str(info.value)


def test_placements_are_seeded_and_collision_free():
    scene = load_scene(DEFAULT)
    obj = scene.objects[0]
    objs = [
        obj.model_copy(update={"name": f"b{i}", "category": c}) for i, c in enumerate(["bowl", "cup", "ball"])
    ]
    region = scene.placement_region.model_copy(
        update={"x_min_m": 0.3, "x_max_m": 0.8, "y_min_m": -0.4, "y_max_m": 0.4}
    )
    a, b = sample_placements(objs, region, seed=7), sample_placements(objs, region, seed=7)
    assert a == b and a != sample_placements(objs, region, seed=8)
    for i in range(3):
        for j in range(i):
            gap = math.hypot(a[i].x - a[j].x, a[i].y - a[j].y)
            assert gap >= footprint_radius(objs[i]) + footprint_radius(objs[j]) + region.clearance_m
    tiny = region.model_copy(update={"x_max_m": 0.31, "y_max_m": -0.39})
    with pytest.raises(BinomapError, match="no collision-free placement"):
        sample_placements(objs, tiny, seed=0)


def test_built_scene_settles_into_its_initial_state():
    scene = load_scene(DEFAULT)
    cid = p.connect(p.DIRECT)
    try:
        bodies = build_scene(cid, scene)
        bowl = bodies.objects["bowl"].body_id
        before = link_pose(cid, bowl)
        result = settle(cid, [bowl], scene.physics.timestep_s)
        assert result.at_rest
        assert body_orientation(cid, bowl) == "inverted"
        assert read_body(cid, bowl, {bodies.table_id: "table"}).supported_by == {"table"}
        motion = plane_motion(before, link_pose(cid, bowl))
        assert motion.distance < 0.002 and abs(motion.yaw) < math.radians(1.0)
    finally:
        p.disconnect(cid)


def test_an_object_resting_on_another_rests_on_it_not_on_the_table():
    scene = load_scene(DEFAULT)
    box = scene.objects[0].model_copy(update={"name": "lower", "category": "box", "state": "face_down"})
    cid = p.connect(p.DIRECT)
    try:
        bodies = build_scene(cid, scene.model_copy(update={"objects": [box]}))
        lower = bodies.objects["lower"].body_id
        from binomap_core.models import Pose
        from binomap_core.objects import get_category

        cat = get_category("box")
        top = scene.table.top_height_m + cat.base["thickness"] + 0.001
        upper = cat.spawn(
            cid, cat.base, Pose(position=[0.55, 0.0, top], quaternion=[0, 0, 0, 1]), state="face_down"
        )
        settle(cid, [lower, upper], scene.physics.timestep_s)
        labels = {bodies.table_id: "table", lower: "lower", upper: "upper"}
        bodies_now = {n: read_body(cid, b, labels) for n, b in (("lower", lower), ("upper", upper))}
        state = WorldState(bodies_now, scene.table.top_height_m, {})
        assert state.status("upper").resting_on("lower") and not state.status("lower").resting_on("upper")
        assert state.status("lower").on_table and not state.status("upper").on_table
        assert np.isfinite(link_pose(cid, upper)).all()
    finally:
        p.disconnect(cid)
