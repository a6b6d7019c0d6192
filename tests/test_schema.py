"""The published JSON Schemas are valid, and our small validator agrees with jsonschema."""

from __future__ import annotations

import copy
import json
import os

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autograder import kinds, schema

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
    published = schema.load_schema("value_iteration")
    compiled = schema._compiled_check("value_iteration", published)
    assert said(compiled, document) == said(interpreter(published), document)


def interpreter(root: dict):
    """``schema._check`` of ``root``: the validator read as it walks (the definition)."""
    return lambda value, field: schema._check(value, root, root, field)


def said(check, document) -> str | None:
    """What ``check(document, "")`` says of ``document``: the field and the message."""
    try:
        check(document, "")
    except schema.SchemaViolation as violation:
        return f"{violation.field!r}: {violation.message}"
    return None


def example(node: dict):
    """A small document of the shape of the answer schema ``node`` (its first form where
    there are several), with one item in each list that takes more."""
    if "anyOf" in node:
        return example(node["anyOf"][0])
    kind = node.get("type")
    if kind == "object":
        return {key: example(item) for key, item in node.get("properties", {}).items()}
    if kind == "array":
        items = [example(item) for item in node.get("prefixItems", ())]
        if isinstance(node.get("items"), dict):
            items.append(example(node["items"]))
        return items
    return {"string": "north", "number": 0.5, "integer": 1, "null": None}.get(kind, 0.5)


ODD = (None, True, -1, 2.0, 10**30, float("nan"), float("inf"), "", "x" * 201, [], [1, 2], {})
ODD += ({"__type__": "Counter", "repr": "Counter()"}, {"__nonfinite__": "nan"}, {"repr": 1})


def variations(document):
    """``document`` with, at each place in turn: each of ODD; a list's item removed or one
    more; an object's field removed or an unknown one."""
    yield from ODD
    if isinstance(document, list):
        for index, item in enumerate(document):
            yield document[:index] + document[index + 1 :]
            for varied in variations(item):
                yield [*document[:index], varied, *document[index + 1 :]]
        yield [*document, *document[:1], "north"]
    elif isinstance(document, dict):
        yield {**document, "x": 1}
        for key, item in document.items():
            yield {k: v for k, v in document.items() if k != key}
            for varied in variations(item):
                yield {**document, key: varied}


ANSWER_SCHEMAS = {}  # each kind's answer schema, once (several kinds share one)
for _name in sorted(kinds.KINDS):
    ANSWER_SCHEMAS.setdefault(schema.schema_key(kinds.get(_name).answer_schema()), _name)


@pytest.mark.parametrize("kind", sorted(ANSWER_SCHEMAS.values()))
def test_the_compiled_validator_says_what_the_interpreter_says(kind):
    """Of every answer schema, the compiled validator refuses what ``_check`` refuses, with
    the same field and message (a report names the field), however deep the fault."""
    wanted = kinds.get(kind).answer_schema()
    compiled = schema._compiled_check(schema.schema_key(wanted), wanted)
    refused = 0
    for document in variations(example(wanted)):
        message = said(interpreter(wanted), document)
        assert said(compiled, document) == message, document
        refused += message is not None
    assert said(compiled, example(wanted)) is None and refused > 10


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
