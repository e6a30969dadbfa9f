"""The skills benchmark table: every task pair learned from a synthetic demonstration and run in
physics with ``binomap bench``.

Rows: the 8 pairs at instance level on dual_panda (30 trials), at category level (10 per unseen
instance), the ``adjust_contact`` ablation on pivoting-bowl, wrapping-basket and pivoting-box, and the transfer of
those two to dual_xarm6. Each pair's primitive is learned once on dual_panda (and once per ablation)
and saved in ``--dir``/primitives; every row of the pair runs that same file (``binomap bench
--primitive``), so the dual_xarm6 rows run the dual_panda primitive unchanged. Each row's result (the ``binomap bench`` JSON, per-trial wall times included)
is written atomically to ``--dir`` as soon as it completes; rows already there are skipped, so an
interrupted run resumes. The markdown table is built from whatever rows exist. The default
directory's row results are committed (the README's table is drawn from them); its primitives
and speed runs are not.

Run: ``.venv/bin/python benchmarks/bench_skills.py [--only PAIR_OR_ROW ...] [--exact] [--trials N] [--workers W]``
(``--trials`` overrides every row's trial count, e.g. 5 for first figures; ``--table`` only prints;
``--plot PNG`` also draws the category rows' success per instance).

``--speed N`` instead times the issue's speed target (one trial, approach to settled, at most 5 s
wall on one core): N instance-level trials of each selected pair at seed 1, on one worker, with
the pair's primitive from ``--dir`` (learned first if missing). Run it with nothing else on the
machine; it writes ``--dir``/speed/PAIR.json and prints each pair's mean and maximum.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binomap_core.errors import BinomapError
from binomap_core.runtime.cli.main import main as binomap
from binomap_core.runtime.execution.results import outcome_of

PAIRS = (
    "poking-cup", "poking-mug", "pivoting-bowl", "pivoting-box", "pivoting-bottle",
    "pushing-heavy_basket", "wrapping-ball", "wrapping-basket",
)  # fmt: skip
TRANSFERRED = ("pivoting-bowl", "wrapping-basket")
ABLATED = (*TRANSFERRED, "pivoting-box")
"""The pairs with an ``adjust_contact`` ablation row: the issue's two, and the box, whose learned
pivot shows what Eq. 4 does."""
DEFAULT_DIR = Path(__file__).resolve().parent / "results" / "skills"
SPEED_TARGET_S = 5.0
"""The issue's wall time per trial, approach to settled, on one core [s]."""
SPEED_SEED = 1
"""Seed of the timed trials (placements other than the rows' first)."""


@dataclass(frozen=True)
class Row:
    """One ``binomap bench`` run: the pair, robot, level, trials (per size at category level) and ablation."""

    pair: str
    robot: str = "dual_panda"
    level: str = "instance"
    trials: int = 30
    ablate: str | None = None

    @property
    def name(self) -> str:
        """``<pair>`` plus what differs from the instance-level row on dual_panda."""
        tags = [t for t in (self.level if self.level != "instance" else "", self.robot if self.robot != "dual_panda" else "",
                            f"ablate-{self.ablate}" if self.ablate else "") if t]  # fmt: skip
        return "@".join([self.pair, *tags])

    @property
    def primitive_name(self) -> str:
        """File name of the row's learned primitive (shared by the rows of one pair and ablation)."""
        return self.pair + (f"@ablate-{self.ablate}" if self.ablate else "") + ".json"

    def argv(self, trials: int, seed: int, workers: int, primitive: Path, out: Path) -> list[str]:
        """The ``binomap bench`` arguments of the row."""
        skill, category = self.pair.split("-", 1)
        return ["bench", "--skill", skill, "--object", category, "--robot", self.robot, "--level", self.level,
                "--trials", str(trials), "--seed", str(seed), "--workers", str(workers), "--primitive", str(primitive),
                "--out", str(out), "--force"]  # fmt: skip


def learned(row: Row, folder: Path, seed: int, fresh: set[str] | None = None, workers: int = 1) -> Path:
    """The row's primitive file, learned on dual_panda from a synthetic demo if not there yet, or if
    ``fresh`` is given and does not hold it yet (then it is relearned once and added); its
    verification rollouts run in ``workers`` processes."""
    from binomap_core.io import save_model
    from binomap_core.runtime.benchmark.learning import learn_for_bench

    path = folder / "primitives" / row.primitive_name
    stale = fresh is not None and row.primitive_name not in fresh
    if stale or not path.is_file():
        skill, category = row.pair.split("-", 1)
        tic = time.perf_counter()
        primitive = learn_for_bench(skill, category, "dual_panda", seed, row.ablate, workers)
        path.parent.mkdir(parents=True, exist_ok=True)
        save_model(primitive, path, force=True)
        if fresh is not None:
            fresh.add(row.primitive_name)
        sys.stderr.write(f"== learned {path.name} in {time.perf_counter() - tic:.1f} s\n")
    return path


def rows() -> list[Row]:
    """Every row of the table, in table order."""
    out = [Row(p) for p in PAIRS]
    out += [Row(p, level="category", trials=10) for p in PAIRS]
    out += [Row(p, ablate="adjust_contact") for p in ABLATED]
    out += [Row(p, robot="dual_xarm6") for p in TRANSFERRED]
    return out


def selected(all_rows: list[Row], only: list[str], exact: bool = False) -> list[Row]:
    """The rows named in ``only`` (a row name, or a pair name for all its rows; with ``exact`` only
    rows of that name, so a pair's name picks its instance row alone); all without ``only``."""
    if not only:
        return all_rows
    picked = [r for r in all_rows if r.name in only or (r.pair in only and not exact)]
    unknown = [o for o in only if not any(o in (r.name, r.pair) for r in all_rows)]
    if unknown:
        raise SystemExit(f"unknown rows: {', '.join(unknown)} (rows: {', '.join(r.name for r in all_rows)})")
    return picked


def table(results: dict[str, dict[str, Any]]) -> str:
    """The markdown table of the rows in ``results`` (row name -> bench JSON), with the averages;
    each row's failures are counted by outcome (read from the failure reason in results written
    before outcomes were typed)."""
    lines = [
        "| row | robot | level | trials | successes | rate | wall per trial mean / max [s] | failures |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        walls = [t["wall_s"] for t in r["per_trial"]]
        tally = Counter(outcome_of(t) for t in r["per_trial"] if not t["success"]).most_common()
        fails = ", ".join(f"{outcome.label} x{n}" for outcome, n in tally) or "-"
        lines.append(
            f"| {name} | {r['robot']} | {r['level']} | {r['trials']} | {r['successes']} | "
            f"{100 * r['success_rate']:.1f} % | {statistics.mean(walls):.2f} / {max(walls):.2f} | {fails} |"
        )
    for label, keep in (
        ("instance average (dual_panda)", lambda n: "@" not in n),
        ("category average (dual_panda)", lambda n: n.endswith("@category")),
    ):
        rates = [r["success_rate"] for n, r in results.items() if keep(n)]
        if rates:
            lines.append(
                f"| **{label}** | | | {len(rates)} pairs | | {100 * statistics.mean(rates):.1f} % | | |"
            )
    return "\n".join(lines)


def speed_table(results: dict[str, dict[str, Any]]) -> str:
    """The markdown table of timed series (pair -> bench JSON): wall per trial against the target."""
    lines = [
        f"| pair | trials | wall per trial mean / max [s] | mean within {SPEED_TARGET_S:g} s |",
        "|---|---|---|---|",
    ]
    for pair, r in results.items():
        walls = [t["wall_s"] for t in r["per_trial"]]
        mean = statistics.mean(walls)
        lines.append(
            f"| {pair} | {len(walls)} | {mean:.2f} / {max(walls):.2f} | {'yes' if mean <= SPEED_TARGET_S else 'no'} |"
        )
    return "\n".join(lines)


def timed(folder: Path, pairs: list[str], trials: int, seed: int) -> int:
    """Time ``trials`` instance-level trials of each pair at :data:`SPEED_SEED` on one worker, with
    the pair's primitive from ``folder`` (learned at ``seed`` if missing); print the table."""
    results, failed = {}, []
    for pair in pairs:
        row = Row(pair, trials=trials)
        out = folder / "speed" / f"{pair}.json"
        sys.stderr.write(f"== timing {pair}: {trials} trials, one worker\n")
        try:
            primitive = learned(row, folder, seed)
        except BinomapError as exc:
            sys.stderr.write(f"== {pair}: learning failed: {exc}\n")
            failed.append(pair)
            continue
        out.parent.mkdir(parents=True, exist_ok=True)
        if binomap(row.argv(trials, SPEED_SEED, 1, primitive, out)) != 0:
            failed.append(pair)
            continue
        results[pair] = json.loads(out.read_text())
    print(speed_table(results))
    if failed:
        print(f"pairs that did not run: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


def instance_rates(result: dict[str, Any]) -> list[tuple[str, int, int]]:
    """(instance name, successes, trials) of a category row, in trial order; a size that is no
    registered instance is shown by its parameters."""
    from binomap_core.objects import get_category

    category = get_category(result["object"])
    names = {json.dumps(dict(v), sort_keys=True): k for k, v in category.instances.items()}
    counts: dict[str, list[int]] = {}
    for t in result["per_trial"]:
        key = json.dumps(t["size"], sort_keys=True)
        entry = counts.setdefault(names.get(key, key), [0, 0])
        entry[0] += int(t["success"])
        entry[1] += 1
    return [(name, ok, n) for name, (ok, n) in counts.items()]


def plot_category(results: dict[str, dict[str, Any]], path: Path) -> None:
    """A PNG of every category row's success rate per unseen instance (written atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from binomap_core.io import atomic_open

    rows = {n: instance_rates(r) for n, r in results.items() if n.endswith("@category")}
    fig, axes = plt.subplots(2, 4, figsize=(14, 6), sharex=True)
    for ax, (name, rates) in zip(axes.ravel(), rows.items(), strict=False):
        labels = [f"{inst} ({ok}/{n})" for inst, ok, n in rates]
        ax.barh(labels, [100.0 * ok / n for _, ok, n in rates], color="tab:blue")
        ax.axvline(76.2, color="tab:red", linestyle="--", linewidth=1)
        ax.set_title(name.split("@")[0], fontsize=10)
        ax.invert_yaxis()
        ax.set_xlim(0, 100)
        ax.tick_params(labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("success per unseen instance [%]")
    fig.suptitle(
        "Category level: one learned primitive per pair, adapted by stage 3 (dashed: the paper's 76.2 %)"
    )
    fig.tight_layout()
    with atomic_open(path, force=True, binary=True) as f:
        fig.savefig(f, format="png", dpi=90)
    plt.close(fig)


def load_results(folder: Path, wanted: list[Row]) -> dict[str, dict[str, Any]]:
    """The row results present in ``folder``, in table order."""
    out = {}
    for r in wanted:
        path = folder / f"{r.name}.json"
        if path.is_file():
            out[r.name] = json.loads(path.read_text())
    return out


def run() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", default=[], help="a row or pair name; repeatable")
    parser.add_argument(
        "--exact", action="store_true", help="--only names rows exactly (a pair's name: its instance row)"
    )
    parser.add_argument("--trials", type=int, help="trials of every row (default: the row's own)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--dir", type=Path, default=DEFAULT_DIR, help="where row results are written")
    parser.add_argument(
        "--redo", action="store_true", help="relearn the primitives and run rows even if their result exists"
    )
    parser.add_argument("--table", action="store_true", help="only print the table of existing rows")
    parser.add_argument("--plot", type=Path, help="also write a PNG of the category rows per instance")
    parser.add_argument(
        "--speed", type=int, metavar="N", help="time N trials of each selected pair instead (see above)"
    )
    args = parser.parse_args()
    wanted = selected(rows(), args.only, args.exact)
    args.dir.mkdir(parents=True, exist_ok=True)
    if args.speed is not None:
        if args.speed < 1:
            raise SystemExit("--speed needs at least 1 trial")
        return timed(args.dir, list(dict.fromkeys(r.pair for r in wanted)), args.speed, args.seed)
    failed = []
    fresh: set[str] | None = set() if args.redo else None
    if not args.table:
        for r in wanted:
            out = args.dir / f"{r.name}.json"
            if out.is_file() and not args.redo:
                continue
            trials = args.trials or r.trials
            sys.stderr.write(f"== {r.name}: {trials} trials\n")
            try:
                primitive = learned(r, args.dir, args.seed, fresh, args.workers)
            except BinomapError as exc:
                sys.stderr.write(f"== {r.name}: learning failed: {exc}\n")
                failed.append(r.name)
                continue
            if binomap(r.argv(trials, args.seed, args.workers, primitive, out)) != 0:
                failed.append(r.name)
    results = load_results(args.dir, wanted)
    print(table(results))
    if args.plot is not None:
        plot_category(results, args.plot)
    if failed:
        print(f"rows that did not run: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(run())
