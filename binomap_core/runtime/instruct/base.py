"""The task planner plugin kind: an instruction in words and the scene as perceived go in, a task
file (the composer's :class:`~binomap_core.runtime.compose.keys.TaskFile`) comes out.

A planner only proposes. ``binomap plan`` validates what it proposes against the task schema,
checks it semantically (every name registered, every object perceived) and dry-runs it before the
task is written; failed checks go back to the planner as :class:`Critique` s for a bounded number
of repairs. A planner registers through the ``binomap_task_planners`` hook (kind
``task_planner``); ``docs/planners.md`` shows how to write one.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from binomap_core.errors import InputError
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import TaskFile

PRIMITIVES_DIR = Path("out") / "primitives"
"""Where the examples keep learned primitives, under the working directory:
``out/primitives/ROBOT/PAIR.json``, which ``binomap run`` learns on first use."""


@dataclass(frozen=True)
class ObservedObject:
    """One object as perception found it.

    Fields:
        name: the name a task uses for it. With the ``sim`` backend, the scene object's name; with
            another backend, the name perception gave what it found.
        category: the registered object category it was recognised as.
        state: the pose class judged from its settled pose (``upright``, ``inverted``,
            ``toppled``, ...; the scene's ``ObjectState`` names).
        position_xy_m: where it is on the table, in the scene's coordinates (as the scene's
            ``position_xy_m``) [m]: with the ``sim`` backend its body origin (the middle of its
            footprint when it stands upright, where the scene places it); with another backend
            the middle of the found cloud's extent.
        extent_m: its axis-aligned extent along the scene's x, y and z [m].
        size: the category instance it matches (``small``, ``base``, ``large``), if known.
        colour: a colour word for it (``red``), if known.
        scene_name: the scene object it stands for, which is what a task names (the composer
            resolves a task's object names against its scene): with the ``sim`` backend, the
            same as ``name``; with another one, the scene object it was matched to, ``None`` if
            none.
    """

    name: str
    category: str
    state: str
    position_xy_m: tuple[float, float]
    extent_m: tuple[float, float, float]
    size: str | None = None
    colour: str | None = None
    scene_name: str | None = None

    @property
    def task_name(self) -> str:
        """The name a task gives it: :attr:`scene_name`, else :attr:`name`."""
        return self.name if self.scene_name is None else self.scene_name

    @property
    def width_m(self) -> float:
        """Its larger horizontal extent [m]: the measure by which objects of a category are
        ranked by size and by which one fits into another."""
        return max(self.extent_m[0], self.extent_m[1])


@dataclass(frozen=True)
class SceneObservation:
    """The scene as a planner sees it.

    Fields:
        scene_path: the scene file the task will name.
        robot: the robot the task runs on.
        backend: the perception backend that found the objects (``sim``, ``geometric``, ``vlm``).
        objects: what it found, in the scene's order.
        image: the scene camera's RGB image, (H, W, 3) uint8, for planners that take images;
            ``None`` when the scene has no camera.
    """

    scene_path: Path
    robot: str
    backend: str
    objects: tuple[ObservedObject, ...]
    image: np.ndarray | None = field(default=None, compare=False)

    def named(self, name: str) -> ObservedObject | None:
        """The object called ``name``, if perception found one."""
        return next((o for o in self.objects if o.name == name), None)


@dataclass(frozen=True)
class PlanRequest:
    """What a planner is asked.

    Fields:
        instruction: the person's words, as typed.
        observation: the scene as perceived.
        catalog: the registered skills, step types, predicates, task pairs, object categories,
            perception backends and grasp generators a task may name.
        schema: the task file's JSON Schema (:func:`~binomap_core.runtime.compose.task_json_schema`).
        task_dir: the folder the task file will be written to; the task's relative paths (its
            ``scene``, a skill's ``primitive``) are relative to it.
        options: the planner's own settings (``--planner-option KEY=VALUE``, such as a model
            folder); a planner raises ``ConfigError`` for a key it does not know.
        primitives_dir: the folder of learned primitives, ``ROBOT/PAIR.json`` inside it
            (default :data:`PRIMITIVES_DIR`, relative to the working directory).
    """

    instruction: str
    observation: SceneObservation
    catalog: Catalog
    schema: dict[str, Any]
    task_dir: Path
    options: Mapping[str, str] = field(default_factory=dict)
    primitives_dir: Path = PRIMITIVES_DIR

    def relative(self, path: Path) -> str:
        """``path`` as the task file writes it: relative to :attr:`task_dir`, with ``/``."""
        return Path(os.path.relpath(Path(path).resolve(), self.task_dir.resolve())).as_posix()

    def primitive(self, pair: str) -> str:
        """The ``primitive`` a skill step of task pair ``pair`` names:
        ``PRIMITIVES/{robot}/PAIR.json`` relative to :attr:`task_dir`, ``{robot}`` standing for the
        task's robot (``../../out/primitives/{robot}/pivoting-bowl.json`` from ``examples/tasks``)."""
        return self.relative(self.primitives_dir / "{robot}" / f"{pair}.json")

    @property
    def scene(self) -> str:
        """The task's ``scene``: the observed scene file relative to :attr:`task_dir`."""
        return self.relative(self.observation.scene_path)


@dataclass(frozen=True)
class Critique:
    """Why an earlier proposal was turned down: the task it proposed (as a mapping, the form a
    person edits) and the errors its checks gave, one line each, in the order found."""

    task: dict[str, Any]
    errors: tuple[str, ...]


class Refusal(StrEnum):
    """Why an instruction was refused: a verb no skill or step knows, words that name nothing
    perceived, words that name more than one object where one is meant, or what no skill or step
    can do."""

    UNKNOWN_VERB = "unknown_verb"
    NOT_PERCEIVED = "not_perceived"
    AMBIGUOUS = "ambiguous"
    INFEASIBLE = "infeasible"


class PlanRefused(InputError):
    """An instruction the planner will not turn into a task: it names nothing perceived, uses a
    verb no skill or step knows, or asks for what cannot be done (``stack the ball on the mug``).
    The CLI prints the reason in one line and exits with code 2.

    Args:
        message: the reason, in words.
        kind: which kind of reason it is (default: infeasible).
    """

    def __init__(self, message: str, *, kind: Refusal = Refusal.INFEASIBLE) -> None:
        self.kind = kind
        super().__init__(message)


class TaskPlanner(ABC):
    """A task planner: a plugin kind registered through the ``binomap_task_planners`` hook (kind
    ``task_planner``). The built-in ``grammar`` needs no model; a language model plugs in the same
    way, by implementing :meth:`propose`.

    Attributes:
        name: the registry name (``--planner``).
        description: one line for people.
        override: replace a registration of the same name on purpose.
    """

    name: str
    description: str = ""
    override: bool = False

    @abstractmethod
    def propose(self, request: PlanRequest, critiques: Sequence[Critique] = ()) -> TaskFile:
        """A task for ``request.instruction`` in ``request.observation``'s scene.

        ``critiques`` are the earlier proposals for the same request that failed their checks,
        oldest first (empty on the first call); a planner that cannot learn from them may
        propose the same task again, and the repairs then end at their limit.

        Raises:
            PlanRefused: the instruction cannot become a task, with the reason.
        """
