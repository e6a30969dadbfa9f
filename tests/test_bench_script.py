"""The skills benchmark script's rows, selection and table (no physics)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_skills.py"


@pytest.fixture(scope="module")
def script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_skills", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_the_table_has_every_row_of_the_issue(script: ModuleType) -> None:
    rows = script.rows()
    names = [r.name for r in rows]
    assert len(names) == len(set(names)) == 8 + 8 + 3 + 2  # 3 ablations: the issue's two and the box
    assert "pivoting-bowl@dual_xarm6" in names and "wrapping-basket@ablate-adjust_contact" in names
    assert "pivoting-box@ablate-adjust_contact" in names
    cross = next(r for r in rows if r.name == "wrapping-basket@dual_xarm6")
    base = next(r for r in rows if r.name == "wrapping-basket")
    assert cross.primitive_name == base.primitive_name  # the same learned file on both robots


def test_rows_are_selected_by_row_or_pair_name(script: ModuleType) -> None:
    rows = script.rows()
    assert {r.name for r in script.selected(rows, ["pivoting-bowl"])} == {
        "pivoting-bowl", "pivoting-bowl@category", "pivoting-bowl@ablate-adjust_contact", "pivoting-bowl@dual_xarm6",
    }  # fmt: skip
    assert [r.name for r in script.selected(rows, ["wrapping-ball@category"])] == ["wrapping-ball@category"]
    assert [r.name for r in script.selected(rows, ["pivoting-bowl"], exact=True)] == ["pivoting-bowl"]
    with pytest.raises(SystemExit, match="unknown rows: bowling"):
        script.selected(rows, ["bowling"])


def _result(successes: list[bool], level: str = "instance") -> dict[str, Any]:
    per_trial = [
        {"success": s, "failure_reason": "" if s else "not upright (40 deg)", "wall_s": 2.0}
        for s in successes
    ]
    return {"robot": "dual_panda", "level": level, "trials": len(successes), "successes": sum(successes),
            "success_rate": sum(successes) / len(successes), "per_trial": per_trial}  # fmt: skip


def test_the_table_averages_instance_and_category_rows_apart(script: ModuleType) -> None:
    text = script.table({
        "pivoting-bowl": _result([True, True, False, True]),
        "wrapping-ball": _result([True, False]),
        "wrapping-ball@category": _result([False, False, True], "category"),
    })  # fmt: skip
    assert "| pivoting-bowl | dual_panda | instance | 4 | 3 | 75.0 % | 2.00 / 2.00 | not upright x1 |" in text
    assert "instance average (dual_panda)** | | | 2 pairs | | 62.5 %" in text
    assert "category average (dual_panda)** | | | 1 pairs | | 33.3 %" in text


def test_the_table_counts_outcomes_of_old_and_new_results_alike(script: ModuleType) -> None:
    """A row written before outcomes were typed is tallied from its failure reasons, a newer one
    from its ``outcome``; the table names the outcomes in words."""
    old = _result([False, False, True, False])
    old["per_trial"][1]["failure_reason"] = "unsafe plan (inter_arm_gap)"
    new = _result([False, False, True, False])
    for t, outcome in zip(
        new["per_trial"], ["inter_arm_gap", "not_upright", "success", "not_upright"], strict=True
    ):
        t["outcome"] = outcome
        t["failure_reason"] = "reworded"
    text = script.table({"pivoting-box": old, "pivoting-box@ablate-adjust_contact": new})
    for name in ("pivoting-box", "pivoting-box@ablate-adjust_contact"):
        assert (
            f"| {name} | dual_panda | instance | 4 | 1 | 25.0 % | 2.00 / 2.00 | not upright x2, inter-arm gap x1 |"
            in text
        )


def test_the_speed_table_marks_pairs_over_the_target(script: ModuleType) -> None:
    fast, slow = _result([True, True]), _result([True])
    slow["per_trial"][0]["wall_s"] = 7.5
    text = script.speed_table({"wrapping-ball": fast, "pivoting-bowl": slow})
    assert "| wrapping-ball | 2 | 2.00 / 2.00 | yes |" in text
    assert "| pivoting-bowl | 1 | 7.50 / 7.50 | no |" in text


def test_the_readme_table_is_the_committed_rows_table(script: ModuleType) -> None:
    """The README's skills table is what ``bench_skills.py --table`` prints from the committed row
    results, and every one of those results counts its own trials."""
    results = script.load_results(script.DEFAULT_DIR, script.rows())
    assert set(results) == {r.name for r in script.rows()}
    for data in results.values():
        assert data["successes"] == sum(t["success"] for t in data["per_trial"]) and data["seed"] == 0
    readme = (SCRIPT.parents[1] / "README.md").read_text()
    missing = [line for line in script.table(results).splitlines() if line not in readme]
    assert not missing, f"README lacks these lines of `bench_skills.py --table`: {missing}"
