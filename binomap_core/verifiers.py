"""Contact verifiers: judge one candidate primitive during the contact adjustment (Eq. 4)."""

from __future__ import annotations

import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TextIO

from binomap_core.errors import BinomapError
from binomap_core.models import BimanualPrimitive


@dataclass(frozen=True)
class Verdict:
    """The outcome of one verification: ``success`` and a human-readable ``reason``."""

    success: bool
    reason: str = ""


@dataclass(frozen=True)
class VerificationContext:
    """What a verifier needs besides the candidate.

    Fields:
        task_pair: the registered task pair whose success predicate applies.
        robot: the robot embodiment name.
        iteration: k of Eq. 4 (1-based).
        distance_m: the target contact distance d_k [m].
        seed: seed of any random choice.
        options: verifier-specific settings (serialisable).
    """

    task_pair: str
    robot: str
    iteration: int
    distance_m: float
    seed: int = 0
    options: dict[str, float | int | str | bool] = field(default_factory=dict)


class ContactVerifier(ABC):
    """Base class of a contact verifier plugin (hook ``binomap_contact_verifiers``)."""

    name: str = ""

    @abstractmethod
    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        """Judge ``candidate``; return the verdict."""


class ManualVerifier(ContactVerifier):
    """Asks an operator ``y``/``n`` after the candidate ran on a real robot."""

    name = "manual"

    def __init__(self, stdin: TextIO | None = None, stdout: TextIO | None = None) -> None:
        self._stdin = stdin
        self._stdout = stdout

    def verify(self, candidate: BimanualPrimitive, context: VerificationContext) -> Verdict:
        """Print the candidate's iteration and distance, then read the operator's answer.

        Raises:
            BinomapError: standard input is closed (no operator to ask).
        """
        stdin = self._stdin or sys.stdin
        stdout = self._stdout or sys.stdout
        prompt = (
            f"[{context.task_pair}] iteration {context.iteration}, d = {context.distance_m * 1000:.2f} mm on "
            f"{context.robot}: did the {candidate.skill} succeed? [y/n] "
        )
        while True:
            stdout.write(prompt)
            stdout.flush()
            answer = stdin.readline()
            if not answer:
                raise BinomapError("manual verifier: standard input closed before the operator answered")
            answer = answer.strip().lower()
            if answer in {"y", "yes"}:
                return Verdict(True, "operator: success")
            if answer in {"n", "no"}:
                return Verdict(False, "operator: failure")
