"""Hostile input for the stage loaders: demo folder, trajectory CSV, coarse/refined files, scene
YAML. Every one gives a BinomapError naming the file, never another exception type; the CLI exits
2 with one line. An unreadable path is one whose parent is a regular file (``ENOTDIR``): the tests
run as root, so ``chmod 000`` would not block reads."""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from binomap_core.demo.loader import load_demo
from binomap_core.errors import BinomapError
from binomap_core.files import validate_path
from binomap_core.io import load_model
from binomap_core.runtime.cli.main import main
from binomap_core.runtime.demo_builder import SceneNoise, build_demo
from binomap_core.stages.real_import import COLUMNS, import_trajectory_csv
from binomap_core.stages.refine import refine
from binomap_core.stages.trajectories import CoarseTrajectory, RefinedTrajectory

from .hostile import check_loader, hostile_text, mutations

EXAMPLES = settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)

SEED_DIR = Path(tempfile.mkdtemp(prefix="binomap_hostile_"))
DEMO = build_demo(
    SEED_DIR / "demo", n_frames=8, width=32, height=24, noise=SceneNoise(0, 0, 0, 0, 0, 0, 1)
).folder
DEMO_DOC = json.loads((DEMO / "demo.json").read_text())
HANDS_DOC = json.loads((DEMO / "hands.json").read_text())
REAL_CSV = (
    Path(__file__).resolve().parents[2] / "shared" / "data" / "real_demos" / "box_flip_mediapipe_wrist.csv"
)


def _csv_rows(n: int = 12) -> list[list[str]]:
    rows = []
    for i in range(n):
        a = 0.05 * i
        q = [0.0, 0.0, math.sin(a / 2), math.cos(a / 2)]
        left = ["1", "0", "0", f"{0.01 * i}", "0.2", "0.15", *map(str, q)]
        right = ["1", "0", "1", f"{0.01 * i}", "-0.2", "0.15", *map(str, q)]
        rows.append([f"{1000.0 + 33.3 * i}", *left, *right])
    return rows


CSV_ROWS = _csv_rows()
CSV_HEADER = ",".join(COLUMNS)
COARSE = import_trajectory_csv(REAL_CSV) if REAL_CSV.is_file() else None


def _doc_of(model: object) -> dict:
    return json.loads(model.model_dump_json())  # type: ignore[attr-defined]


def _copy_demo(tmp: Path) -> Path:
    folder = tmp / "demo"
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(DEMO, folder)
    return folder


# ------------------------------------------------------------------------------------ demo folder
@EXAMPLES
@given(data=hostile_text(DEMO_DOC))
def test_demo_json_hostile(tmp_path: Path, data: bytes) -> None:
    folder = _copy_demo(tmp_path)
    (folder / "demo.json").write_bytes(data)
    check_loader(load_demo, folder)
    check_loader(validate_path, folder)


@EXAMPLES
@given(data=hostile_text(HANDS_DOC))
def test_hand_joints_hostile(tmp_path: Path, data: bytes) -> None:
    folder = _copy_demo(tmp_path)
    (folder / "hands.json").write_bytes(data)
    check_loader(load_demo, folder)


FRAME_DAMAGE = st.sampled_from(["delete", "truncate", "junk", "folder", "resize", "depth8"])


@EXAMPLES
@given(damage=FRAME_DAMAGE, stream=st.sampled_from(["rgb", "depth"]), frame=st.integers(0, 7))
def test_demo_frames_hostile(tmp_path: Path, damage: str, stream: str, frame: int) -> None:
    import cv2

    folder = _copy_demo(tmp_path)
    stream = "depth" if damage == "depth8" else stream  # an 8-bit image is only wrong as depth
    path = folder / "frames" / f"{stream}_{frame:04d}.png"
    if damage == "delete":
        path.unlink()
    elif damage == "truncate":
        path.write_bytes(path.read_bytes()[:30])
    elif damage == "junk":
        path.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\xff" * 40)
    elif damage == "folder":
        path.unlink()
        path.mkdir()
    elif damage == "resize":
        cv2.imwrite(str(path), np.zeros((5, 7), dtype=np.uint16 if stream == "depth" else np.uint8))
    else:
        cv2.imwrite(str(path), np.zeros((24, 32), dtype=np.uint8))
    with pytest.raises(BinomapError) as info:
        demo = load_demo(folder)
        demo.rgb(frame), demo.depth_m(frame)  # decoding is lazy
    assert path.name in str(info.value) or "frames" in str(info.value)


@pytest.mark.parametrize("case", ["file_for_folder", "folder_for_demo_json", "missing", "not_a_dir_parent"])
def test_demo_folder_shapes(tmp_path: Path, case: str) -> None:
    folder = _copy_demo(tmp_path)
    if case == "file_for_folder":
        target = tmp_path / "file"
        target.write_text("not a folder")
    elif case == "folder_for_demo_json":
        (folder / "demo.json").unlink()
        (folder / "demo.json").mkdir()
        target = folder
    elif case == "missing":
        target = tmp_path / "nowhere"
    else:
        target = tmp_path / "file" / "demo"  # ENOTDIR: unreadable even for root
        (tmp_path / "file").write_text("x")
    check_loader(load_demo, target)
    with pytest.raises(BinomapError):
        load_demo(target)


# ------------------------------------------------------------------------------------ CSV importer
ROW_EDITS = st.lists(
    st.tuples(
        st.integers(0, len(CSV_ROWS) - 1),
        st.integers(0, len(COLUMNS) - 1),
        st.sampled_from(
            ["nan", "inf", "-inf", "", "abc", "1e400", "0", "-1", "1e308", "\x00", '"', "2,3", "1e-320"]
        ),
    ),
    max_size=4,
)


@st.composite
def hostile_csv(draw: st.DrawFn) -> bytes:
    rows = [list(r) for r in CSV_ROWS]
    for i, j, value in draw(ROW_EDITS):
        rows[i][j] = value
    kind = draw(
        st.sampled_from(
            ["edits", "drop_col", "extra_col", "shuffle_t", "dup_t", "zero_q", "scale_q", "flip_q"]
        )
    )
    i = draw(st.integers(0, len(rows) - 1))
    if kind == "drop_col":
        rows[i] = rows[i][:-1]
    elif kind == "extra_col":
        rows[i] = [*rows[i], "0"]
    elif kind == "shuffle_t":
        rows[i][0], rows[-1 - i][0] = rows[-1 - i][0], rows[i][0]
    elif kind == "dup_t":
        rows[i][0] = rows[max(i - 1, 0)][0]
    elif kind in ("zero_q", "scale_q", "flip_q"):
        factor = {"zero_q": 0.0, "scale_q": 3.0, "flip_q": -1.0}[kind]
        for c in range(7, 11):
            rows[i][c] = str(float(rows[i][c]) * factor) if _is_float(rows[i][c]) else rows[i][c]
    text = CSV_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n"
    data = text.encode()
    cut = draw(st.one_of(st.none(), st.integers(0, len(data))))
    if cut is not None:
        data = data[:cut]
    return draw(st.sampled_from([data, data, data, b"\xff\xfe" + data]))


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@EXAMPLES
@given(data=hostile_csv())
def test_trajectory_csv_hostile(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "t.csv"
    path.write_bytes(data)
    check_loader(import_trajectory_csv, path)


def test_sign_flipped_quaternions_are_accepted_and_made_continuous(tmp_path: Path) -> None:
    rows = [list(r) for r in CSV_ROWS]
    for r in rows[1::2]:
        for c in (*range(7, 11), *range(17, 21)):
            r[c] = str(-float(r[c]))
    path = tmp_path / "flip.csv"
    path.write_text(CSV_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    coarse = import_trajectory_csv(path)
    for traj in (coarse.left, coarse.right):
        assert traj is not None and len(traj) == len(rows)
        dots = np.sum(traj.quaternions[1:] * traj.quaternions[:-1], axis=1)
        assert np.all(dots > 0.0), "quaternions must be sign-continuous"


@pytest.mark.parametrize("case", ["huge_field", "huge_file", "field_limit", "directory"])
def test_trajectory_csv_extremes(tmp_path: Path, case: str, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "x.csv"
    if case == "huge_field":
        path.write_text(CSV_HEADER + "\n" + "1" * 200_000 + "\n")
    elif case == "field_limit":
        path.write_text(CSV_HEADER + '\n"' + "1" * 200_000 + '"\n')
    elif case == "huge_file":
        path.write_text(CSV_HEADER + "\n")
        monkeypatch.setattr("binomap_core.io.MAX_FILE_BYTES", 10)
    else:
        path.mkdir()
    with pytest.raises(BinomapError) as info:
        import_trajectory_csv(path)
    assert str(path) in str(info.value)


def test_trajectory_csv_huge_but_valid(tmp_path: Path) -> None:
    rows = _csv_rows(20_000)
    path = tmp_path / "big.csv"
    path.write_text(CSV_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    coarse = import_trajectory_csv(path)
    assert coarse.left is not None and len(coarse.frame_times) == 20_000


# ------------------------------------------------------------------------ coarse / refined files
@pytest.fixture(scope="module")
def stage_docs() -> dict[str, dict]:
    if COARSE is None:
        pytest.skip(f"{REAL_CSV} is absent")
    return {"coarse": _doc_of(COARSE), "refined": _doc_of(refine(COARSE).refined)}


@EXAMPLES
@given(data=st.data())
def test_coarse_and_refined_files_hostile(
    tmp_path: Path, stage_docs: dict[str, dict], data: st.DataObject
) -> None:
    which = data.draw(st.sampled_from(["coarse", "refined"]))
    raw = data.draw(hostile_text(stage_docs[which]))
    path = tmp_path / f"{which}.json"
    path.write_bytes(raw)
    model = CoarseTrajectory if which == "coarse" else RefinedTrajectory
    check_loader(lambda p: load_model(model, p), path)
    check_loader(validate_path, path)


# ------------------------------------------------------------------------------------ scene YAML
def _scene_text() -> str:
    example = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "default.yaml"
    return example.read_text()


@EXAMPLES
@given(data=st.data())
def test_scene_yaml_hostile(tmp_path: Path, data: st.DataObject) -> None:
    scene_model = pytest.importorskip("binomap_core.scenes.model")
    import yaml

    doc = yaml.safe_load(_scene_text())
    mutated = data.draw(mutations(doc))
    kind = data.draw(st.sampled_from(["yaml", "yaml", "truncated", "tag", "junk"]))
    if kind == "yaml":
        raw = yaml.safe_dump(mutated, allow_unicode=True).encode()
    elif kind == "truncated":
        text = _scene_text().encode()
        raw = text[: data.draw(st.integers(0, len(text)))]
    elif kind == "tag":
        raw = b"kind: !!python/object/apply:os.system ['true']\n"
    else:
        raw = data.draw(st.binary(max_size=64))
    path = tmp_path / "scene.yaml"
    path.write_bytes(raw)
    check_loader(scene_model.load_scene, path)
    check_loader(validate_path, path)


# ------------------------------------------------------------------------------------------- CLI
@pytest.mark.parametrize("command", ["validate", "import-trajectory"])
@pytest.mark.parametrize("content", [b"\xff\xfe\x00", b"ts_ms,1\n1,2\n", b'{"kind": "primitive"'])
def test_cli_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, content: bytes
) -> None:
    path = tmp_path / "bad.csv"
    path.write_bytes(content)
    assert main([command, str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err


def test_trajectory_csv_with_an_overflowing_quaternion_counts_it_as_missing(tmp_path: Path) -> None:
    # Found by hypothesis: a 1e308 component overflowed the norm to inf, and the row reached scipy.
    rows = _csv_rows(12)
    rows[0][7] = "1e308"
    path = tmp_path / "big_quat.csv"
    path.write_text(CSV_HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    coarse = import_trajectory_csv(path)
    assert coarse.left is not None and len(coarse.left) == 11
