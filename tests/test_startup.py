"""A grade's start-up: what the grader and the worker load before their first answer,
and the plain data classes (:mod:`autograder.records`) that keep dataclasses out of it."""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest

from autograder.records import field, record

from .conftest import ROOT
from .test_sandbox import modules_after

# Modules a grade's start does without (design note 84): each costs milliseconds.
HEAVY_AT_START = (
    *("dataclasses", "inspect", "typing", "ast", "hashlib", "traceback"),
    *("numpy", "pymunk", "matplotlib"),
)


@record
class Point:
    x: int
    y: int = 0
    tags: list = field(default_factory=list)


@record(frozen=True)
class Name:
    first: str
    last: str = ""


def test_a_record_takes_its_fields_by_position_and_name_with_defaults():
    point = Point(1)
    assert (point.x, point.y, point.tags) == (1, 0, [])
    assert Point(1, 2, ["a"]).tags == ["a"]
    assert Point(y=3, x=4) == Point(4, 3)
    assert Point(1).tags is not Point(1).tags  # a factory's default is made anew
    with pytest.raises(TypeError):
        Point()  # x has no default
    with pytest.raises(TypeError):
        Point(1, 2, [], 4)
    with pytest.raises(TypeError):
        Point(1, z=2)


def test_a_record_compares_by_value_and_shows_its_fields():
    assert Point(1, 2) == Point(1, 2)
    assert Point(1, 2) != Point(2, 1)
    assert Point(1, 2, ["a"]) != Point(1, 2)
    assert Point(1) != Name("1")  # another class is never equal
    assert repr(Point(1, 2)) == "Point(x=1, y=2, tags=[])"
    assert Point.__match_args__ == ("x", "y", "tags")
    with pytest.raises(TypeError):
        hash(Point(1))  # compares by value, can change: unhashable, as a data class


def test_a_record_that_holds_itself_shows_an_ellipsis():
    point = Point(1)
    point.tags.append(point)
    assert repr(point) == "Point(x=1, y=0, tags=[...])"


def test_a_frozen_record_refuses_changes_and_hashes_by_value():
    name = Name("Ada", "Lovelace")
    with pytest.raises(AttributeError):
        name.first = "Grace"
    with pytest.raises(AttributeError):
        del name.last
    assert name.first == "Ada"
    assert hash(name) == hash(Name("Ada", "Lovelace"))
    assert {name, Name("Ada", "Lovelace")} == {name}
    assert copy.copy(name) == name and copy.deepcopy(name) == name


def test_a_field_without_default_after_one_with_is_refused():
    with pytest.raises(TypeError, match="follows a default"):

        @record
        class Wrong:
            a: int = 0
            b: int


def test_the_framework_records_behave_as_before():
    from autograder.discovery import Question, TestCase
    from autograder.results import Outcome

    first, second = Outcome(False), Outcome(False)
    first.details["x"] = 1
    assert second.details == {}  # each outcome its own details
    question = Question("q1", "title", 3.0)
    assert question.tests == [] and question.depends_on == [] and question.scoring == "per_test"
    test = TestCase(id="a.json", path="p", kind="value_iteration", data={})
    assert copy.copy(test) == test and test.timeout_s is None


def imported_by(*arguments: str) -> set[str]:
    """The modules a run of ``autograder.py`` (this interpreter) imported, as
    ``-X importtime`` lists them."""
    command = [sys.executable, "-X", "importtime", "autograder.py", *arguments]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-500:] + done.stderr[-500:]
    lines = [line for line in done.stderr.splitlines() if line.startswith("import time:")]
    return {line.rsplit("|", 1)[1].strip() for line in lines[1:]}


def test_a_grade_of_a_gridworld_question_loads_no_dataclasses_typing_or_inspect():
    imported = imported_by("--student-dir", "reference", "-q", "q12", "--no-pictures")
    assert "autograder.grading" in imported and "autograder.kinds._passive" in imported
    assert not imported & set(HEAVY_AT_START), sorted(imported & set(HEAVY_AT_START))


def test_the_worker_loads_no_dataclasses_typing_or_inspect_for_a_gridworld_test():
    loaded = modules_after(
        "from autograder.sandbox import child\n"
        "from autograder import kinds\n"
        "for name in ('direct_evaluation', 'td_learning', 'value_iteration',"
        " 'q_learning_replay'):\n"
        "    kinds.get(name)\n"
    )
    assert "autograder.kinds.direct_evaluation" in loaded
    assert not loaded & set(HEAVY_AT_START), sorted(loaded & set(HEAVY_AT_START))


def test_the_contract_of_the_kinds_is_still_at_its_old_address():
    from autograder import kinds
    from autograder.kinds._contract import TestKind

    assert kinds.TestKind is TestKind
    with pytest.raises(AttributeError):
        kinds.NoSuchThing  # noqa: B018
    assert "typing" in sys.modules  # the contract is a typing.Protocol


def test_the_start_hashes_with_the_interpreters_sha256_then_with_hashlib(monkeypatch):
    import hashlib

    from autograder import manifest

    builtin = manifest._builtin_sha256()
    assert builtin is not None  # CPython builds have it (3.10 to 3.13)
    data = bytes(range(256)) * 1000
    assert builtin(data).hexdigest() == hashlib.sha256(data).hexdigest()
    monkeypatch.setattr(manifest, "_hashed", [0])
    monkeypatch.delitem(sys.modules, "_hashlib")  # as at a grade's start
    assert type(manifest.sha256(data)) is type(builtin())  # the first bytes: no hashlib
    big = b"x" * (manifest.BUILTIN_BYTES + 1)
    assert type(manifest.sha256(big)) is type(hashlib.sha256())  # past the budget
    assert manifest.digest(b"a\r\nb") == hashlib.sha256(b"a\nb").hexdigest()
