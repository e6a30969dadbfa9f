"""The spine's CLI: version, plugins, schema, validate, doctor; errors exit 2 with one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from binomap_core import __version__
from binomap_core.io import save_model
from binomap_core.models import BimanualPrimitive
from binomap_core.runtime.cli.main import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_version_through_the_console_script() -> None:
    proc = subprocess.run(
        [str(Path(sys.executable).parent / "binomap"), "--version"], capture_output=True, text=True
    )
    assert proc.returncode == 0 and proc.stdout.strip() == f"binomap {__version__}"


def test_plugins_json_lists_builtins(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "plugins", "--json")
    rows = json.loads(out)["plugins"]
    assert code == 0
    assert {"kind": "contact_verifier", "name": "manual"}.items() <= next(
        r for r in rows if r["name"] == "manual"
    ).items()
    assert all(r["distribution"] for r in rows)


def test_plugins_json_shows_each_skill_with_its_rules_and_pairs(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "plugins", "--json")
    rows = json.loads(out)["plugins"]
    assert code == 0
    skills = {r["name"]: r for r in rows if r["kind"] == "skill"}
    pivoting = skills["pivoting"]
    assert pivoting["rules"] == {
        "contact_rule": "primary_support",
        "size_rule": "pivot_frame",
        "height_rule": "shift",
        "depth_rule": "offset",
    }
    pairs = {p["name"]: p for p in pivoting["task_pairs"]}
    assert list(pairs) == ["pivoting-bowl", "pivoting-box", "pivoting-bottle"]
    assert pairs["pivoting-bowl"]["object"] == "bowl"
    assert pairs["pivoting-bowl"]["rules"] == {**pivoting["rules"], "size_rule": "symmetric"}
    assert pairs["pivoting-box"]["rules"] == pairs["pivoting-bottle"]["rules"] == pivoting["rules"]
    basket = next(p for p in skills["wrapping"]["task_pairs"] if p["name"] == "wrapping-basket")
    assert (basket["rules"]["height_rule"], basket["rules"]["depth_rule"]) == ("turned", "scale")
    assert {r["name"] for r in rows if r["kind"] == "height_rule"} == {"shift", "scale", "turned"}
    assert "rules" not in next(r for r in rows if r["kind"] == "task_pair")


def test_schema_of_a_primitive(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "schema", "primitive")
    assert code == 0 and json.loads(out)["title"] == "BimanualPrimitive"


def test_schema_of_unknown_kind(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "schema", "primitve")
    assert code == 2 and "did you mean 'primitive'" in err and err.count("\n") == 1


def _corrupt(
    primitive: BimanualPrimitive, tmp_path: Path, field: tuple[str, str], index: int, value: object
) -> Path:
    path = tmp_path / "p.json"
    save_model(primitive, path)
    data = json.loads(path.read_text())
    data[field[0]][field[1]][index] = value
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("field", "index", "value", "expect"),
    [
        (("left", "positions"), 3, [0.0, float("nan"), 0.0], "field 'left.positions' index 3"),
        (("right", "quaternions"), 5, [0.0, 0.0, 0.0, 2.0], "field 'right.quaternions' index 5"),
        (("left", "times"), 4, 0.0, "field 'left.times' index 4"),
    ],
)
def test_validate_names_field_and_index(
    capsys: pytest.CaptureFixture[str],
    primitive: BimanualPrimitive,
    tmp_path: Path,
    field,
    index,
    value,
    expect,
) -> None:
    path = _corrupt(primitive, tmp_path, field, index, value)
    code, out, err = run(capsys, "validate", str(path))
    assert code == 2 and out == ""
    assert expect in err and str(path) in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_validate_good_file(
    capsys: pytest.CaptureFixture[str], primitive: BimanualPrimitive, tmp_path: Path
) -> None:
    path = tmp_path / "p.json"
    save_model(primitive, path, sidecar=True)
    code, out, _ = run(capsys, "validate", str(path), "--json")
    assert code == 0 and json.loads(out) == {"path": str(path), "kind": "primitive", "valid": True}


def test_validate_reports_yaml_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("kind: primitive\nschema_version: 1\nskill: [unclosed\n")
    code, _, err = run(capsys, "validate", str(path))
    assert code == 2 and f"{path}:" in err and "invalid YAML" in err


def test_validate_yaml_field_error_has_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "kind: joint_trajectory\nschema_version: 1\ntimes: [0.0, 0.1]\narms:\n  left:\n    joint_names: []\n"
    )
    code, _, err = run(capsys, "validate", str(path))
    assert code == 2 and f"{path}:6" in err and "arms.left.joint_names" in err


def test_validate_unknown_kind_and_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "x.json"
    path.write_text('{"kind": "gizmo"}')
    code, _, err = run(capsys, "validate", str(path))
    assert code == 2 and "unknown or missing file kind" in err
    code, _, err = run(capsys, "validate", str(tmp_path / "nope.json"))
    assert code == 2 and "no such file" in err


def test_out_writes_result_atomically_and_refuses_overwrite(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "plugins.json"
    assert run(capsys, "plugins", "--out", str(out))[0] == 0
    assert "plugins" in json.loads(out.read_text())
    code, _, err = run(capsys, "plugins", "--out", str(out))
    assert code == 2 and "--force" in err
    assert run(capsys, "plugins", "--out", str(out), "--force")[0] == 0


def test_doctor_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "doctor", "--json")
    report = json.loads(out)
    names = {c["name"] for c in report["checks"]}
    assert {"system libusb-1.0", "pybullet_data", "plugins", "package placo"} <= names
    assert code == (0 if report["ok"] else 1)


def test_debug_shows_traceback(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "--debug", "validate", str(tmp_path / "nope.json"))
    assert code == 2 and "Traceback" in err


def test_usage_error_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["no-such-command"])
    assert info.value.code == 2


def test_each_command_module_adds_exactly_the_commands_main_lists_for_it() -> None:
    import argparse
    import importlib

    from binomap_core.runtime.cli.main import COMMAND_MODULES

    for module, commands in COMMAND_MODULES.items():
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(module).add_parsers(sub)
        assert tuple(sub.choices) == commands, module


def test_a_command_line_imports_only_its_commands_module() -> None:
    probe = (
        "import sys; from binomap_core.runtime.cli.main import build_parser; build_parser(['report', 'x']);"
        "print(sorted(m for m in sys.modules if m.startswith('binomap_core.runtime.cli.') and m.endswith(('_cmd', '_cmds'))))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['binomap_core.runtime.cli.run_cmd']"


def test_help_without_a_command_still_lists_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    from binomap_core.runtime.cli.main import COMMAND_MODULES

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert all(c in out for commands in COMMAND_MODULES.values() for c in commands)
