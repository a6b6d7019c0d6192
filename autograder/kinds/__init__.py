"""The test kinds: what a kind must provide (:class:`TestKind`) and the one list of kinds
(:data:`REGISTRY`).

A kind is a module of ``autograder/kinds/`` (or an object a module exposes as ``KIND``)
with the functions of :class:`TestKind`. The engine never imports a kind's module
itself: discovery, grading, the worker, hidden tests and the instructor's tools all ask
:func:`get`, which fills in the defaults of the optional functions. Several kinds may
share one module (an alias: ``async_value_iteration`` is ``value_iteration`` with another
agent class); the test file's ``agent.class`` tells them apart.

The ``kind`` enum of ``test_cases/schema/test.json`` and the list in
``docs/instructors.md`` are checked against :data:`REGISTRY` by the framework's tests.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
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


@dataclass(frozen=True)
class Entry:
    name: str
    module: str  # under autograder.kinds
    summary: str  # one line, for the docs


REGISTRY: tuple[Entry, ...] = (
    Entry("value_iteration", "value_iteration", "batch value iteration, checkpoints"),
    Entry("async_value_iteration", "value_iteration", "cyclic value iteration"),
    Entry("prioritized_sweeping", "prioritized_sweeping", "prioritized sweeping"),
    Entry("q_learning_replay", "q_learning_replay", "Q-learning fed recorded transitions"),
    Entry("epsilon_greedy", "epsilon_greedy", "getAction's exploration, counted"),
    Entry("q_learning_live", "q_learning_live", "Q-learning that acts, then a greedy walk"),
    Entry("analysis_policy", "analysis_policy", "analysis.py's parameters"),
    Entry("approximate_q_replay", "q_learning_replay", "approximate Q-learning replayed"),
    Entry("model_based", "model_based", "model-based learning from episodes"),
    Entry("direct_evaluation", "direct_evaluation", "direct evaluation from episodes"),
    Entry("td_learning", "td_learning", "TD value learning from episodes"),
    Entry("crawler_replay", "q_learning_replay", "Q-learning on recorded crawler moves"),
    Entry("crawler_live", "crawler_live", "Q-learning on the simulated crawler"),
    Entry("pacman_live", "pacman_live", "Pac-Man: train, then test games replayed and won"),
    Entry("pacman_replay", "pacman_replay", "Pac-Man: approximate Q-learning replayed"),
)

KINDS: tuple[str, ...] = tuple(entry.name for entry in REGISTRY)
_BY_NAME = {entry.name: entry for entry in REGISTRY}
_loaded: dict[str, TestKind] = {}


def module_names() -> tuple[str, ...]:
    """The modules that define the kinds (each once), for a worker to import early."""
    return tuple(dict.fromkeys(f"{__name__}.{entry.module}" for entry in REGISTRY))


def get(kind: str) -> TestKind:
    """The kind named ``kind``, its optional functions filled in; KeyError if unknown."""
    if kind not in _loaded:
        entry = _BY_NAME[kind]  # KeyError for an unknown kind
        module = importlib.import_module(f"{__name__}.{entry.module}")
        _loaded[kind] = _Kind(entry.name, getattr(module, "KIND", module))
    return _loaded[kind]


def run_work(kind: str, payload: dict, ctx) -> dict:
    """In the worker: the kind's ``work`` on ``payload``, Python's ``random`` seeded first
    (with 0; kinds that take a seed seed again), so that every draw agent code makes
    while the grader asks is the same on every run."""
    import random

    random.seed(0)
    return get(kind).work(payload, ctx)


class _Kind:
    """A kind's module (or its ``KIND`` object) with the defaults of :class:`TestKind`."""

    def __init__(self, name: str, source):
        self.name = name
        self.source = source
        for function in ("check", "payload", "work", "grade"):
            if not callable(getattr(source, function, None)):
                raise TypeError(f"the kind {name} defines no {function}()")

    def __getattr__(self, attribute: str):
        found = getattr(self.source, attribute, None)
        if found is not None:
            return found
        default = getattr(_Defaults, attribute, None)
        if default is None:
            raise AttributeError(attribute)
        return default.__get__(self) if callable(default) else default

    def __repr__(self) -> str:
        return f"<test kind {self.name}>"


class _Defaults:
    """The optional parts of :class:`TestKind`, for a kind that leaves them out."""

    def answer_schema(self) -> dict:
        return {"type": "object"}

    def skeleton(self, data: dict) -> dict:
        return dict(data)

    def from_spec(self, spec: dict) -> dict:
        return dict(spec)

    def generate(self, data: dict, run) -> dict:
        from autograder.grading import reference_outcome

        outcome = reference_outcome(self, data, run)
        if not outcome.passed:
            raise ValueError(f"the reference does not pass this test: {outcome.message}")
        return data

    def exception_hint(self, error: dict) -> str:
        return ""

    def mistakes_caught(self, data: dict) -> dict:
        return {}
