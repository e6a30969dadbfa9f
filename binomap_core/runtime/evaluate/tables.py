"""The tables of an evaluation, in the layout of the paper's table that its suite reproduces:
Markdown and CSV from the trial records, and a PNG bar chart.

Everything here is built from the records alone, sorted, without wall times or dates, so that the
same records give the same bytes (a resumed run's tables equal an uninterrupted run's).
"""

from __future__ import annotations

import csv
import io
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binomap_core.io import write_bytes, write_text
from binomap_core.runtime.evaluate.suites import ABLATION_VARIANTS, SWEEPS, Row, Suite

COMPONENTS = ("map_points", "smooth_points", "smooth_pose", "adjust_contact")


@dataclass(frozen=True)
class RowResult:
    """A row's tally: finished trials, successes and the failures' outcomes with their counts."""

    row: Row
    trials: int
    successes: int
    failures: tuple[tuple[str, int], ...]

    @property
    def cell(self) -> str:
        """``k/n`` (``-`` without trials)."""
        return f"{self.successes:02d}/{self.trials:02d}" if self.trials else "-"

    @property
    def rate(self) -> float:
        """Successes over trials [-] (0 without trials)."""
        return self.successes / self.trials if self.trials else 0.0


def tally(suite: Suite, records: Iterable[Mapping[str, Any]]) -> dict[str, RowResult]:
    """Each row's :class:`RowResult` from the records (keyed by row key)."""
    by_row: dict[str, list[Mapping[str, Any]]] = {r.key: [] for r in suite.rows}
    for record in records:
        if record["row"] in by_row:
            by_row[record["row"]].append(record)
    out = {}
    for row in suite.rows:
        rs = by_row[row.key]
        fails = Counter(str(r["outcome"]) for r in rs if not r["success"])
        out[row.key] = RowResult(
            row,
            len(rs),
            sum(bool(r["success"]) for r in rs),
            tuple(sorted(fails.items(), key=lambda kv: (-kv[1], kv[0]))),
        )
    return out


def _average(results: Sequence[RowResult]) -> str:
    n = sum(r.trials for r in results)
    k = sum(r.successes for r in results)
    return f"{100 * k / n:.1f} % ({k}/{n})" if n else "-"


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _pairs(suite: Suite) -> list[str]:
    return list(dict.fromkeys(r.pair for r in suite.rows))


def _grid(suite: Suite, results: Mapping[str, RowResult], label: Any) -> tuple[list[str], list[list[str]]]:
    """Rows labelled by ``label(row)`` (in order of first appearance), columns the pairs."""
    pairs = _pairs(suite)
    labels: dict[str, dict[str, RowResult]] = {}
    for row in suite.rows:
        labels.setdefault(label(row), {})[row.pair] = results[row.key]
    body = [
        [name, *(cells[p].cell if p in cells else "" for p in pairs), _average(list(cells.values()))]
        for name, cells in labels.items()
    ]
    return ["", *pairs, "average"], body


def main_table(suite: Suite, results: Mapping[str, RowResult]) -> tuple[list[str], list[list[str]]]:
    """The suite's table in its paper's layout: header and body."""
    if suite.layout == "methods":
        return _grid(suite, results, lambda r: r.method.label)
    if suite.layout == "levels":
        return _grid(suite, results, lambda r: f"{r.method.label}, {r.level}")
    if suite.layout == "robots":
        return _grid(suite, results, lambda r: f"{r.method.label} on {r.robot}")
    if suite.layout == "ablations":
        pairs = _pairs(suite)
        header = [*COMPONENTS, *pairs]
        body = []
        for variant in (*ABLATION_VARIANTS, None):
            off = variant.ablate if variant is not None else None
            cells = [results[r.key] for r in suite.rows if (r.variant.ablate == off)]
            marks = ["x" if c == off else "✓" for c in COMPONENTS]
            body.append([*marks, *(c.cell for c in cells)])
        return header, body
    # sweeps: one row of values and one of results per swept hyperparameter
    header = ["hyperparameter", *(f"{i + 1}" for i in range(max(len(v) for v in SWEEPS.values())))]
    body = []
    for name, values in SWEEPS.items():
        cells = [results[r.key] for r in suite.rows if name in r.variant.hyperparameters]
        body.append([name, *(f"{v:g}" if isinstance(v, float) else str(v) for v in values)])
        body.append(["success", *(c.cell for c in cells)])
    return header, body


FIELDS = ("pair", "robot", "level", "method", "variant")
"""What names a row in the failures table and the CSV."""


def _fields(r: RowResult, method: str) -> list[str]:
    return [r.row.pair, r.row.robot, r.row.level, method, r.row.variant.name]


def _failures(r: RowResult, sep: str) -> str:
    return sep.join(f"{o} x{n}" for o, n in r.failures)


def failures_table(suite: Suite, results: Mapping[str, RowResult]) -> tuple[list[str], list[list[str]]]:
    """Every row's failures by outcome."""
    body = [[*_fields(r, r.row.method.label), r.cell, _failures(r, ", ") or "none"] for r in results.values()]
    return [*FIELDS, "success", "failures"], body


def csv_text(suite: Suite, results: Mapping[str, RowResult]) -> str:
    """One CSV line per row: the suite, the row's key and fields, trials, successes, success rate
    and failures."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["suite", "row", *FIELDS, "trials", "successes", "success_rate", "failures"])
    for r in results.values():
        writer.writerow(
            [
                suite.name,
                r.row.key,
                *_fields(r, r.row.method.value),
                r.trials,
                r.successes,
                f"{r.rate:.4f}",
                _failures(r, "; "),
            ]
        )
    return buffer.getvalue()


def markdown_text(suite: Suite, results: Mapping[str, RowResult], notes: Sequence[str] = ()) -> str:
    """The suite's Markdown page: its table, the failures and the notes (protocol, workspaces)."""
    header, body = main_table(suite, results)
    fh, fb = failures_table(suite, results)
    parts = [f"# {suite.title}\n", _markdown(header, body), "\n## Failures by outcome\n", _markdown(fh, fb)]
    if notes:
        parts += ["\n## Protocol\n", "".join(f"- {n}\n" for n in notes)]
    return "\n".join(parts)


def chart_png(suite: Suite, results: Mapping[str, RowResult]) -> bytes:
    """A grouped bar chart: success rate per pair, one bar per table row (method, level or variant)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = _pairs(suite)
    series: dict[str, list[float]] = {}
    for row in suite.rows:
        if suite.layout == "ablations":
            name = f"no {row.variant.ablate}" if row.variant.ablate else "full"
        elif suite.layout == "sweeps":
            name = row.variant.name
        elif suite.layout == "levels":
            name = f"{row.method.label}, {row.level}"
        else:
            name = f"{row.method.label}" + (f" on {row.robot}" if suite.layout == "robots" else "")
        series.setdefault(name, [0.0] * len(pairs))[pairs.index(row.pair)] = 100 * results[row.key].rate
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(pairs) + 0.25 * len(series)), 3.6), dpi=110)
    width = 0.8 / max(len(series), 1)
    for i, (name, values) in enumerate(series.items()):
        ax.bar(
            [p + (i - (len(series) - 1) / 2) * width for p in range(len(pairs))], values, width, label=name
        )
    ax.set_xticks(range(len(pairs)), pairs, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("success [%]")
    ax.set_ylim(0, 100)
    ax.set_title(suite.title, fontsize=9)
    ax.legend(fontsize=7, ncol=2 if len(series) > 4 else 1)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    plt.close(fig)
    return buffer.getvalue()


def write_tables(
    folder: Path, suite: Suite, results: Mapping[str, RowResult], notes: Sequence[str] = ()
) -> list[Path]:
    """Write ``table.md``, ``table.csv`` and ``chart.png`` into ``folder`` (atomically, replacing)."""
    paths = [folder / "table.md", folder / "table.csv", folder / "chart.png"]
    write_text(paths[0], markdown_text(suite, results, notes), force=True)
    write_text(paths[1], csv_text(suite, results), force=True)
    write_bytes(paths[2], chart_png(suite, results), force=True)
    return paths
