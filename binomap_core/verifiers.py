"""Contact verifiers: judge one candidate primitive during the contact adjustment (Eq. 4)."""

from __future__ import annotations

import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TextIO

from binomap_core.errors import BinomapError
from binomap_core.models import BimanualPrimitive
from binomap_core.models.outcome import NO_EVIDENCE, Evidence, Outcome


@dataclass(frozen=True, init=False)
class Verdict:
    """A judgement: ``success``, a human-readable ``reason``, the typed ``outcome`` and its
    ``evidence``.

    Args:
        success: whether the candidate or the settled state passed.
        reason: the judgement in words, for people ("" is fine on success).
        outcome: the typed outcome; without it, :attr:`Outcome.SUCCESS` on success and
            :attr:`Outcome.GOAL_MISSED` otherwise (a goal or verifier that names no finer one).
        evidence: the measured values behind the outcome.

    Raises:
        ValueError: ``outcome`` contradicts ``success``.
    """

    success: bool
    reason: str
    outcome: Outcome
    evidence: Evidence

    def __init__(
        self,
        success: bool,
        reason: str = "",
        outcome: Outcome | None = None,
        evidence: Evidence = NO_EVIDENCE,
    ) -> None:
        if outcome is None:
            outcome = Outcome.SUCCESS if success else Outcome.GOAL_MISSED
        if outcome.success != success:
            raise ValueError(f"a verdict with success={success} cannot have the outcome '{outcome}'")
        object.__setattr__(self, "success", success)
        object.__setattr__(self, "reason", reason)
        object.__setattr__(self, "outcome", outcome)
        object.__setattr__(self, "evidence", evidence)

    @classmethod
    def failed(cls, outcome: Outcome, reason: str, evidence: Evidence = NO_EVIDENCE) -> Verdict:
        """A failure with its ``outcome``, the ``reason`` in words and the ``evidence``."""
        return cls(False, reason, outcome, evidence)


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
                return Verdict.failed(Outcome.OPERATOR_REJECTED, "operator: failure")
