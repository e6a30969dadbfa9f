"""``binomap adapt`` and ``binomap show``: clouds from files and from a perceived scene, the
written primitive, the summary and plot, and one-line errors with exit code 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from binomap_core.io import load_model, save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.perception.scene import perceive_scene_object
from binomap_core.runtime.cli.main import main
from binomap_core.scenes.model import load_scene
from binomap_core.skill.adapt import ADAPT_KEY
from tests.conftest import REPO
from tests.test_adapt import BOWL_SLICE_M, bowl_cloud, bowl_primitive, synthetic_primitive

SCENE = REPO / "examples" / "scenes" / "default.yaml"


@pytest.fixture
def primitive_file(tmp_path: Path) -> Path:
    path = tmp_path / "prim.json"
    save_model(bowl_primitive("wrapping"), path)
    return path


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_adapt_from_a_npy_cloud(
    tmp_path: Path, primitive_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cloud = tmp_path / "new.npy"
    np.save(cloud, 1.2 * bowl_cloud() + [0.02, 0.0, 0.0])
    out = tmp_path / "adapted.json"
    code, stdout, _ = run(
        capsys, "adapt", str(primitive_file), "--object-cloud", str(cloud), "--out", str(out), "--json"
    )
    assert code == 0
    data = json.loads(stdout)
    assert data["adapt"]["level"] == "both" and data["constraint_violations"] == []
    assert data["adapt"]["dx_m"] == pytest.approx(0.02, abs=2e-3)
    adapted = load_model(BimanualPrimitive, out)
    assert adapted.provenance.stage_settings[ADAPT_KEY]["delta_size_m"] == pytest.approx(
        data["adapt"]["delta_size_m"]
    )
    code, _, err = run(capsys, "adapt", str(primitive_file), "--object-cloud", str(cloud), "--out", str(out))
    assert code == 2 and "exists already" in err


def test_an_unknown_rule_name_exits_2_with_one_line_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bogus.json"
    save_model(
        bowl_primitive("wrapping").model_copy(update={"hyperparameters": {"height_rule": "bogus"}}), path
    )
    cloud = tmp_path / "new.npy"
    np.save(cloud, 1.1 * bowl_cloud())
    code, _, err = run(
        capsys, "adapt", str(path), "--object-cloud", str(cloud), "--out", str(tmp_path / "a.json")
    )
    assert code == 2 and err.count("\n") == 1
    assert "unknown height rule 'bogus' (valid: scale, shift, turned)" in err and "height_rule" in err


def test_adapt_from_a_ply_cloud(
    tmp_path: Path, primitive_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import open3d as o3d

    ply = tmp_path / "new.ply"
    o3d.io.write_point_cloud(str(ply), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(bowl_cloud(0.066))))
    code, stdout, _ = run(
        capsys,
        "adapt",
        str(primitive_file),
        "--object-cloud",
        str(ply),
        "--level",
        "category",
        "--out",
        str(tmp_path / "a.json"),
    )
    assert code == 0 and "delta_size +" in stdout and "dx" not in stdout


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: np.save(d / "c.npy", np.zeros((0, 3))), "0 points"),
        (lambda d: np.save(d / "c.npy", np.zeros((5, 2))), "expected an (N, 3)"),
        (lambda d: (d / "c.npy").write_bytes(b"junk"), "not a numpy array"),
        (lambda d: None, "no such file"),
    ],
)
def test_bad_clouds_are_one_line_errors(
    tmp_path: Path, primitive_file: Path, capsys: pytest.CaptureFixture[str], make: object, message: str
) -> None:
    make(tmp_path)  # type: ignore[operator]
    code, _, err = run(
        capsys,
        "adapt",
        str(primitive_file),
        "--object-cloud",
        str(tmp_path / "c.npy"),
        "--out",
        str(tmp_path / "o.json"),
    )
    assert code == 2 and message in err and err.count("\n") == 1


def test_unknown_skill_and_bad_primitive(
    tmp_path: Path, primitive_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cloud = tmp_path / "c.npy"
    np.save(cloud, bowl_cloud())
    code, _, err = run(
        capsys,
        "adapt",
        str(primitive_file),
        "--object-cloud",
        str(cloud),
        "--skill",
        "shoving",
        "--out",
        str(tmp_path / "o.json"),
    )
    assert code == 2 and "unknown skill 'shoving' (available: pivoting, poking, pushing, wrapping)" in err
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    code, _, err = run(
        capsys, "adapt", str(bad), "--object-cloud", str(cloud), "--out", str(tmp_path / "o.json")
    )
    assert code == 2 and str(bad) in err and err.count("\n") == 1
    code, _, err = run(capsys, "adapt", str(primitive_file), "--object-cloud", str(cloud))
    assert code == 2 and "--out is required" in err


def test_adapt_to_a_perceived_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = load_scene(SCENE)
    base = perceive_scene_object(scene)
    assert base.category == "bowl"
    prim = synthetic_primitive("pivoting", base.cloud, "bowl", BOWL_SLICE_M)
    prim_file = tmp_path / "p.json"
    save_model(prim, prim_file)
    raw = yaml.safe_load(SCENE.read_text())
    raw["objects"][0]["position_xy_m"] = [0.58, -0.02]
    moved = tmp_path / "moved.yaml"
    moved.write_text(yaml.safe_dump(raw))
    code, stdout, _ = run(
        capsys,
        "adapt",
        str(prim_file),
        "--scene",
        str(moved),
        "--level",
        "instance",
        "--out",
        str(tmp_path / "a.json"),
        "--json",
    )
    assert code == 0
    data = json.loads(stdout)
    assert data["object"] == "bowl" and data["adapt"]["placement"] == "translate"
    assert data["adapt"]["dx_m"] == pytest.approx(0.03, abs=3e-3)
    assert data["adapt"]["dy_m"] == pytest.approx(-0.02, abs=3e-3)
    code, _, err = run(
        capsys,
        "adapt",
        str(prim_file),
        "--scene",
        str(moved),
        "--object",
        "mug",
        "--out",
        str(tmp_path / "b.json"),
    )
    assert code == 2 and "no object 'mug' (objects: bowl)" in err


def test_show_summarises_and_plots(
    tmp_path: Path, primitive_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, stdout, _ = run(capsys, "show", str(primitive_file))
    assert code == 0 and stdout.startswith("wrapping (cooperative): 2.00 s, 30 waypoints")
    assert "base object: bowl" in stdout
    png = tmp_path / "plot.png"
    code, stdout, _ = run(capsys, "show", str(primitive_file), "--out", str(png), "--json")
    data = json.loads(stdout)
    assert code == 0 and data["waypoints"] == 30 and data["base_object"]["cloud_points"] == len(bowl_cloud())
    assert data["path_length_m"]["right"] > data["path_length_m"]["left"] > 0.0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
