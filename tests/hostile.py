"""A reusable hypothesis harness for hostile-input tests of any loader.

``mutations(valid_document)`` draws a damaged version of a valid JSON-like document: values
replaced by wrong types, NaN/inf, huge or wrongly shaped arrays, keys dropped, versions changed.
``check_loader`` asserts that a loader either accepts the input or raises ``BinomapError`` (never
another exception type) with a message that names the file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

from binomap_core.errors import BinomapError

HOSTILE_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e-320]),
    st.text(max_size=8),
    st.just([]),
    st.just({}),
    st.just([[0.0, 0.0, 0.0, 0.0]]),
    st.just([[1.0, 0.0, 0.0, 1.0]] * 3),
    st.just([[0.0] * 7] * 3),
    st.just([0.0] * 5000),
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list) and node:
        for i in sorted({0, len(node) // 2, len(node) - 1}):
            out += _paths(node[i], (*prefix, i))
    return out


def _set(node: Any, path: tuple[Any, ...], value: Any, delete: bool) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    copy = dict(node) if isinstance(node, dict) else list(node)
    if not rest and delete:
        del copy[head]
    else:
        copy[head] = _set(copy[head], rest, value, delete)
    return copy


@st.composite
def mutations(draw: st.DrawFn, document: dict[str, Any], max_edits: int = 3) -> Any:
    """A damaged copy of ``document`` (1 to ``max_edits`` edits)."""
    doc: Any = document
    for _ in range(draw(st.integers(1, max_edits))):
        paths = _paths(doc)
        path = draw(st.sampled_from(paths))
        delete = bool(path) and isinstance(doc, dict) and draw(st.booleans()) and draw(st.booleans())
        try:
            doc = _set(doc, path, draw(HOSTILE_SCALARS), delete)
        except (KeyError, IndexError, TypeError):
            continue
    return doc


def hostile_text(document: dict[str, Any]) -> st.SearchStrategy[bytes]:
    """Raw bytes of a file: a mutated document, a truncated one, or binary junk."""
    valid = json.dumps(document).encode()
    return st.one_of(
        mutations(document).map(lambda d: json.dumps(d, allow_nan=True).encode()),
        st.integers(0, len(valid)).map(lambda n: valid[:n]),
        st.binary(max_size=64),
        st.just(b"\xff\xfe" + valid),
    )


def check_loader(load: Callable[[Path], Any], path: Path) -> None:
    """``load(path)`` succeeds or raises a ``BinomapError`` whose message names ``path``."""
    try:
        load(path)
    except BinomapError as exc:
        assert str(path) in str(exc) or path.name in str(exc), f"message does not name the file: {exc}"
