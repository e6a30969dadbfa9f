"""Hostile input for the spine's loaders (primitive, joint trajectory): only BinomapError."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings

from binomap_core.files import validate_path
from binomap_core.io import load_model, save_model
from binomap_core.models import ArmJoints, BimanualPrimitive, JointTrajectory

from .conftest import make_trajectory
from .hostile import check_loader, hostile_text

EXAMPLES = settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _primitive_document(tmp: Path) -> dict:
    from binomap_core.models import ObjectGeometry

    geometry = ObjectGeometry(centroid=[0, 0, 0.04], extents=[0.1, 0.1, 0.07], characteristic_dimension_m=0.1,
                              direction=[0, 1, 0], slice_height_m=0.03)  # fmt: skip
    prim = BimanualPrimitive(skill="wrapping", category="cooperative", left=make_trajectory(6, 0.1),
                             right=make_trajectory(6, -0.1), base_object=geometry)  # fmt: skip
    save_model(prim, tmp / "seed.json", force=True)
    return json.loads((tmp / "seed.json").read_text())


def _joint_document() -> dict:
    arm = ArmJoints(joint_names=["j1", "j2"], positions=np.zeros((4, 2)), velocities=np.zeros((4, 2)),
                    accelerations=np.zeros((4, 2)))  # fmt: skip
    return json.loads(JointTrajectory(times=[0, 0.1, 0.2, 0.3], arms={"left": arm}).model_dump_json())


PRIMITIVE_DOC = _primitive_document(Path(__import__("tempfile").mkdtemp()))
JOINT_DOC = _joint_document()


@EXAMPLES
@given(data=hostile_text(PRIMITIVE_DOC))
def test_primitive_loader_only_raises_binomap_errors(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "p.json"
    path.write_bytes(data)
    check_loader(lambda p: load_model(BimanualPrimitive, p), path)
    check_loader(validate_path, path)


@EXAMPLES
@given(data=hostile_text(JOINT_DOC))
def test_joint_trajectory_loader_only_raises_binomap_errors(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "j.json"
    path.write_bytes(data)
    check_loader(lambda p: load_model(JointTrajectory, p), path)


def test_directory_where_a_file_is_expected(tmp_path: Path) -> None:
    check_loader(lambda p: load_model(BimanualPrimitive, p), tmp_path)
