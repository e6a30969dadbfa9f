"""The built-in manual verifier."""

from __future__ import annotations

import io

import pytest

from binomap_core.errors import BinomapError
from binomap_core.models import BimanualPrimitive
from binomap_core.models.outcome import Outcome
from binomap_core.verifiers import ManualVerifier, VerificationContext

CONTEXT = VerificationContext(task_pair="pivoting_bowl", robot="dual_panda", iteration=2, distance_m=0.00425)


@pytest.mark.parametrize(("answers", "success"), [("y\n", True), ("maybe\nno\n", False), ("YES\n", True)])
def test_manual_verifier_reads_the_operator(
    primitive: BimanualPrimitive, answers: str, success: bool
) -> None:
    out = io.StringIO()
    verdict = ManualVerifier(io.StringIO(answers), out).verify(primitive, CONTEXT)
    assert verdict.success is success
    assert verdict.outcome is (Outcome.SUCCESS if success else Outcome.OPERATOR_REJECTED)
    assert "iteration 2" in out.getvalue() and "4.25 mm" in out.getvalue()


def test_manual_verifier_without_operator(primitive: BimanualPrimitive) -> None:
    with pytest.raises(BinomapError, match="standard input closed"):
        ManualVerifier(io.StringIO(""), io.StringIO()).verify(primitive, CONTEXT)
