"""Finding questions and tests on disk, and reading them into checked objects.

A question is a folder ``<test_dir>/<id>/`` with ``question.json``; every other ``*.json``
file in it is one test, run in name order (DESIGN sections 6 and 6a). Folders without a
``question.json`` (``schema/``, ``specs/``) are not questions.
"""

from __future__ import annotations

import json
import os
import re

from autograder import kinds, manifest, schema
from autograder.errors import GraderError
from autograder.paths import shown
from autograder.records import field, record

# Folders of a test folder that hold the published schemas and the generator's specs.
NOT_QUESTIONS = ("schema", "specs")


@record
class TestCase:
    id: str
    path: str
    kind: str
    data: dict
    points: float = 1.0
    timeout_s: float | None = None
    hidden: bool = False  # made at grading time; its messages never show expected values

    @property
    def description(self) -> str:
        if self.hidden:
            return "a hidden test made now from the reference"
        return self.data.get("description", "")


@record
class Question:
    id: str
    title: str
    points: float
    scoring: str = "per_test"
    depends_on: list[str] = field(default_factory=list)
    tests: list[TestCase] = field(default_factory=list)
    path: str | None = None
    # Set by a course file (autograder.course): the folder this question grades when the
    # course numbers it otherwise (id), whether it is extra credit, the question as its
    # folder has it, and whether a failed hidden test's expected values are kept for an
    # entry shown after the due date.
    source: str = ""
    extra_credit: bool = False
    origin: Question | None = None
    reveal_expected: bool = False


def natural_key(text: str):
    """Sort q2 before q10."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def read_json(path: str):
    return _read(path)[0]


def _read(path: str):
    """``(document, digest)`` of the JSON file ``path``."""
    try:
        with open(path, "rb") as handle:
            raw = handle.read()
        return json.loads(raw.decode("utf-8")), manifest.digest(raw)
    except FileNotFoundError:
        raise GraderError("file not found", shown(path)) from None
    except json.JSONDecodeError as error:
        raise GraderError(
            f"not valid JSON: {error.msg} at line {error.lineno}, column {error.colno}",
            shown(path),
        ) from None
    except (OSError, UnicodeDecodeError) as error:
        raise GraderError(f"cannot read the file: {error}", shown(path)) from None


def load_test(path: str, known: frozenset[str] = frozenset()) -> TestCase:
    """Read one test file; validate and check it unless its digest is in ``known`` (the
    files ``generate`` or ``verify`` validated, :mod:`autograder.manifest`)."""
    data, digest = _read(path)
    if digest not in known:
        where = shown(path)
        schema.validate(data, "test", where)
        schema.validate(data, data["kind"], where)
        kinds.get(data["kind"]).check(data, where)
    return TestCase(
        id=os.path.basename(path),
        path=path,
        kind=data["kind"],
        data=data,
        points=float(data.get("points", 1.0)),
        timeout_s=data.get("timeout_s"),
    )


def load_question(folder: str, known: frozenset[str] = frozenset()) -> Question:
    path = os.path.join(folder, "question.json")
    data, digest = _read(path)
    if digest not in known:
        schema.validate(data, "question", shown(path))
    question = Question(
        id=os.path.basename(os.path.normpath(folder)),
        title=data["title"],
        points=float(data["points"]),
        scoring=data.get("scoring", "per_test"),
        depends_on=list(data.get("depends_on", [])),
        path=folder,
    )
    names = sorted(
        (name for name in os.listdir(folder) if name.endswith(".json") and name != "question.json"),
        key=natural_key,
    )
    question.tests = [load_test(os.path.join(folder, name), known) for name in names]
    return question


def question_folders(test_dir: str) -> list[str]:
    if not os.path.isdir(test_dir):
        raise GraderError("the test folder does not exist", shown(test_dir))
    names = [
        name
        for name in os.listdir(test_dir)
        if name not in NOT_QUESTIONS
        and os.path.isfile(os.path.join(test_dir, name, "question.json"))
    ]
    return [os.path.join(test_dir, name) for name in sorted(names, key=natural_key)]


def question_ids(test_dir: str) -> list[str]:
    """The ids of the questions, without reading them (cheap: for usage messages)."""
    try:
        return [os.path.basename(folder) for folder in question_folders(test_dir)]
    except GraderError:
        return []


def question_titles(test_dir: str) -> list[tuple[str, str, float]]:
    """``(id, title, points)`` for each question, reading only the question files."""
    rows = []
    known = manifest.known(test_dir)
    for folder in question_folders(test_dir):
        path = os.path.join(folder, "question.json")
        data, digest = _read(path)
        if digest not in known:
            schema.validate(data, "question", shown(path))
        rows.append((os.path.basename(folder), data["title"], float(data["points"])))
    return rows


def discover(
    test_dir: str, only: list[str] | None = None, revalidate: bool = False
) -> list[Question]:
    """Every question of ``test_dir`` (or those named in ``only``, in that order's sort).
    Files its manifest records are not validated again, unless ``revalidate``."""
    folders = question_folders(test_dir)
    by_id = {os.path.basename(folder): folder for folder in folders}
    if only:
        only = [_known_id(qid, by_id) for qid in only]
        unknown = [qid for qid in only if qid not in by_id]
        if unknown:
            raise GraderError(
                f"unknown question {', '.join(unknown)}; the questions are "
                f"{', '.join(by_id) or '(none)'}"
            )
        folders = [by_id[qid] for qid in by_id if qid in only]
    known = frozenset() if revalidate else manifest.known(test_dir)
    return [load_question(folder, known) for folder in folders]


def _known_id(name: str, ids) -> str:
    """``name`` as the question id it means, in any case (``Q1`` is ``q1``)."""
    if name in ids:
        return name
    same = [qid for qid in ids if qid.casefold() == name.strip().casefold()]
    return same[0] if len(same) == 1 else name


def single_test(path: str, test_dir: str | None = None) -> Question:
    """A question made of one test file given with ``-t`` (one point by default); not
    validated again when ``test_dir``'s manifest records its content."""
    known = manifest.known(test_dir) if test_dir else frozenset()
    test = load_test(os.path.abspath(path), known)
    return Question(
        id=os.path.splitext(os.path.basename(path))[0],
        title=test.description or os.path.basename(path),
        points=test.points,
        scoring="per_test",
        tests=[test],
    )
