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

from autograder.records import record

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:  # pragma: no cover - types only
    from autograder.kinds._contract import TestKind


def __getattr__(name: str):
    """``TestKind`` from :mod:`autograder.kinds._contract`, imported when asked for."""
    if name == "TestKind":
        from autograder.kinds._contract import TestKind

        return TestKind
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@record(frozen=True)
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
