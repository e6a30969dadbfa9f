"""Object library: registry, materials, sizes, URDF cache, hollow shells, mass and states."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from binomap_core import plugins
from binomap_core.errors import InputError, UnknownPluginError
from binomap_core.models import Pose
from binomap_core.objects import Material, get_category, get_material, link_pose
from binomap_core.objects.materials import MATERIALS
from binomap_core.objects.pieces import Piece, mass_properties, radial_extent
from binomap_core.objects.urdf import cached_urdf, urdf_text
from binomap_core.scenes.predicates import orientation_class

PAPER_COUNTS = {"cup": 6, "mug": 6, "bowl": 7, "box": 7, "bottle": 7, "basket": 5, "ball": 2}


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
    p.createMultiBody(0, plane, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def test_categories_registered_with_paper_instance_counts():
    names = plugins.registry("object_category").names()
    assert set(PAPER_COUNTS) | {"heavy_basket", "pitcher"} == set(names)
    for name, others in PAPER_COUNTS.items():
        cat = get_category(name)
        assert "base" in cat.instances
        assert len(cat.instances) - 1 >= others, name
        for size in cat.instances.values():
            cat.validate_size(size)


def test_materials_are_validated_and_named():
    assert set(MATERIALS) == {
        "plastic",
        "ceramic",
        "polypropylene",
        "stoneware",
        "paperboard",
        "rubber",
        "basket_plastic",
        "bowl_polypropylene",
        "water",
    }
    with pytest.raises(ValueError, match="restitution"):
        Material("x", 1000.0, 0.5, 0.0, 0.0, 1.5)
    with pytest.raises(ValueError, match="stiffness and damping"):
        Material("x", 1000.0, 0.5, 0.0, 0.0, 0.5, contact_stiffness_n_m=1000.0)
    assert get_material("plastic").contact_stiffness_n_m is None
    with pytest.raises(UnknownPluginError, match="plastic"):
        get_material("steel")
    assert get_material("rubber").rolling_friction == pytest.approx(0.005)
    with pytest.raises(ValueError, match="stiffness and damping"):
        Material("x", 1000.0, 0.5, 0.0, 0.0, 0.1, contact_stiffness_n_m=3000.0)


def test_compliant_material_sets_the_contact_stiffness(client):
    box = get_category("box")
    body = box.spawn(client, box.base, Pose(position=np.zeros(3), quaternion=np.array([0.0, 0.0, 0.0, 1.0])))
    info = p.getDynamicsInfo(body, -1, physicsClientId=client)
    paper = get_material("paperboard")
    assert info[9] == pytest.approx(paper.contact_stiffness_n_m)
    assert info[8] == pytest.approx(paper.contact_damping_n_s_m)


def test_resolve_size_names_and_explicit_parameters():
    bowl = get_category("bowl")
    custom = bowl.resolve_size({"radius": 0.085, "height": 0.06})
    assert (
        custom.name == "custom"
        and custom.size["radius"] == 0.085
        and custom.size["wall"] == bowl.base["wall"]
    )
    with pytest.raises(InputError, match="no instance 'huge'"):
        bowl.resolve_size("huge")
    with pytest.raises(InputError, match="unknown depth"):
        bowl.resolve_size({"depth": 0.1})
    with pytest.raises(InputError, match="hemisphere"):
        bowl.resolve_size({"radius": 0.05, "height": 0.2})


def test_urdf_cache_is_content_addressed(tmp_path, monkeypatch):
    monkeypatch.setenv("BINOMAP_URDF_CACHE", str(tmp_path))
    cup = get_category("cup")
    pieces = cup.pieces(cup.base)
    text = urdf_text("cup", pieces, mass_properties(pieces, 950.0), (1, 1, 1, 1))
    a, b = cached_urdf(text), cached_urdf(text)
    assert a == b and a.parent == tmp_path and a.read_text() == text
    assert text.count("<collision>") == len(pieces) > 16


@pytest.mark.parametrize("name", ["cup", "mug", "bowl", "basket"])
def test_hollow_shell_catches_a_probe(client, name):
    cat = get_category(name)
    body = cat.spawn(client, cat.base, Pose(position=[0, 0, 0], quaternion=[0, 0, 0, 1]))
    height = cat.height(cat.base)
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=0.008, physicsClientId=client)
    probe = p.createMultiBody(0.01, col, basePosition=[0, 0, height + 0.05], physicsClientId=client)
    for _ in range(480):
        p.stepSimulation(physicsClientId=client)
    pos = np.array(p.getBasePositionAndOrientation(probe, physicsClientId=client)[0])
    assert pos[2] < 0.5 * height, f"the probe did not fall inside the {name} (z = {pos[2]:.3f} m)"
    assert np.hypot(pos[0], pos[1]) < 0.1
    assert body >= 0


def test_mug_handle_shifts_the_centre_of_mass_and_link_pose_undoes_it(client):
    mug = get_category("mug")
    body = mug.spawn(client, mug.base, Pose(position=[0.2, 0.1, 0], quaternion=[0, 0, 0, 1]))
    local_com = p.getDynamicsInfo(body, -1, physicsClientId=client)[3]
    assert local_com[0] > 0.003
    T = link_pose(client, body)
    assert np.allclose(T[:2, 3], [0.2, 0.1], atol=1e-6)
    assert np.allclose(T[:3, :3], np.eye(3), atol=1e-6)
    mass = p.getDynamicsInfo(body, -1, physicsClientId=client)[0]
    assert 0.2 < mass < 0.6


@pytest.mark.parametrize(
    ("name", "state", "expected"),
    [
        ("bowl", "inverted", "inverted"),
        ("bottle", "lying", "lying"),
        ("cup", "toppled", "lying"),
        ("box", "face_down", "lying"),
        ("basket", "upright", "upright"),
    ],
)
def test_spawned_states_rest_as_named(client, name, state, expected):
    cat = get_category(name)
    body = cat.spawn(client, cat.base, Pose(position=[0, 0, 0], quaternion=[0, 0, 0, 1]), state=state)
    for _ in range(240):
        p.stepSimulation(physicsClientId=client)
    T = link_pose(client, body)
    assert orientation_class(T, 10.0) == expected
    lo = cat.world_bounds(cat.base, T)[0]
    assert abs(lo[2]) < 2e-3, "the object should rest on the ground, not float or sink"


def test_heavy_basket_has_a_separate_load(client):
    cat = get_category("heavy_basket")
    spawned = cat.spawn_object(client, cat.base, Pose(position=[0, 0, 0], quaternion=[0, 0, 0, 1]))
    assert len(spawned.companion_ids) == 1
    load = spawned.companion_ids[0]
    assert p.getDynamicsInfo(load, -1, physicsClientId=client)[0] == pytest.approx(1.5, rel=1e-6)
    for _ in range(240):
        p.stepSimulation(physicsClientId=client)
    z = p.getBasePositionAndOrientation(load, physicsClientId=client)[0][2]
    assert 0.0 < z < cat.height(cat.base)


def test_footprint_radius_is_the_smallest_circle_holding_the_body():
    """A round body's footprint is its own radius, not its bounding box's corner; a box's is its
    half diagonal; the figure never falls short of a piece's farthest point."""
    bowl = get_category("bowl")
    size = bowl.resolve_size("base").size
    radius = bowl.footprint_radius(dict(size), "inverted")
    assert size["radius"] <= radius <= 1.01 * size["radius"]
    assert bowl.view_radius(dict(size)) == pytest.approx(np.sqrt(2.0) * radius, rel=0.01)
    box = get_category("box")
    dims = box.resolve_size("base").size
    corner = np.hypot(0.5 * dims["thickness"], 0.5 * dims["width"])
    assert box.footprint_radius(dict(dims)) == pytest.approx(corner, rel=1e-9)
    lying = tuple(float(q) for q in Rotation.from_euler("y", 90, degrees=True).as_quat())
    rod = Piece("cylinder", (0.02, 0.1), (0.05, 0.0, 0.0), lying)  # along x, from x = 0 to 0.1 m
    assert np.hypot(0.1, 0.02) <= radial_extent([rod]) <= 1.001 * np.hypot(0.1, 0.02)
    ball = Piece("sphere", (0.03,), (0.0, 0.04, 0.1))
    assert radial_extent([ball]) == pytest.approx(0.07)
