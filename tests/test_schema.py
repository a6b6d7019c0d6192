"""The published JSON Schemas are valid, and our small validator agrees with jsonschema."""

from __future__ import annotations

import copy
import json
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autograder import schema

from .conftest import ROOT

jsonschema = pytest.importorskip("jsonschema")
from referencing import Registry, Resource  # noqa: E402  (comes with jsonschema)

SCHEMA_DIR = os.path.join(ROOT, "test_cases", "schema")
NAMES = sorted(name[:-5] for name in os.listdir(SCHEMA_DIR) if name.endswith(".json"))


def registry():
    resources = []
    for name in NAMES:
        with open(os.path.join(SCHEMA_DIR, f"{name}.json"), encoding="utf-8") as handle:
            document = json.load(handle)
        resources.append((f"{name}.json", Resource.from_contents(document)))
    return Registry().with_resources(resources)


def library_valid(document, name) -> bool:
    validator = jsonschema.Draft202012Validator(schema.load_schema(name), registry=registry())
    return validator.is_valid(document)


@pytest.mark.parametrize("name", NAMES)
def test_schemas_are_valid_json_schema(name):
    jsonschema.Draft202012Validator.check_schema(schema.load_schema(name))


def stored_tests():
    folder = os.path.join(ROOT, "test_cases", "q1")
    for name in sorted(n for n in os.listdir(folder) if n.endswith(".json")):
        with open(os.path.join(folder, name), encoding="utf-8") as handle:
            yield name, json.load(handle)


@pytest.mark.parametrize("name, document", list(stored_tests()))
def test_stored_files_are_valid_for_both(name, document):
    kind = "question" if name == "question.json" else document["kind"]
    assert library_valid(document, kind)
    assert schema.is_valid(document, kind)
    assert schema.is_valid(document, kind, library=False)


def small_test():
    with open(
        os.path.join(ROOT, "test_cases", "q1", "01-tiny-column.json"), encoding="utf-8"
    ) as handle:
        data = json.load(handle)
    data["checkpoints"] = data["checkpoints"][:2]
    return data


def paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from paths(value, prefix + (index,))


BASE = small_test()
ALL_PATHS = [p for p in paths(BASE) if p]
replacements = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 3),
    st.floats(-2, 2, allow_nan=False),
    st.sampled_from(["", "north", "TERMINAL_STATE", "gridworld", "rlgrade.test/1"]),
    st.just([]),
    st.just([1, 2]),
    st.just({}),
    st.just({"state": [0, 0], "value": 1.0}),
)


@given(st.sampled_from(ALL_PATHS), st.sampled_from(["replace", "delete", "add"]), replacements)
def test_validator_agrees_with_jsonschema_on_mutated_documents(path, operation, value):
    document = copy.deepcopy(BASE)
    parent = document
    for key in path[:-1]:
        parent = parent[key]
    last = path[-1]
    if operation == "replace":
        parent[last] = value
    elif operation == "delete":
        del parent[last]
    elif isinstance(parent, dict):
        parent["unexpected"] = value
    else:
        parent.append(value)
    expected = library_valid(document, "value_iteration")
    assert schema.is_valid(document, "value_iteration") == expected
    assert schema.is_valid(document, "value_iteration", library=False) == expected


def test_a_small_documents_verdict_does_not_depend_on_an_earlier_grade(monkeypatch):
    """In one process (``batch`` grades submission after submission), a larger grade
    loads the compiled validator; a small answer is still judged by ours alone, so its
    verdict is the one it gets graded alone."""

    class AcceptsAll:
        def is_valid(self, document):
            return True

    monkeypatch.setattr(schema, "_library", [object()])  # as if loaded before
    wanted = {"type": "object", "required": ["values"]}
    monkeypatch.setitem(schema._compiled, json.dumps(wanted, sort_keys=True), AcceptsAll())
    assert schema.problem({"qvalues": []}, wanted) is not None
