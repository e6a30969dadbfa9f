"""The ``transformers`` planner's plumbing figures with a tiny random model on CPU.

The model is :func:`~binomap_core.runtime.instruct.language_model.tiny.build_tiny_model`'s: a
2-layer GPT-2 (32-wide embeddings) with random weights and a 400-token byte-level BPE tokenizer,
built offline. Its tasks are valid but mean nothing: this measures the plumbing (prompt,
constrained decoding, expansion, the checks), not planning quality.

For every instruction of :data:`INSTRUCTIONS` over the example scenes, and every decoding (greedy,
and sampling at temperature 1 with seeds ``0 .. --seeds - 1``), the planner proposes one task:

- **constrained**: the proposal's generated tokens divided by the wall time of its generation (the
  prompt's forward pass included);
- **unconstrained**: the same model, prompt and decoding generating the same number of tokens
  without the grammar, in the same run: the baseline of the ratio;
- **parsed** and **schema-valid**: the output is a whole document of the flat form, and the task
  expanded from it validates against the task file's JSON Schema;
- **loads**: the task passes the composer's checks as ``binomap validate`` runs them
  (``load_task`` with primitives not learned yet allowed: every name registered, every task pair
  served, grasping steps in order), without the dry-run.

The scenes' objects are observed from the files (name, category, size, state, position; the extent
from the category's geometry turned into the state, yaw ignored), without physics.

Records go to ``--out`` (``benchmarks/results/planner_model``): ``results.json`` (one row per
proposal, the summary, the arguments, the machine and the versions of torch, transformers and
tokenizers) and ``table.md``.

Run: ``.venv/bin/python benchmarks/bench_planner_model.py [--seeds 3] [--threads 1]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Any

import jsonschema
import torch
import yaml

from binomap_core.errors import InputError
from binomap_core.io import write_json, write_text
from binomap_core.runtime.benchmark import environment
from binomap_core.runtime.compose import Catalog, load_task, task_json_schema
from binomap_core.runtime.doctor import dist_version
from binomap_core.runtime.instruct import PlanRequest, SceneObservation
from binomap_core.runtime.instruct.language_model import (
    FlatForm,
    LanguageModelPlanner,
    PlannerSettings,
    build_prompt,
)
from binomap_core.runtime.instruct.language_model.local_model import LocalModel
from binomap_core.runtime.instruct.language_model.tiny import build_tiny_model
from binomap_core.runtime.instruct.observe import declared_observation

ROOT = Path(__file__).resolve().parents[1]
TASKS = ROOT / "examples" / "tasks"
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "planner_model"
MODEL_PACKAGES = ("torch", "transformers", "tokenizers")
"""The distributions whose builds decide the generation's speed."""
INSTRUCTIONS: dict[str, tuple[str, ...]] = {
    "two_bowls.yaml": ("flip both bowls", "turn bowl_a over, then bowl_b"),
    "three_bowls.yaml": ("flip all three bowls upright", "flip the bowls and check they are upright"),
    "rearrangement_scene.yaml": (
        "flip all the bowls and stack them",
        "stack the small bowl on the large one",
    ),
    "pre_grasping_scene.yaml": ("turn the basket over and lift it with both hands", "grasp the basket"),
    "toppled_cup.yaml": ("stand the cup up", "set the toppled cup upright, then go home"),
    "mug_and_pitcher.yaml": ("set the mug upright and pour the pitcher into it", "pour water into the mug"),
}
"""A few phrasings per example scene; the model's weights are random, so their wording only changes
the prompt."""


def observation(scene: str) -> SceneObservation:
    """The objects of the example scene file ``scene`` as the ``sim`` backend would name them."""
    return declared_observation(TASKS / scene)


def loads(task: dict[str, Any], folder: Path) -> str | None:
    """``None`` if the task written in ``folder`` loads as ``binomap validate`` loads it, else the error."""
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    try:
        load_task(path, require_primitives=False)
    except InputError as err:
        return str(err).replace(str(path), "task.yaml")
    return None


def propose_all(
    planner: LanguageModelPlanner, model_dir: Path, args: argparse.Namespace
) -> list[dict[str, Any]]:
    """One row per instruction and decoding. A proposal whose output did not parse would stop the
    run with its error, so every row's output parsed."""
    catalog, schema = Catalog.build(), task_json_schema()
    decodings = [{}] + [{"temperature": "1.0", "seed": str(s)} for s in range(args.seeds)]
    rows = []
    for scene, instructions in INSTRUCTIONS.items():
        seen = observation(scene)
        for instruction in instructions:
            for decoding in decodings:
                options = {"model": str(model_dir), **decoding}
                with tempfile.TemporaryDirectory(prefix="binomap_plan_") as folder:
                    request = PlanRequest(instruction, seen, catalog, schema, Path(folder), options)
                    proposal = planner.proposal(request)
                    task = proposal.task.model_dump(mode="json", exclude_none=True)
                    errors = list(jsonschema.Draft202012Validator(schema).iter_errors(task))
                    load_error = loads(task, Path(folder))
                settings = PlannerSettings.from_options(options)
                model = planner.generator(settings)
                assert isinstance(model, LocalModel)
                form = FlatForm.build(catalog, seen, settings.max_steps)
                free = model.generate_free(build_prompt(request, form), proposal.generation.tokens, settings)
                gen = proposal.generation
                rows.append(
                    {
                        "scene": scene,
                        "instruction": instruction,
                        "decoding": "greedy" if not decoding else f"t=1 seed {decoding['seed']}",
                        "prompt_tokens": gen.prompt_tokens,
                        "tokens": gen.tokens,
                        "constrained_s": gen.seconds,
                        "unconstrained_s": free.seconds,
                        "steps": [next(iter(s)) for s in proposal.task.steps],
                        "schema_valid": not errors,
                        "loads": load_error is None,
                        "load_error": load_error,
                        "output": gen.text,
                    }
                )
                print(f"{scene} / {instruction} / {rows[-1]['decoding']}: {gen.tokens} tokens, "
                      f"{len(rows[-1]['steps'])} steps, loads: {load_error is None}", file=sys.stderr)  # fmt: skip
    return rows


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Speeds over all rows (total tokens over total time) and the shares of valid outputs."""
    tokens = sum(r["tokens"] for r in rows)
    constrained = tokens / sum(r["constrained_s"] for r in rows)
    unconstrained = tokens / sum(r["unconstrained_s"] for r in rows)
    return {
        "outputs": len(rows),
        "parsed": 1.0,
        "schema_valid": sum(r["schema_valid"] for r in rows) / len(rows),
        "loads": sum(r["loads"] for r in rows) / len(rows),
        "constrained_tokens_per_s": constrained,
        "unconstrained_tokens_per_s": unconstrained,
        "speed_ratio": constrained / unconstrained,
        "median_prompt_tokens": statistics.median(r["prompt_tokens"] for r in rows),
        "median_output_tokens": statistics.median(r["tokens"] for r in rows),
        "median_steps": statistics.median(len(r["steps"]) for r in rows),
        "median_proposal_s": statistics.median(r["constrained_s"] for r in rows),
    }


def table(result: dict[str, Any]) -> str:
    """The summary as Markdown."""
    s, a = result["summary"], result["arguments"]
    return (
        f"Tiny random GPT-2 (2 layers, 32 wide, {result['vocabulary']}-token BPE), CPU, {a['threads']} "
        f"torch thread(s); {s['outputs']} proposals ({len(INSTRUCTIONS)} scenes, greedy and {a['seeds']} "
        "sampled per instruction). Plumbing, not planning: the weights are random. Tokens per second: the "
        "tokens generated over the generation's wall time, the prompt's forward pass included; load: the "
        "task passes `binomap validate`'s checks (no dry-run).\n\n"
        "| proposals | parsed | schema-valid | load (validate) | constrained tokens/s | unconstrained tokens/s "
        "| ratio | median prompt [tokens] | median output [tokens] | median steps | median proposal [s] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n"
        f"| {s['outputs']} | {s['parsed']:.0%} | {s['schema_valid']:.0%} | {s['loads']:.0%} | "
        f"{s['constrained_tokens_per_s']:.0f} | {s['unconstrained_tokens_per_s']:.0f} | {s['speed_ratio']:.2f} | "
        f"{s['median_prompt_tokens']:.0f} | {s['median_output_tokens']:.0f} | {s['median_steps']:.0f} | "
        f"{s['median_proposal_s']:.2f} |\n"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seeds", type=int, default=3, help="sampled decodings per instruction (besides greedy)"
    )
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    planner = LanguageModelPlanner()
    with tempfile.TemporaryDirectory(prefix="binomap_tiny_model_") as folder:
        model_dir = build_tiny_model(Path(folder))
        rows = propose_all(planner, model_dir, args)
        model = planner.generator(PlannerSettings(model=model_dir))
        assert isinstance(model, LocalModel)
        vocabulary = len(model.texts)
    result = {
        "arguments": {"seeds": args.seeds, "threads": args.threads},
        "vocabulary": vocabulary,
        "summary": summary(rows),
        "rows": rows,
        "environment": {
            **environment.describe(),
            "model_packages": {p: dist_version(p) for p in MODEL_PACKAGES},
        },
    }
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "results.json", result, force=True)
    write_text(args.out / "table.md", table(result), force=True)
    print(table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
