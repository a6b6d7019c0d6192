"""The contract of a test kind (:class:`TestKind`), in a module of its own: the engine
reads kinds through :func:`autograder.kinds.get`, and only the type checker and the
framework's tests need this class, whose import of :mod:`typing` would cost every
grade's start (``from autograder.kinds import TestKind`` still works)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:  # pragma: no cover - types only
    from autograder.discovery import TestCase
    from autograder.grading import Session
    from autograder.results import Outcome
    from autograder.sandbox.child import Context

    Run = Any  # run(payload) -> the reference's answer (generation only)


@runtime_checkable
class TestKind(Protocol):
    """What every kind provides. Grader-side functions never see agent code; ``work`` is
    the only one that runs in the worker, and it never sees an expected value."""

    def answer_schema(self) -> dict:
        """The JSON Schema of ``work``'s answer (the subset :mod:`autograder.schema`
        reads). The session checks every answer against it before ``grade`` reads one:
        agent code can rewrite anything in the worker, so an answer is a claim to check,
        never a fact. Built when called (the worker never holds it). Default: any object."""

    def check(self, data: dict, where: str) -> None:
        """Semantic checks of a test file beyond its schema (a state of the grid, a count
        within the transitions); raise :class:`autograder.errors.GraderError` naming
        ``where`` and the field. In the grader, when the file is loaded."""

    def payload(self, data: dict) -> dict:
        """The inputs ``work`` needs: the test's data without its expectations."""

    def work(self, payload: dict, ctx: Context) -> dict:
        """In the worker only: load agent code with ``ctx``, run it on ``payload`` and
        return plain JSON (numbers through :func:`autograder.protocol.encode_number`).
        What it raises becomes the test's failure message."""

    def grade(self, test: TestCase, session: Session) -> Outcome:
        """In the grader: ``session.run(test, payload)`` returns the checked answer (or
        raises :class:`autograder.grading.AgentFailed`, which the engine turns into the
        failed outcome); compare it item by item with the test's expectations. Every
        expected item must be in the answer; a missing one fails the test by name."""

    def skeleton(self, data: dict) -> dict:
        """The test's inputs without what ``generate`` computes. Default: a copy."""

    def from_spec(self, spec: dict) -> dict:
        """A test's data from a generator spec (recording transitions, plain checkpoint
        counts). Default: a copy."""

    def generate(self, data: dict, run: Run) -> dict:
        """Fill in the expectations of a skeleton from the reference's answers
        (``run(payload)``); raise ValueError when the inputs do not make a good test.
        Default: the expectations are part of the spec; the reference must pass."""

    def exception_hint(self, error: dict) -> str:
        """A hint for the agent's error (``error["message"]``), or "". Default: ""."""

    def mistakes_caught(self, data: dict) -> dict:
        """``{mistake: caught}``: the known mistakes the kind's hints name, and whether
        this test tells each from the right answer (for ``verify``). Default: {}."""
