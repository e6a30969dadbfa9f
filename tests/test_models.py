"""Data models: validation, sign continuity, exact round trips, JSON Schema."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binomap_core import io as binomap_io
from binomap_core.errors import InputError, OutputExistsError
from binomap_core.io import load_model, parse_model, read_json, save_model
from binomap_core.models import ArmJoints, BimanualPrimitive, JointTrajectory, Pose, PoseTrajectory
from binomap_core.models.primitive import SkillCategory

from .conftest import make_trajectory


def test_pose_rejects_non_unit_quaternion() -> None:
    with pytest.raises(ValueError, match="quaternion norm"):
        Pose(position=[0, 0, 0], quaternion=[0, 0, 0, 2])


def test_pose_matrix_round_trip() -> None:
    pose = Pose(position=[0.1, -0.2, 0.3], quaternion=[0, 0, np.sin(0.3), np.cos(0.3)])
    again = Pose.from_matrix(pose.matrix())
    np.testing.assert_allclose(again.position, pose.position)
    np.testing.assert_allclose(abs(np.dot(again.quaternion, pose.quaternion)), 1.0)


def test_trajectory_makes_sign_flips_continuous() -> None:
    traj = make_trajectory(6)
    flipped = traj.quaternions.copy()
    flipped[3] *= -1
    fixed = PoseTrajectory(times=traj.times, positions=traj.positions, quaternions=flipped)
    assert np.all(np.sum(fixed.quaternions[1:] * fixed.quaternions[:-1], axis=1) >= 0)
    np.testing.assert_allclose(fixed.quaternions, traj.quaternions)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("times", [0.0, 0.5, 0.5], "strictly increasing"),
        ("positions", [[0, 0, 0], [0, float("nan"), 0], [0, 0, 0]], "not finite"),
        ("quaternions", [[0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 1]], "quaternion norm"),
    ],
)
def test_trajectory_rejects_bad_arrays(field: str, value: list, message: str) -> None:
    data = {"times": [0.0, 0.5, 1.0], "positions": np.zeros((3, 3)), "quaternions": [[0, 0, 0, 1]] * 3}
    data[field] = value
    with pytest.raises(ValueError, match=message):
        PoseTrajectory(**data)


def test_trajectory_rejects_length_mismatch() -> None:
    with pytest.raises(ValueError, match="same length"):
        PoseTrajectory(times=[0.0, 1.0], positions=np.zeros((3, 3)), quaternions=[[0, 0, 0, 1]] * 2)


def test_primitive_needs_one_timeline(primitive: BimanualPrimitive) -> None:
    shifted = PoseTrajectory(
        times=primitive.right.times + 1.0,
        positions=primitive.right.positions,
        quaternions=primitive.right.quaternions,
    )
    with pytest.raises(ValueError, match="one timeline"):
        primitive.model_copy(update={}).model_validate({**dict(primitive), "right": shifted})


def test_primary_support_needs_primary_arm(primitive: BimanualPrimitive) -> None:
    with pytest.raises(ValueError, match="primary_arm"):
        BimanualPrimitive.model_validate({**dict(primitive), "primary_arm": None})
    cooperative = BimanualPrimitive.model_validate(
        {**dict(primitive), "primary_arm": None, "category": SkillCategory.COOPERATIVE}
    )
    assert cooperative.primary_arm is None


def test_models_are_frozen(primitive: BimanualPrimitive) -> None:
    with pytest.raises(ValueError, match="frozen"):
        primitive.skill = "other"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        primitive.left.positions[0, 0] = 1.0


@pytest.mark.parametrize("sidecar", [False, True])
def test_primitive_round_trip_is_exact(primitive: BimanualPrimitive, tmp_path, sidecar: bool) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path, sidecar=sidecar)
    again = load_model(BimanualPrimitive, path)
    assert again == primitive
    assert again.left.positions.tobytes() == primitive.left.positions.tobytes()
    assert (tmp_path / "p.npz").exists() is sidecar
    text = json.loads(path.read_text())
    assert text["kind"] == "primitive" and text["schema_version"] == 1


def _unused(path: object) -> None:
    raise AssertionError(f"read_json({path}) was called")


def _bytes_of(value: object) -> object:
    """``value`` with every array replaced by its dtype, shape and bytes (a bit-exact comparison)."""
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, dict):
        return {k: _bytes_of(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_bytes_of(v) for v in value]
    return value


def test_loading_from_bytes_gives_the_slow_path_model(
    primitive: BimanualPrimitive, tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """load_model validates JSON from its bytes; the result matches json.loads then validation, bit
    for bit, on a primitive written by save_model and on one with awkward floats."""
    path = tmp_path / "p.json"
    save_model(primitive, path)
    data = json.loads(path.read_text())
    data["left"]["positions"][0] = [1e-300, 0.1 + 0.2, -2.5e-17]
    data["hyperparameters"] = {"ratio": 0.30000000000000004, "count": 3, "name": "x", "flag": True}
    path.write_text(json.dumps(data))
    slow = parse_model(BimanualPrimitive, read_json(path), path)
    with monkeypatch.context() as patch:  # the bytes path must not need the slow reader
        patch.setattr(binomap_io, "read_json", _unused)
        fast = load_model(BimanualPrimitive, path)
    assert _bytes_of(fast.model_dump()) == _bytes_of(slow.model_dump())
    assert type(fast.hyperparameters["count"]) is int and type(fast.hyperparameters["flag"]) is bool


def test_a_file_without_kind_is_still_refused(primitive: BimanualPrimitive, tmp_path) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path)
    data = json.loads(path.read_text())
    del data["kind"]
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="missing") as info:
        load_model(BimanualPrimitive, path)
    assert info.value.field == "kind"


def test_save_refuses_to_overwrite_without_force(primitive: BimanualPrimitive, tmp_path) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path)
    with pytest.raises(OutputExistsError):
        save_model(primitive, path)
    save_model(primitive, path, force=True)


def test_unknown_schema_version_is_rejected(primitive: BimanualPrimitive, tmp_path) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path)
    data = json.loads(path.read_text())
    data["schema_version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="schema_version 99") as info:
        load_model(BimanualPrimitive, path)
    assert info.value.field == "schema_version"


def test_missing_sidecar_array_is_named(primitive: BimanualPrimitive, tmp_path) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path, sidecar=True)
    (tmp_path / "p.npz").unlink()
    with pytest.raises(InputError, match="sidecar file not found"):
        load_model(BimanualPrimitive, path)


def test_joint_trajectory_shares_timestamps() -> None:
    arm = ArmJoints(joint_names=["a", "b"], positions=np.zeros((3, 2)), velocities=np.zeros((3, 2)),
                    accelerations=np.zeros((3, 2)))  # fmt: skip
    JointTrajectory(times=[0.0, 0.1, 0.2], arms={"left": arm, "right": arm})
    with pytest.raises(ValueError, match="same timestamps"):
        JointTrajectory(times=[0.0, 0.1], arms={"left": arm})


def test_json_schema_export() -> None:
    schema = BimanualPrimitive.model_json_schema()
    assert {"left", "right", "skill", "schema_version"} <= set(schema["properties"])
    json.dumps(schema)
