"""The ``transformers`` task planner (issue 29, item 4): the flat form's grammar, constrained decoding
with a tiny randomly initialised model built offline, and the repair path with a scripted model."""

from __future__ import annotations

import dataclasses
import json
import random
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from binomap_core.errors import ConfigError, InputError, ModelMissingError
from binomap_core.runtime.compose import Catalog, load_task, task_json_schema
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.instruct import Critique, PlanRefused, PlanRequest, SceneObservation
from binomap_core.runtime.instruct.language_model import (
    MODEL_ENV,
    FlatForm,
    Generation,
    Grammar,
    LanguageModelPlanner,
    PlannerSettings,
    Prompt,
    build_prompt,
)
from binomap_core.runtime.instruct.language_model.containers import Array, Key, Object, Sequence
from binomap_core.runtime.instruct.language_model.scalars import Choice, Number
from binomap_core.runtime.instruct.observe import declared_observation

REPO = Path(__file__).resolve().parents[1]
TASKS = REPO / "examples" / "tasks"
SCENES = ("rearrangement_scene.yaml", "pre_grasping_scene.yaml", "mug_and_pitcher.yaml")
INSTRUCTIONS = (
    "flip all the bowls and stack them",
    "turn the basket over, then lift it with both hands",
    "set the mug upright and pour the pitcher into it",
)


def observe(scene: str) -> SceneObservation:
    """The scene file's objects as the ``sim`` backend reports them, without physics."""
    return declared_observation(TASKS / scene)


@pytest.fixture(scope="module")
def catalog() -> Catalog:
    return Catalog.build()


def request_for(
    catalog: Catalog, scene: str, instruction: str, task_dir: Path, options: dict[str, str] | None = None
) -> PlanRequest:
    return PlanRequest(instruction, observe(scene), catalog, task_json_schema(), task_dir, options or {})


def check_task(task: TaskFile, catalog: Catalog, observation: SceneObservation) -> None:
    """The task validates against the task file's JSON Schema and each step against its type's
    model; every step type is registered and every object named a perceived one."""
    jsonschema = pytest.importorskip("jsonschema")
    data = task.model_dump(mode="json", exclude_none=True)
    jsonschema.validate(data, task_json_schema())
    perceived = {o.name for o in observation.objects}
    for step in task.steps:
        kind = next(iter(step))
        assert kind in catalog.steps
        keys = catalog.steps.get(kind).model.model_validate(step)
        named = {getattr(keys, k, None) for k in ("object", "other", "onto", "into", "facing", kind)}
        named -= {None, *catalog.skills.names(), *catalog.predicates.names(), "home"}
        assert named <= perceived, (step, perceived)


# ---------------------------------------------------------------------------- grammar


def test_random_walks_through_the_flat_form_always_close_within_their_budget(catalog: Catalog) -> None:
    grammar = FlatForm.build(catalog, observe("rearrangement_scene.yaml"), max_steps=6).grammar
    alphabet = sorted(grammar.alphabet())
    rng = random.Random(7)
    for _ in range(40):
        budget, state, text = rng.randint(grammar.rest(grammar.start()), 300), grammar.start(), ""
        while not grammar.done(state):
            options = [(c, s) for c in alphabet if (s := grammar.feed(state, c)) is not None]
            options = [(c, s) for c, s in options if grammar.rest(s) < budget - len(text)]
            ch, state = rng.choice(options)
            text += ch
        assert len(text) <= budget and grammar.accepts(text)
        assert 1 <= len(json.loads(text)["steps"]) <= 6


def _shortest_ending(grammar: Grammar, state: Any) -> int:
    """The fewest characters that complete the document from ``state``, by breadth-first search."""
    frontier, seen, depth = {state}, {state}, 0
    while not any(grammar.done(s) for s in frontier):
        frontier = {
            t for s in frontier for c in grammar.alphabet() if (t := grammar.feed(s, c)) is not None
        } - seen
        seen |= frontier
        depth += 1
    return depth


def test_the_distance_to_the_end_is_exact_on_every_state_of_random_walks() -> None:
    point = Key("p", Sequence((Number(-1.5, 2.0, 1), Number(10, 12, 0))), required=True)
    fraction = Key("s", Number(0.2, 0.3, 2, strict_min=True), required=True)
    item = Object(
        {"p": (point, Key("q", Choice(("x", "yy", True)))), "r": (Key("r", Choice(("z",)), True), fraction)}
    )
    grammar = Grammar(Object({"a": (Key("a", Array(item, 2, 4), True), Key("b", Choice((False,))))}))
    alphabet = sorted(grammar.alphabet())
    rng = random.Random(1)
    for _ in range(6):
        state = grammar.start()
        while not grammar.done(state):
            assert grammar.rest(state) == _shortest_ending(grammar, state), state
            state = rng.choice([t for c in alphabet if (t := grammar.feed(state, c)) is not None])


@pytest.mark.parametrize(
    ("number", "good", "bad", "prefix_only"),
    [
        (
            Number(0.0, 0.4, 3, strict_min=True),
            ["0.001", "0.4", "0.35"],
            ["0", "0.000", "0.401", "1"],
            ["0.", "0.0"],
        ),
        (Number(0, 100, 0), ["0", "7", "100"], ["101", "-1", "07", "1.5"], []),
        (Number(-360.0, 360.0, 3), ["-360", "-0.5", "359.999"], ["-360.001", "361", "1e3"], ["-", "-36."]),
    ],
)
def test_numbers_accept_exactly_their_range_and_digits(
    number: Number, good: list[str], bad: list[str], prefix_only: list[str]
) -> None:
    grammar = Grammar(number)
    for text in good:
        assert grammar.accepts(text), text
    for text in bad:
        assert not grammar.accepts(text), text
    for text in prefix_only:
        state = grammar.advance(grammar.start(), text)
        assert state is not None and not grammar.done(state) and grammar.rest(state) >= 1, text


def test_the_flat_form_offers_the_flat_step_types_over_perceived_names(catalog: Catalog) -> None:
    form = FlatForm.build(catalog, observe("rearrangement_scene.yaml"), max_steps=4)
    assert set(form.step.variants) == {
        "check",
        "disturb",
        "grasp",
        "lift",
        "move",
        "place",
        "pour",
        "release",
        "skill",
    }
    assert form.vocabularies["OBJECT"] == ("bowl_small", "bowl_large", "bowl_base")
    assert form.vocabularies["SKILL"] == ("pivoting",)  # the only skill with a task pair for a bowl
    skill = [k.name for k in form.step.variants["skill"]]
    assert skill == ["skill", "object", "retry"]  # the primitive is the expansion's
    assert form.grammar.accepts('{"steps":[{"skill":"pivoting","object":"bowl_small","retry":2}]}')
    assert not form.grammar.accepts('{"steps":[{"skill":"pivoting","object":"basket"}]}')
    assert not form.grammar.accepts('{"steps":[{"skill":"poking","object":"bowl_small"}]}')
    assert not form.grammar.accepts('{"steps":[{"object":"bowl_small","skill":"pivoting"}]}')


def test_nothing_perceived_is_refused(catalog: Catalog, tmp_path: Path) -> None:
    empty = SceneObservation(TASKS / "two_bowls.yaml", "dual_panda", "geometric", ())
    with pytest.raises(PlanRefused, match="found no objects"):
        FlatForm.build(catalog, empty, max_steps=4)


# ---------------------------------------------------------------------------- options and loading


def test_options_are_checked_and_the_model_folder_is_required(
    catalog: Catalog, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(ConfigError, match=r"unknown option 'modle'.*did you mean 'model'"):
        PlannerSettings.from_options({"modle": "x"})
    with pytest.raises(ConfigError, match="max_tokens"):
        PlannerSettings.from_options({"max_tokens": "many"})
    monkeypatch.delenv(MODEL_ENV, raising=False)
    request = request_for(catalog, "two_bowls.yaml", "flip the bowls", tmp_path)
    with pytest.raises(ConfigError, match=MODEL_ENV):
        LanguageModelPlanner().propose(request)
    monkeypatch.setenv(MODEL_ENV, str(tmp_path / "from-env"))
    assert PlannerSettings.from_options({}).model == tmp_path / "from-env"


def test_the_planner_is_listed_without_importing_torch() -> None:
    code = (
        "import sys; from binomap_core import plugins; "
        "assert 'transformers' in plugins.registry('task_planner'); "
        "assert 'torch' not in sys.modules and 'transformers' not in sys.modules, 'torch imported'"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


def test_without_torch_the_error_names_the_extra(
    catalog: Catalog, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delitem(
        sys.modules, "binomap_core.runtime.instruct.language_model.local_model", raising=False
    )
    monkeypatch.setitem(sys.modules, "torch", None)
    request = request_for(catalog, "two_bowls.yaml", "flip the bowls", tmp_path, {"model": str(tmp_path)})
    with pytest.raises(ModelMissingError, match=r"pip install -e '\.\[vlm\]'"):
        LanguageModelPlanner().propose(request)


# ---------------------------------------------------------------------------- a tiny model


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The tiny random GPT-2 with its byte-level BPE tokenizer, built offline
    (:func:`~binomap_core.runtime.instruct.language_model.tiny.build_tiny_model`). Torch runs on one
    thread meanwhile (the machine is shared)."""
    torch = pytest.importorskip("torch")
    pytest.importorskip("transformers")
    pytest.importorskip("tokenizers")
    from binomap_core.runtime.instruct.language_model.tiny import build_tiny_model

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield build_tiny_model(tmp_path_factory.mktemp("tiny_model"))
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def planner() -> LanguageModelPlanner:
    """One planner for the module's tests, so the model loads once."""
    return LanguageModelPlanner()


@pytest.mark.parametrize(("scene", "instruction"), list(zip(SCENES, INSTRUCTIONS, strict=True)))
@pytest.mark.parametrize(
    "options", [{}, {"temperature": "1.0", "seed": "1"}, {"temperature": "1.5", "seed": "2"}]
)
def test_constrained_decoding_with_a_random_model_yields_a_valid_task(
    planner: LanguageModelPlanner,
    tiny_model: Path,
    catalog: Catalog,
    tmp_path: Path,
    scene: str,
    instruction: str,
    options: dict[str, str],
) -> None:
    request = request_for(catalog, scene, instruction, tmp_path, {"model": str(tiny_model), **options})
    task = planner.propose(request)
    check_task(task, catalog, request.observation)
    assert (tmp_path / task.scene).resolve() == (TASKS / scene).resolve()


def test_a_small_token_budget_still_closes_the_output(
    planner: LanguageModelPlanner, tiny_model: Path, catalog: Catalog, tmp_path: Path
) -> None:
    options = {"model": str(tiny_model), "temperature": "2.0", "seed": "5", "max_tokens": "40"}
    request = request_for(catalog, "rearrangement_scene.yaml", INSTRUCTIONS[0], tmp_path, options)
    settings = PlannerSettings.from_options(options)
    form = FlatForm.build(catalog, request.observation, settings.max_steps)
    generation = planner.generator(settings).generate(build_prompt(request, form), form.grammar, settings)
    assert generation.tokens <= 40 and form.grammar.accepts(generation.text)


def test_the_prompt_goes_through_a_chat_template_when_the_tokenizer_has_one(
    planner: LanguageModelPlanner, tiny_model: Path
) -> None:
    from binomap_core.runtime.instruct.language_model.local_model import ANSWER_CUE, LocalModel

    model = LocalModel.load(tiny_model)
    plain = model.tokenizer.decode(model.inputs(Prompt("flip the bowls"))["input_ids"][0])
    assert plain == "flip the bowls" + ANSWER_CUE
    model.tokenizer.chat_template = "{% for m in messages %}USER: {{ m['content'] }}\n{% endfor %}ASSISTANT: "
    chat = model.tokenizer.decode(model.inputs(Prompt("flip the bowls"))["input_ids"][0])
    assert chat == "USER: flip the bowls\nASSISTANT: "


def test_a_prompt_and_budget_beyond_the_models_context_are_refused(
    planner: LanguageModelPlanner, tiny_model: Path, catalog: Catalog, tmp_path: Path
) -> None:
    options = {"model": str(tiny_model), "max_tokens": "4000"}  # the tiny model takes 4096 tokens
    request = request_for(catalog, "two_bowls.yaml", "flip the bowls", tmp_path, options)
    with pytest.raises(ConfigError, match=r"the prompt is \d+ tokens and max_tokens 4000.*at most 4096"):
        planner.propose(request)


def test_a_folder_without_a_model_is_one_clear_error(
    planner: LanguageModelPlanner, tiny_model: Path, catalog: Catalog, tmp_path: Path
) -> None:
    request = request_for(
        catalog, "two_bowls.yaml", "flip the bowls", tmp_path, {"model": str(tmp_path / "none")}
    )
    with pytest.raises(ModelMissingError, match=r"has no config\.json"):
        planner.propose(request)
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "config.json").write_text('{"model_type": "gpt2"}')
    request = request_for(
        catalog, "two_bowls.yaml", "flip the bowls", tmp_path, {"model": str(tmp_path / "broken")}
    )
    with pytest.raises(ModelMissingError, match="cannot load a model from"):
        planner.propose(request)


VLM_CHAT = (
    "{% for m in messages %}USER: {% for c in m['content'] %}{% if c['type'] == 'image' %}<image>"
    "{% else %}{{ c['text'] }}{% endif %}{% endfor %}\n{% endfor %}{% if add_generation_prompt %}ASSISTANT: {% endif %}"
)
"""A chat template for the tiny vision-language model: the image's place, then the text."""


@pytest.fixture(scope="module")
def tiny_vlm(tiny_model: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 1-layer LLaVA (a CLIP vision tower on 32 px images and a Llama text model, random weights)
    with its processor, saved with ``save_pretrained``; the tokenizer is the tiny model's plus an
    image token."""
    import torch
    import transformers

    tokenizer = transformers.PreTrainedTokenizerFast.from_pretrained(tiny_model)
    tokenizer.add_special_tokens({"additional_special_tokens": ["<image>"]})
    tokenizer.image_token = "<image>"
    image_token = tokenizer.convert_tokens_to_ids("<image>")
    processor = transformers.LlavaProcessor(
        image_processor=transformers.CLIPImageProcessorPil(
            size={"shortest_edge": 32}, crop_size={"height": 32, "width": 32}
        ),
        tokenizer=tokenizer,
        patch_size=8,
        vision_feature_select_strategy="default",
        num_additional_image_tokens=1,  # CLIP's class token, which the default strategy drops
        chat_template=VLM_CHAT,
    )
    small = {"hidden_size": 32, "intermediate_size": 64, "num_hidden_layers": 1, "num_attention_heads": 2}
    config = transformers.LlavaConfig(
        vision_config=transformers.CLIPVisionConfig(**small, image_size=32, patch_size=8, projection_dim=32),
        text_config=transformers.LlamaConfig(
            **small, num_key_value_heads=2, vocab_size=len(tokenizer), max_position_embeddings=4096
        ),
        image_token_index=image_token,
        vision_feature_layer=-1,
    )
    torch.manual_seed(0)
    folder = tmp_path_factory.mktemp("tiny_vlm")
    transformers.LlavaForConditionalGeneration(config).save_pretrained(folder)
    processor.save_pretrained(folder)
    return folder


def test_a_vision_language_model_is_given_the_image_and_still_writes_a_valid_task(
    planner: LanguageModelPlanner, tiny_vlm: Path, catalog: Catalog, tmp_path: Path
) -> None:
    from binomap_core.runtime.instruct.language_model.local_model import LocalModel

    image = np.random.default_rng(0).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    observation = dataclasses.replace(observe("rearrangement_scene.yaml"), image=image)
    request = PlanRequest(
        INSTRUCTIONS[0], observation, catalog, task_json_schema(), tmp_path, {"model": str(tiny_vlm)}
    )
    model = planner.generator(PlannerSettings.from_options(request.options))
    assert isinstance(model, LocalModel) and model.takes_images
    inputs = model.inputs(Prompt("flip the bowls", image))
    assert inputs["pixel_values"].shape == (1, 3, 32, 32)
    assert "pixel_values" not in model.inputs(Prompt("flip the bowls"))
    check_task(planner.propose(request), catalog, observation)


# ---------------------------------------------------------------------------- repair


class ScriptedModel:
    """A stand-in for a model: the first output lifts the basket before grasping it; given a
    critique, the second turns it face up, grasps it with both arms and lifts it."""

    WRONG = '{"steps":[{"lift":"basket"}]}'
    RIGHT = '{"steps":[{"skill":"wrapping","object":"basket"},{"grasp":"basket","arms":"both"},{"lift":"basket","height_m":0.1}]}'

    def __init__(self) -> None:
        self.prompts: list[str] = []

    def generate(self, prompt: Prompt, grammar: Grammar, settings: PlannerSettings) -> Generation:
        self.prompts.append(prompt.text)
        text = self.RIGHT if "Its errors:" in prompt.text else self.WRONG
        return Generation(text, len(text), 0.0)


def load_errors(task: TaskFile, folder: Path) -> tuple[str, ...]:
    """What loading the task written in ``folder`` reports (none: it loads)."""
    path = folder / "task.yaml"
    path.write_text(yaml.safe_dump(task.model_dump(mode="json", exclude_none=True), sort_keys=False))
    try:
        load_task(path, require_primitives=False)
    except InputError as err:
        return (str(err),)
    return ()


def test_a_critique_goes_into_the_prompt_and_the_repair_is_taken(catalog: Catalog, tmp_path: Path) -> None:
    model = ScriptedModel()
    planner = LanguageModelPlanner(generator=model)
    request = request_for(catalog, "pre_grasping_scene.yaml", "grasp the basket and lift it", tmp_path)
    first = planner.propose(request)
    errors = load_errors(first, tmp_path)
    assert errors and "grasp" in errors[0]
    critique = Critique(first.model_dump(mode="json", exclude_none=True), errors)
    second = planner.propose(request, [critique])
    assert load_errors(second, tmp_path) == ()
    assert [next(iter(s)) for s in second.steps] == ["skill", "grasp", "lift"]
    assert second.steps[0]["primitive"].endswith("/{robot}/wrapping-basket.json")
    assert errors[0] in model.prompts[1] and '{"lift":"basket"}' in model.prompts[1]
    assert "Its errors:" not in model.prompts[0]


def test_an_output_outside_the_flat_form_is_refused(catalog: Catalog, tmp_path: Path) -> None:
    class Stray(ScriptedModel):
        WRONG = '{"steps":[{"lift":"the basket"}]}'

    request = request_for(catalog, "pre_grasping_scene.yaml", "lift the basket", tmp_path)
    with pytest.raises(PlanRefused, match="not a whole task of the flat form"):
        LanguageModelPlanner(generator=Stray()).propose(request)
