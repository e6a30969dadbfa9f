"""Size ranges and held-out sizes: every named instance inside its category's ranges; drawn sizes
inside them, valid, away from every instance, deterministic, and spawnable in PyBullet."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
import pybullet as p
import pytest

from binomap_core import plugins
from binomap_core.errors import ConfigError
from binomap_core.objects import (
    HELD_OUT_MIN_DISTANCE,
    ObjectCategory,
    SizeRange,
    get_category,
    held_out_size,
    held_out_sizes,
    link_pose,
    nearest_instance,
)
from binomap_core.objects.pieces import Piece
from binomap_core.perception.measure import TableWorld
from binomap_core.runtime.cli.main import main

CATEGORIES = plugins.registry("object_category").names()


@pytest.mark.parametrize("name", CATEGORIES)
def test_every_parameter_has_a_range_holding_every_instance(name: str) -> None:
    cat = get_category(name)
    assert set(cat.size_ranges) == set(cat.parameters)
    for instance, size in cat.instances.items():
        for key, value in size.items():
            r = cat.size_ranges[key]
            assert r.lo <= value <= r.hi, (instance, key)


def test_a_category_without_ranges_or_with_an_instance_outside_fails_when_defined() -> None:
    with pytest.raises(ConfigError, match="missing radius"):

        class NoRanges(ObjectCategory):
            name = "no_ranges"
            parameters = ("radius",)
            instances: ClassVar[Mapping[str, dict[str, float]]] = {"base": {"radius": 0.05}}

            def pieces(self, size: dict[str, float]) -> list[Piece]:
                return []

            def characteristic_dimension(self, size: dict[str, float]) -> float:
                return 0.0

    with pytest.raises(ConfigError, match=r"instance 'big' has radius = 0\.2 m, outside"):

        class Outside(ObjectCategory):
            name = "outside"
            parameters = ("radius",)
            instances: ClassVar[Mapping[str, dict[str, float]]] = {
                "base": {"radius": 0.05},
                "big": {"radius": 0.2},
            }
            size_ranges: ClassVar[Mapping[str, SizeRange]] = {"radius": SizeRange(0.01, 0.1)}

            def pieces(self, size: dict[str, float]) -> list[Piece]:
                return []

            def characteristic_dimension(self, size: dict[str, float]) -> float:
                return 0.0

    with pytest.raises(ConfigError, match="0 < lo < hi"):
        SizeRange(0.1, 0.05)


@pytest.mark.parametrize("name", CATEGORIES)
def test_held_out_sizes_are_in_range_valid_and_far_from_every_instance(name: str) -> None:
    cat = get_category(name)
    sizes = held_out_sizes(cat, 6, seed=3)
    assert [s.name for s in sizes] == [f"held-out-{k}" for k in range(6)]
    for resolved in sizes:
        assert cat.validate_size(resolved.size) == resolved.size
        assert all(cat.size_ranges[k].contains(v) for k, v in resolved.size.items())
        assert nearest_instance(cat, resolved.size).distance >= HELD_OUT_MIN_DISTANCE
    assert len({tuple(s.size.values()) for s in sizes}) == 6


def test_held_out_sizes_are_deterministic_and_each_independent_of_the_count() -> None:
    five = held_out_sizes("bowl", 5, seed=11)
    assert five == held_out_sizes("bowl", 5, seed=11)
    assert held_out_sizes("bowl", 2, seed=11) == five[:2]
    assert held_out_size("bowl", 4, seed=11) == five[4]
    assert held_out_sizes("bowl", 5, seed=12) != five
    # one seed draws independently for categories with the same ranges
    assert held_out_sizes("basket", 1, seed=0)[0].size != held_out_sizes("heavy_basket", 1, seed=0)[0].size


def test_the_distance_is_honoured_and_impossible_requests_are_refused() -> None:
    ball = get_category("ball")
    far = held_out_sizes(ball, 10, seed=0, min_distance=0.25)
    assert min(nearest_instance(ball, s.size).distance for s in far) >= 0.25
    # the ball's instances leave nothing 0.6 range widths away from all of them
    with pytest.raises(ConfigError, match="lower min_distance"):
        held_out_size(ball, 0, seed=0, min_distance=0.6)
    with pytest.raises(ConfigError, match="non-negative"):
        held_out_sizes(ball, -1, seed=0)
    with pytest.raises(ConfigError, match="min_distance"):
        held_out_sizes(ball, 1, seed=0, min_distance=float("nan"))


def test_one_held_out_size_of_every_category_spawns_and_rests_on_the_table() -> None:
    with TableWorld() as world:
        for k, name in enumerate(CATEGORIES):
            cat = get_category(name)
            size = held_out_size(cat, 0, seed=k).size
            xy = (float(world.table.centre_xy_m[0]), float(world.table.centre_xy_m[1]))
            spawned = world.spawn(cat, size, xy)
            world.settle(spawned)
            T = link_pose(world.client_id, spawned.body_id)
            lo, hi = cat.world_bounds(size, T)
            assert lo[2] == pytest.approx(world.table.top_height_m, abs=2e-3), name
            assert hi[2] - lo[2] == pytest.approx(cat.height(size), abs=2e-3), name
            assert np.hypot(*(T[:2, 3] - xy)) < 5e-3, name
            for body in (spawned.body_id, *spawned.companion_ids):
                p.removeBody(body, physicsClientId=world.client_id)


def test_cli_lists_ranges_and_draws_held_out_sizes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["objects", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["categories"]}
    assert rows["ball"]["size_ranges"] == {"radius": {"lo_m": 0.055, "hi_m": 0.125}}
    assert main(["objects", "held-out", "cup", "--n", "3", "--seed", "0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [s["size"] for s in data["sizes"]] == [s.size for s in held_out_sizes("cup", 3, 0)]
    assert all(s["distance"] >= HELD_OUT_MIN_DISTANCE for s in data["sizes"])
    assert main(["objects", "held-out", "cup", "--n", "1"]) == 0
    assert "held-out-0: radius" in capsys.readouterr().out
    assert main(["objects", "held-out", "cup", "--min-distance", "-1"]) == 2
    assert "min_distance" in capsys.readouterr().err
