"""The example third-party skill package installs into a temporary venv (the project's .venv is left
alone), registers through the ``binomap`` entry point and runs through ``binomap adapt``.

The temporary venv is made with ``--system-site-packages``; since the project's packages live in
.venv (not in the base interpreter), a ``.pth`` file in the temporary venv adds .venv's site-packages
as a site directory, read-only. pip installs without network (``--no-index --no-deps
--no-build-isolation``) from a copy of the package, so no build files land in the checkout.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO
from tests.test_adapt import box_cloud

PACKAGE = REPO / "examples" / "third_party_skill"

BUILD_PRIMITIVE = """
import sys
import numpy as np
from binomap_core.io import save_model
from binomap_core.nominal import TrialPlacement, get_nominal_motion
prim = get_nominal_motion("tilting-box").build({"thickness": 0.04, "width": 0.14, "height": 0.2}, TrialPlacement(0, 0, 0))
save_model(prim.model_copy(update={"base_cloud": np.load(sys.argv[1])}), sys.argv[2])
"""


def _run(*argv: str | Path) -> subprocess.CompletedProcess[str]:
    done = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


@pytest.fixture(scope="module")
def venv_python(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("third_party")
    source = root / "pkg"
    shutil.copytree(PACKAGE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    venv = root / "venv"
    _run(sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", venv)
    python = venv / "bin" / "python"
    purelib = _run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    project_site = sysconfig.get_paths()["purelib"]
    (Path(purelib) / "binomap_project.pth").write_text(f"import site; site.addsitedir({project_site!r})\n")
    _run(python, "-m", "pip", "install", "--quiet", "--no-index", "--no-deps", "--no-build-isolation", source)
    return python


def test_the_project_venv_is_untouched(venv_python: Path) -> None:
    assert importlib.util.find_spec("binomap_tilting") is None


def test_plugins_lists_the_skill_with_its_distribution(venv_python: Path) -> None:
    rows = json.loads(_run(venv_python, "-m", "binomap_core.runtime.cli.main", "plugins", "--json").stdout)[
        "plugins"
    ]
    mine = {(r["kind"], r["name"]) for r in rows if r["distribution"] == "binomap-tilting"}
    assert mine == {
        ("skill", "tilting"),
        ("size_rule", "stroke_scale"),
        ("task_pair", "tilting-box"),
        ("nominal_motion", "tilting-box"),
    }
    assert ("skill", "pivoting") in {(r["kind"], r["name"]) for r in rows}
    tilting = next(r for r in rows if r["kind"] == "skill" and r["name"] == "tilting")
    assert tilting["rules"]["size_rule"] == "stroke_scale"
    assert tilting["task_pairs"] == [{"name": "tilting-box", "object": "box", "rules": tilting["rules"]}]


def _private(name: str) -> bool:
    return any(p.startswith("_") and not (p.startswith("__") and p.endswith("__")) for p in name.split("."))


def test_the_example_uses_no_private_names() -> None:
    """It is written against exactly the API the built-in skills use: no ``_name`` of binomap's."""
    for path in sorted((PACKAGE / "binomap_tilting").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute):
                assert not _private(node.attr), f"{path.name}:{node.lineno} uses {node.attr}"
            if isinstance(node, ast.ImportFrom):
                names = [node.module or "", *(alias.name for alias in node.names)]
                assert not any(map(_private, names)), f"{path.name}:{node.lineno} imports {names}"


def test_the_skill_runs_through_binomap_adapt(venv_python: Path, tmp_path: Path) -> None:
    base_cloud, new_cloud = tmp_path / "base.npy", tmp_path / "new.npy"
    np.save(base_cloud, box_cloud(step=0.002))
    thicker = box_cloud((0.05, 0.14, 0.2), step=0.002) + np.array([0.02, 0.01, 0.0])
    np.save(new_cloud, thicker)
    prim = tmp_path / "tilting.json"
    _run(venv_python, "-c", BUILD_PRIMITIVE, base_cloud, prim)
    out = tmp_path / "adapted.json"
    done = _run(
        venv_python,
        "-m",
        "binomap_core.runtime.cli.main",
        "adapt",
        prim,
        "--object-cloud",
        new_cloud,
        "--out",
        out,
        "--json",
    )
    rec = json.loads(done.stdout)["adapt"]
    assert rec["skill"] == "tilting" and rec["size_rule"] == "stroke_scale"
    assert rec["placement"] == "translate_yaw"
    assert rec["delta_size_m"] == pytest.approx(0.01, abs=0.003)
    assert rec["scale"] == pytest.approx(1.25, abs=0.08)
    assert rec["dx_m"] == pytest.approx(0.02, abs=0.004) and rec["dy_m"] == pytest.approx(0.01, abs=0.004)
    assert json.loads(done.stdout)["constraint_violations"] == []
    assert out.is_file()
