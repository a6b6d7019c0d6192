"""The reference agents at work: what ``generate``, ``verify`` and the hidden tests compute
expectations with. They run in a worker process, exactly as students' code does."""

from __future__ import annotations

import json
import re
from contextlib import contextmanager
from typing import TYPE_CHECKING

from autograder.errors import GraderError

if TYPE_CHECKING:
    from autograder.results import Outcome

REFERENCE_TIMEOUT_S = 600.0  # the reference is trusted: this only bounds a broken set-up
_NO_MODULE = re.compile(r"ModuleNotFoundError: No module named '([A-Za-z0-9_]+)")


class ReferenceRunner:
    """Runs kinds' payloads with the reference agents, in a worker like any agent code."""

    def __init__(self, reference_dir: str):
        from autograder.sandbox.grader import Worker

        self.worker = Worker(reference_dir)
        self.where = ""
        self.cpu_s = 0.0  # CPU time the reference's worker spent on requests so far
        self._kinds_run: set = set()  # a kind's first request also pays for its imports
        self._recorded: dict | None = None  # request -> (response, cpu_s), while recording

    def __call__(self, kind: str):
        def run(payload):
            response = self.call({"kind": kind, "payload": payload})
            if not response["ok"]:
                message = str(response["error"].get("message"))
                raise GraderError(
                    _set_up_problem(message) or f"the reference failed: {message}", self.where
                )
            return response["result"]

        return run

    def call(self, request: dict) -> dict:
        """The worker's response to ``request``; its CPU time is added to ``cpu_s``."""
        recorded = self._recorded
        key = json.dumps(request, sort_keys=True) if recorded is not None else ""
        if recorded is not None and key in recorded:
            text, cost = recorded.pop(key)
            self.cpu_s += cost
            return json.loads(text)
        response = self.worker.call(request, timeout=REFERENCE_TIMEOUT_S)
        cost = response.get("cpu_s")
        if isinstance(cost, float) and cost >= 0:
            self.cpu_s += cost
            warm = request.get("kind") in self._kinds_run
            if recorded is not None and response.get("ok") and warm:
                recorded[key] = (json.dumps(response), cost)
        self._kinds_run.add(request.get("kind"))
        return response

    @contextmanager
    def recording(self):
        """Within it, a request asked a second time is answered as the worker answered it
        the first time, at the CPU time it cost then (the same work, not done twice; a
        third time runs again, so that generate's least of two runs is of two runs),
        unless the first was its kind's first request (which also paid for the kind's
        imports: it runs again, as it did before there was this record)."""
        self._recorded = {}
        try:
            yield
        finally:
            self._recorded = None

    def grading_cost(self, test) -> tuple[float, Outcome]:
        """``(CPU seconds, outcome)`` of grading ``test`` (a TestCase) with the reference,
        as a student's submission is graded: what a test's time limit is sized by."""
        from autograder import kinds
        from autograder.grading import reference_outcome

        before = self.cpu_s
        outcome = reference_outcome(kinds.get(test.kind), test.data, self(test.kind))
        return self.cpu_s - before, outcome

    def close(self):
        self.worker.close()


def _set_up_problem(message: str) -> str | None:
    """What to say when the reference failed only because a dependency is missing."""
    from environments.bootstrap import RUNTIME

    found = _NO_MODULE.search(message)
    if found and found.group(1) in RUNTIME:
        return (
            f"{found.group(1)} cannot be imported by the grader's worker ({message}): the "
            "set-up is incomplete, the reference is not at fault; 'python -m pip install -e .' "
            "installs it"
        )
    return None
