"""The kind contract: one list of kinds, every kind meets :class:`TestKind`, and the
engine reaches kinds only through the registry."""

from __future__ import annotations

import inspect
import json
import os
import re

import pytest

from autograder import kinds, schema
from autograder.kinds import REGISTRY
from autograder.kinds import TestKind as Contract  # (not a pytest class)

from .conftest import ROOT

CONTRACT = ("answer_schema", "check", "payload", "work", "grade", "skeleton", "from_spec")
CONTRACT += ("generate", "exception_hint")


def test_every_kind_meets_the_contract():
    for entry in REGISTRY:
        kind = kinds.get(entry.name)
        assert isinstance(kind, Contract), entry.name
        for name in CONTRACT:
            function = getattr(kind, name)
            promised = inspect.signature(getattr(Contract, name))
            assert callable(function), (entry.name, name)
            wanted = len(promised.parameters) - 1  # without self
            inspect.signature(function).bind(*range(wanted))  # callable as promised
        answer = kind.answer_schema()
        assert isinstance(answer, dict)
        assert schema.problem({}, answer) is not None, f"{entry.name} accepts an empty answer"
        assert schema.problem(None, answer) is not None


def test_the_contract_documents_every_function():
    for name in CONTRACT:
        assert (getattr(Contract, name).__doc__ or "").strip(), name


def test_the_kinds_are_listed_in_one_place_and_everything_agrees():
    names = [entry.name for entry in REGISTRY]
    assert len(set(names)) == len(names)
    with open(os.path.join(ROOT, "test_cases", "schema", "test.json"), encoding="utf-8") as handle:
        enum = json.load(handle)["properties"]["kind"]["enum"]
    assert enum == names, "test_cases/schema/test.json lists other kinds than the registry"
    schema_files = {
        name[:-5]
        for name in os.listdir(os.path.join(ROOT, "test_cases", "schema"))
        if name not in ("common.json", "course.json", "question.json", "test.json")
    }
    assert schema_files == set(names), "one schema per kind, and none for another"
    with open(os.path.join(ROOT, "docs", "instructors.md"), encoding="utf-8") as handle:
        docs = handle.read()
    table = docs.split("## The kinds", 1)[1].split("\n## ", 1)[0]
    listed = re.findall(r"^\| `([a-z_]+)` \|", table, flags=re.M)
    assert listed == names, "docs/instructors.md lists other kinds than the registry"
    for question in os.listdir(os.path.join(ROOT, "test_cases", "specs")):
        with open(os.path.join(ROOT, "test_cases", "specs", question), encoding="utf-8") as f:
            for test in json.load(f)["tests"]:
                assert test["kind"] in names


def test_aliases_are_registry_entries_not_modules():
    folder = os.path.join(ROOT, "autograder", "kinds")
    for entry in REGISTRY:
        assert os.path.exists(os.path.join(folder, f"{entry.module}.py"))
        if entry.module != entry.name:
            assert not os.path.exists(os.path.join(folder, f"{entry.name}.py")), entry.name
    assert kinds.get("async_value_iteration").source is kinds.get("value_iteration").source
    assert kinds.module_names() == tuple(
        dict.fromkeys(f"autograder.kinds.{entry.module}" for entry in REGISTRY)
    )


def test_only_the_registry_imports_kind_modules():
    """The engine asks the registry; no module builds a kind's module name itself."""
    for folder in ("autograder", os.path.join("autograder", "instructor")):
        for name in os.listdir(os.path.join(ROOT, folder)):
            if not name.endswith(".py"):
                continue
            with open(os.path.join(ROOT, folder, name), encoding="utf-8") as handle:
                text = handle.read()
            assert 'f"autograder.kinds.' not in text, f"{folder}/{name}"


def test_unknown_kinds_and_incomplete_ones_are_refused():
    with pytest.raises(KeyError):
        kinds.get("no_such_kind")

    class Incomplete:
        def check(self, data, where):
            pass

    with pytest.raises(TypeError, match="defines no payload"):
        kinds._Kind("incomplete", Incomplete())


def test_the_defaults_copy_and_the_default_generate_requires_the_reference_to_pass():
    kind = kinds.get("q_learning_live")
    spec = {"kind": "q_learning_live", "goal": [2, 0]}
    assert kind.from_spec(spec) == spec and kind.from_spec(spec) is not spec
    assert kind.skeleton(spec) == spec and kind.skeleton(spec) is not spec
    assert kind.exception_hint({"message": "KeyError: 3"}) == ""
    data = {
        "kind": "q_learning_live",
        "environment": {"type": "gridworld", "grid": ["1 S _ 10"], "noise": 0.0},
        "agent": {"class": "QLearningAgent", "alpha": 0.5, "epsilon": 0.5, "discount": 0.9},
        "episodes": 10,
        "seed": 0,
        "rollouts": 2,
        "goal": [3, 0],
    }
    east = ["east", "east", "exit"]
    assert kind.generate(dict(data), lambda payload: {"rollouts": [east, east]}) == data
    with pytest.raises(ValueError, match="the reference does not pass"):
        kind.generate(dict(data), lambda payload: {"rollouts": [["west", "exit"]] * 2})
    with pytest.raises(ValueError, match="lacks rollout 2"):
        kind.generate(dict(data), lambda payload: {"rollouts": [east]})


def test_a_kind_module_runs_in_the_worker_through_the_registry():
    from autograder.sandbox.child import Context

    payload = {
        "environment": {"type": "gridworld", "grid": ["S _ 1"], "noise": 0.0},
        "agent": {"class": "AsynchronousValueIterationAgent", "discount": 0.9},
        "iterations": [0, 5],
    }
    answer = kinds.run_work(
        "async_value_iteration", payload, Context(os.path.join(ROOT, "reference"))
    )
    assert schema.problem(answer, kinds.get("async_value_iteration").answer_schema()) is None
    assert len(answer["checkpoints"]) == 2
