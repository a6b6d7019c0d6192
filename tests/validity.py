"""Grading many agent folders in one process, for the validity suite (tests/test_validity.py).

A grading run starts a worker process for its submission (about half a second, plus the
grader's own start), and the validity suite grades about a hundred variants. Here a
kind's ``work`` runs in this process instead (the variants are our own code, made from
the reference), its answer makes the JSON round trip it would make through the pipe, and
the kinds' own ``grade`` and the grader's scoring (``grading.grade_question``) decide.
What the worker adds (limits, isolation, the channel) is tested in the other modules.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import os
import random
import shutil

import numpy

from autograder import discovery, grading, kinds
from autograder.paths import TEST_DIR

from .fixtures.variants import REFERENCE, family, variant

# Which questions each agent file is graded by (directly or through a class it defines).
QUESTIONS_OF = {
    "valueIterationAgents.py": ("q1", "q2", "q3", "q4", "q5", "q11"),
    "analysis.py": ("q2", "q3", "q8"),
    "qlearningAgents.py": ("q6", "q7", "q8", "q9", "q10", "q14", "q15", "q16"),
    "passiveAgents.py": ("q11", "q12", "q13", "q14"),
}


class _Context:
    """What a kind's ``work`` gets in the worker: agent loading and a note of what runs."""

    def __init__(self, agent_dir: str):
        self.agent_dir = agent_dir
        self.doing = None

    def load_attribute(self, module_name: str, name: str):
        from environments.loading import load_agent_module

        return getattr(load_agent_module(self.agent_dir, module_name), name, None)

    load_class = load_function = load_attribute

    def call(self, doing: str, function, *args):
        self.doing = doing
        result = function(*args)
        self.doing = None
        return result


class LocalSession(grading.Session):
    """A ``grading.Session`` that runs each request in this process (its answers checked
    as a worker's are)."""

    def __init__(self, agent_dir: str, hide_expected: bool = False):
        self.options = grading.Options(agent_dir, pictures_dir=None, hide_expected=hide_expected)
        self.current = None
        self.output = ""
        self.context = _Context(agent_dir)

    def run(self, test, payload: dict) -> dict:
        self.current = test
        return self.accept(test, self.respond(test, payload))

    def respond(self, test, payload: dict) -> dict:
        payload = json.loads(json.dumps(payload))
        printed = io.StringIO()
        try:
            with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(printed):
                result = kinds.get(test.kind).work(payload, self.context)
            return {"ok": True, "result": json.loads(json.dumps(result)), "output": ""}
        except Exception as error:  # what the worker reports of agent code's exceptions
            message = f"{type(error).__name__}: {error}"
            if self.context.doing:
                message += f" (while {self.context.doing})"
            self.context.doing = None
            return {"ok": False, "error": {"class": "exception", "message": message}}


@functools.cache
def question(qid: str) -> discovery.Question:
    (found,) = discovery.discover(TEST_DIR, [qid])
    return found


def grade(agent_dir: str, questions, seed: int = 0, hide_expected: bool = False) -> dict:
    """``{question id: QuestionResult}`` for ``agent_dir``, every question graded on its
    own (no question is skipped because one it builds on lost points). ``seed`` seeds
    the global ``random`` and numpy's generator first, as a fresh worker's differ from
    run to run;
    ``hide_expected`` grades as hidden tests are graded."""
    random.seed(seed)
    numpy.random.seed(seed)  # the worker seeds only random: an agent may draw from numpy
    session = LocalSession(agent_dir, hide_expected)
    return {qid: grading.grade_question(question(qid), session) for qid in questions}


def folder(family_name: str, name: str, base) -> str:
    """A student folder: the reference's four files, one of them with the variant."""
    target = os.path.join(str(base), f"{family_name}-{name}")
    if not os.path.isdir(target):
        os.makedirs(target)
        for file in QUESTIONS_OF:
            shutil.copy(os.path.join(REFERENCE, file), target)
        file, source = variant(family_name, name)
        with open(os.path.join(target, file), "w", encoding="utf-8") as handle:
            handle.write(source)
    return target


def expectations(family_name: str) -> tuple[str, dict]:
    """``(file, {variant: {question: hint fragment or None}})``: the questions each
    variant must lose points in (a ``*_correct`` family's variants must lose none)."""
    make = family(family_name)
    return make.FILE, getattr(make, "EXPECT", {name: {} for name in make.CHANGES})


def hints(result) -> list[str]:
    """The ``hint:`` lines of a question's messages."""
    return [
        line.removeprefix("hint: ")
        for test in result.tests
        for line in test.message.splitlines()
        if line.startswith("hint: ")
    ]
