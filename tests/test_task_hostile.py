"""Hostile input for the task loader: mutated valid tasks, truncated files, arbitrary text, unsafe
tags and alias bombs give a BinomapError naming the file, never another exception type."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from binomap_core.errors import InputError
from binomap_core.files import validate_path
from binomap_core.runtime.compose import load_task
from binomap_core.runtime.compose.resolve import MAX_STEPS
from tests.conftest import REPO

from .hostile import check_loader, mutations

EXAMPLES = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

FOLDER = Path(tempfile.mkdtemp(prefix="binomap_task_hostile_"))
shutil.copy(REPO / "examples" / "tasks" / "two_bowls.yaml", FOLDER)
(FOLDER / "inner.yaml").write_text(
    "kind: task\nschema_version: 1\nname: inner\nscene: two_bowls.yaml\nsteps:\n  - move: home\n"
)
DOC = {
    "kind": "task",
    "schema_version": 1,
    "name": "hostile",
    "scene": "two_bowls.yaml",
    "robot": "dual_panda",
    "steps": [
        {"perceive": "bowls", "category": "bowl", "as": "bowls", "all": True},
        {
            "for_each": "bowls",
            "as": "bowl",
            "steps": [
                {
                    "skill": "pivoting",
                    "object": "{bowl}",
                    "primitive": "out/{robot}/pivoting-bowl.json",
                    "retry": 1,
                    "post": [{"predicate": "upright", "object": "{bowl}"}],
                    "fallback": [{"sequence": [{"move": "home"}, {"check": "at_rest", "object": "{bowl}"}]}],
                }
            ],
        },
        {"check": "on_top", "object": "bowl_a", "other": "bowl_b", "recovery": "none"},
        {"include": "inner.yaml", "id": "tail"},
    ],
}
TEXT = yaml.safe_dump(DOC, sort_keys=False)
DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _load(path: Path) -> None:
    load_task(path, require_primitives=False)


def _check(raw: bytes) -> None:
    path = FOLDER / "task.yaml"
    path.write_bytes(raw)
    check_loader(_load, path)
    check_loader(validate_path, path)


def test_the_seed_document_is_valid() -> None:
    path = FOLDER / "seed.yaml"
    path.write_text(TEXT)
    assert [s.type for s in load_task(path, require_primitives=False).walk()][:3] == [
        "perceive",
        "for_each",
        "skill",
    ]


@EXAMPLES
@given(doc=mutations(DOC))
def test_mutated_tasks(doc: object) -> None:
    _check(yaml.dump(doc, Dumper=DUMPER, allow_unicode=True).encode())


@EXAMPLES
@given(cut=st.integers(0, len(TEXT.encode())))
def test_truncated_tasks(cut: int) -> None:
    _check(TEXT.encode()[:cut])


@EXAMPLES
@given(text=st.text(max_size=200))
def test_arbitrary_text(text: str) -> None:
    _check(text.encode("utf-8", "surrogatepass"))


@EXAMPLES
@given(
    line=st.sampled_from(TEXT.splitlines()),
    junk=st.sampled_from(["{", "[", ": :", "- -", "\t", "&a", "*a", "!!binary x", "'{x}'", "\x00"]),
)
def test_lines_with_junk(line: str, junk: str) -> None:
    _check(TEXT.replace(line, line + junk, 1).encode("utf-8", "surrogatepass"))


def test_an_unsafe_tag_is_refused() -> None:
    path = FOLDER / "tag.yaml"
    path.write_text(TEXT.replace("name: hostile", "name: !!python/object/apply:os.system ['true']"))
    check_loader(_load, path)


def test_an_alias_bomb_stops_at_the_step_limit() -> None:
    # Each level repeats the one before ten times: 10^7 steps from seven short lines.
    levels = ["{move: home}"] + [f"*a{i}" for i in range(1, 8)]
    items = "".join(f"    - &a{i} {{sequence: [{', '.join([levels[i - 1]] * 10)}]}}\n" for i in range(1, 8))
    path = FOLDER / "bomb.yaml"
    path.write_text(
        "kind: task\nschema_version: 1\nname: bomb\nscene: two_bowls.yaml\nsteps:\n  - sequence:\n" + items
    )
    try:
        _load(path)
    except InputError as exc:
        assert f"more than {MAX_STEPS} steps" in str(exc) and str(path) in str(exc)
    else:
        raise AssertionError("an alias bomb loaded")


def test_a_recursive_alias_stops_at_the_nesting_limit() -> None:
    path = FOLDER / "loop.yaml"
    path.write_text(
        "kind: task\nschema_version: 1\nname: loop\nscene: two_bowls.yaml\n"
        "steps:\n  - &s {check: upright, object: bowl_a, fallback: [*s]}\n"
    )
    try:
        _load(path)
    except InputError as exc:
        assert "nest deeper than" in str(exc)
    else:
        raise AssertionError("a recursive step loaded")
