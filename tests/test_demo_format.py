"""The demo folder format: loading, validation errors naming file and frame, the keypoints tracker."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from binomap_core import files, plugins
from binomap_core.demo.loader import frame_path, load_demo
from binomap_core.demo.trackers import KeypointsTracker, read_keypoints
from binomap_core.errors import InputError
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.demo_builder import SyntheticDemo, build_demo


@pytest.fixture(scope="session")
def small_demo(tmp_path_factory: pytest.TempPathFactory) -> SyntheticDemo:
    return build_demo(tmp_path_factory.mktemp("demo") / "ball", n_frames=40, seed=3)


def _copy(demo: SyntheticDemo, tmp_path: Path) -> Path:
    target = tmp_path / "copy"
    shutil.copytree(demo.folder, target)
    return target


def _edit_hands(folder: Path, edit) -> None:  # type: ignore[no-untyped-def]
    path = folder / "hands.json"
    data = json.loads(path.read_text())
    edit(data["frames"])
    path.write_text(json.dumps(data))


def test_loads_and_validates(small_demo: SyntheticDemo) -> None:
    demo = load_demo(small_demo.folder)
    assert demo.meta.n_frames == 40 and len(demo.hands.frames) == 40
    assert demo.depth_m(0).shape == (240, 320)
    assert demo.rgb(0).shape == (240, 320, 3)
    assert not (small_demo.folder / "frames" / "mask_0000.png").exists()
    result = files.validate_path(small_demo.folder)
    assert result.kind == "demo"
    assert main(["validate", str(small_demo.folder)]) == 0


def test_a_version_1_demo_is_refused_with_what_to_do(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    meta = json.loads((folder / "demo.json").read_text())
    meta.update(schema_version=1, has_masks=True, object_size={"radius": 0.06})
    (folder / "demo.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match="re-synthesise it with binomap demo synth") as err:
        load_demo(folder)
    assert err.value.path == str(folder / "demo.json")
    assert main(["validate", str(folder)]) == 2


def test_keypoints_tracker_is_registered() -> None:
    assert isinstance(plugins.get("hand_tracker", "keypoints"), KeypointsTracker)


def test_one_hand_missing_throughout(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    _edit_hands(folder, lambda frames: [f.pop() for f in frames])
    with pytest.raises(InputError, match="one hand is missing throughout") as err:
        load_demo(folder)
    assert err.value.path == str(folder / "hands.json")


def test_single_arm_demo_with_one_hand_is_accepted(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    _edit_hands(folder, lambda frames: [f.pop() for f in frames])
    meta = json.loads((folder / "demo.json").read_text())
    meta["active_hands"] = ["right"]
    (folder / "demo.json").write_text(json.dumps(meta))
    assert load_demo(folder).meta.active_hands == ["right"]


def test_all_frames_invalid(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    _edit_hands(folder, lambda frames: [h.update(confidence=0.0) for f in frames for h in f])
    with pytest.raises(InputError, match="all 40 frames are invalid"):
        load_demo(folder)


def test_nan_joint_names_file_and_frame(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)

    def poison(frames: list) -> None:  # type: ignore[type-arg]
        frames[7][0]["joints_3d"][8][1] = float("nan")

    _edit_hands(folder, poison)
    with pytest.raises(InputError, match="frame 7") as err:
        load_demo(folder)
    assert err.value.path == str(folder / "hands.json") and err.value.index == 7


def test_depth_size_mismatch_names_file_and_frame(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    cv2.imwrite(str(frame_path(folder, "depth", 3)), np.zeros((120, 160), dtype=np.uint16))
    with pytest.raises(InputError, match="frame 3: depth is 160x120") as err:
        load_demo(folder)
    assert err.value.path == str(frame_path(folder, "depth", 3))


def test_t_s_not_before_t_e(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    meta = json.loads((folder / "demo.json").read_text())
    meta["t_s"], meta["t_e"] = 20, 20
    (folder / "demo.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match="t_s") as err:
        load_demo(folder)
    assert err.value.path == str(folder / "demo.json")
    assert main(["validate", str(folder)]) == 2


def test_an_unknown_tracker_names_the_file_and_field(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    meta = json.loads((folder / "demo.json").read_text())
    meta["tracker"] = "wilor-live"
    (folder / "demo.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match="unknown hand tracker 'wilor-live'") as err:
        load_demo(folder)
    assert err.value.path == str(folder / "demo.json") and err.value.field == "tracker"
    assert main(["validate", str(folder)]) == 2


def _to_npz(folder: Path) -> Path:
    hands = read_keypoints(folder / "hands.json")
    n = len(hands.frames)
    j2, j3 = np.full((n, 2, 21, 2), np.nan), np.full((n, 2, 21, 3), np.nan)
    side, conf = np.full((n, 2), -1), np.zeros((n, 2))
    for i, frame in enumerate(hands.frames):
        for h, hand in enumerate(frame):
            j2[i, h], j3[i, h] = hand.joints_2d, hand.joints_3d
            side[i, h], conf[i, h] = (0 if hand.handedness == "left" else 1), hand.confidence
    path = folder / "hands.npz"
    np.savez(path, joints_2d=j2, joints_3d=j3, handedness=side, confidence=conf)
    return path


def test_npz_joints_match_json(small_demo: SyntheticDemo, tmp_path: Path) -> None:
    folder = _copy(small_demo, tmp_path)
    npz = _to_npz(folder)
    assert read_keypoints(npz) == read_keypoints(folder / "hands.json")
    meta = json.loads((folder / "demo.json").read_text())
    meta["hands_file"] = "hands.npz"
    (folder / "demo.json").write_text(json.dumps(meta))
    assert len(load_demo(folder).hands.frames) == 40
    with np.load(npz) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["joints_2d"][5, 1, 4, 0] = np.nan
    np.savez(npz, **arrays)
    with pytest.raises(InputError, match=r"frame 5.*joint 4 of joints_2d"):
        load_demo(folder)
