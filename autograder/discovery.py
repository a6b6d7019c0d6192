"""Finding questions and tests on disk, and reading them into checked objects.

A question is a folder ``<test_dir>/<id>/`` with ``question.json``; every other ``*.json``
file in it is one test, run in name order (DESIGN sections 6 and 6a). Folders without a
``question.json`` (``schema/``, ``specs/``) are not questions.
"""

from __future__ import annotations

import json
import os
import re
import threading

from autograder import kinds, manifest, schema
from autograder.errors import GraderError
from autograder.paths import shown
from autograder.records import field, record

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:
    from collections.abc import Mapping

EMPTY: dict[str, dict | str | None] = {}  # no file known valid (never changed)

# Folders of a test folder that hold the published schemas and the generator's specs.
NOT_QUESTIONS = ("schema", "specs")
QUESTION_SCHEMA = "rlgrade.question/1"


class TestCase:
    """One test: its file's name (``id``), path, kind, document (``data``), points, time
    limit, and whether it was made at grading time (``hidden``; its messages never show
    expected values). A stored file that its folder's manifest records as validated,
    with its kind, points and limit (:mod:`autograder.manifest`), is decoded when its
    document is first read (:meth:`stored`): a grade decodes its tests while its
    workers start (:func:`prefetch`), not every file before the first can start
    (design note 104).
    Compares and shows like the framework's records (:mod:`autograder.records`)."""

    __match_args__ = ("id", "path", "kind", "data", "points", "timeout_s", "hidden")
    __hash__ = None  # type: ignore[assignment]  # compares by value, as a data class

    def __init__(
        self,
        id: str,
        path: str,
        kind: str,
        data: dict,
        points: float = 1.0,
        timeout_s: float | None = None,
        hidden: bool = False,
    ):
        self.id = id
        self.path = path
        self.kind = kind
        self._data = data
        self._raw: bytes | None = None  # the file's bytes, until they are decoded
        self.points = points
        self.timeout_s = timeout_s
        self.hidden = hidden

    @classmethod
    def stored(
        cls, id: str, path: str, kind: str, raw: bytes, points: float, timeout_s: float | None
    ) -> TestCase:
        """A test whose document is the JSON ``raw``, decoded when first read (the caller
        knows it valid, and its kind, points and limit, from the manifest)."""
        test = cls(id, path, kind, {}, points, timeout_s)
        test._raw = raw
        return test

    @property
    def data(self) -> dict:
        if self._raw is not None:
            with _DECODING:  # a lane, the prefetch (:func:`prefetch`) or a report
                if self._raw is not None:
                    data = _decoded(self._raw, self.path)
                    self._check_head(data)
                    self._data, self._raw = data, None
        return self._data

    @data.setter
    def data(self, value: dict) -> None:
        self._data, self._raw = value, None

    def _check_head(self, data) -> None:
        """The file says what its manifest's head said (a manifest edited by hand may
        not): else a GraderError naming the file, before anything is graded with it."""
        head = manifest.head_of(data)
        told = (self.kind, self.points, self.timeout_s)
        if head is None or (head["kind"], head["points"], head["timeout_s"]) != told:
            raise GraderError(
                f"the manifest ({manifest.NAME}) records another kind, points or time limit "
                "for this file than it has; run `python -m autograder verify` to record "
                "the test files again",
                shown(self.path),
            )

    @property
    def description(self) -> str:
        if self.hidden:
            return "a hidden test made now from the reference"
        return self.data.get("description", "")

    def _values(self) -> tuple:
        return tuple(getattr(self, name) for name in self.__match_args__)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        assert isinstance(other, TestCase)
        return self._values() == other._values()

    def __repr__(self) -> str:
        shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__match_args__)
        return f"TestCase({shown})"


_DECODING = threading.Lock()


def prefetch(questions) -> threading.Thread | None:
    """Decode the tests of ``questions`` not decoded yet, in their order, in a thread of
    their own (returned; None when there is nothing to decode): while a grade's workers
    start, the grader has nothing else to do, and a lane that comes to a test first
    decodes it itself."""

    def decode() -> None:
        for question in questions:
            for test in question.tests:
                try:
                    test.data  # noqa: B018
                except GraderError:
                    return  # told when the test itself reads it

    if not any(test._raw is not None for question in questions for test in question.tests):
        return None
    thread = threading.Thread(target=decode, daemon=True, name="rlgrade-prefetch")
    thread.start()
    return thread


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
    raw, digest = _read_bytes(path)
    return _decoded(raw, path), digest


def _read_bytes(path: str) -> tuple[bytes, str]:
    try:
        with open(path, "rb") as handle:
            raw = handle.read()
    except FileNotFoundError:
        raise GraderError("file not found", shown(path)) from None
    except OSError as error:
        raise GraderError(f"cannot read the file: {error}", shown(path)) from None
    return raw, manifest.digest(raw)


def _decoded(raw: bytes, path: str):
    try:
        return json.loads(raw.decode("utf-8"))
    except json.JSONDecodeError as error:
        raise GraderError(
            f"not valid JSON: {error.msg} at line {error.lineno}, column {error.colno}",
            shown(path),
        ) from None
    except UnicodeDecodeError as error:
        raise GraderError(f"cannot read the file: {error}", shown(path)) from None
    except ValueError as error:  # a number of more digits than int() reads
        reason = str(error).split(";")[0]
        raise GraderError(f"not valid JSON for the grader: {reason}", shown(path)) from None
    except RecursionError:
        raise GraderError(
            "not valid JSON for the grader: arrays or objects nested too deeply",
            shown(path),
        ) from None


def load_test(path: str, known: Mapping[str, dict | str | None] = EMPTY) -> TestCase:
    """Read one test file; validate and check it unless its digest is in ``known`` (the
    files ``generate`` or ``verify`` validated, :mod:`autograder.manifest`) as a test's.
    A known file whose manifest records its kind, points and limit is decoded when first
    read."""
    raw, digest = _read_bytes(path)
    head = known.get(digest)
    if isinstance(head, dict):
        return TestCase.stored(
            os.path.basename(path),
            path,
            head["kind"],
            raw,
            float(head["points"]),
            head["timeout_s"],
        )
    data = _decoded(raw, path)
    where = shown(path)
    if digest not in known or head == manifest.QUESTION or manifest.head_of(data) is None:
        schema.validate(data, "test", where)
        schema.validate(data, data["kind"], where)
        kinds.get(data["kind"]).check(data, where)
    limit = data.get("timeout_s")
    if limit is not None:
        schema.bounded(limit, where, "timeout_s", schema.MAX_TIMEOUT_S, above_zero=True)
    return TestCase(
        id=os.path.basename(path),
        path=path,
        kind=data["kind"],
        data=data,
        points=schema.bounded(data.get("points", 1.0), where, "points", schema.MAX_POINTS),
        timeout_s=limit,
    )


def _question_file(folder: str, known: Mapping[str, dict | str | None]) -> tuple[dict, str]:
    """``(document, shown path)`` of ``folder``'s question.json, validated unless
    ``known`` records it as a question file, its points bounded."""
    path = os.path.join(folder, "question.json")
    data, digest = _read(path)
    where = shown(path)
    recorded = known.get(digest) == manifest.QUESTION
    if not recorded or not isinstance(data, dict) or data.get("schema") != QUESTION_SCHEMA:
        schema.validate(data, "question", where)
    schema.bounded(data["points"], where, "points", schema.MAX_POINTS)
    return data, where


def load_question(folder: str, known: Mapping[str, dict | str | None] = EMPTY) -> Question:
    data, _where = _question_file(folder, known)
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
        data, _where = _question_file(folder, known)
        rows.append((os.path.basename(folder), data["title"], float(data["points"])))
    return rows


def no_questions(test_dir: str) -> GraderError:
    """The error of a test folder that holds no question."""
    return GraderError(
        f"no questions in {shown(test_dir)}: a test folder holds one folder per question, "
        "each with a question.json"
    )


def discover(
    test_dir: str, only: list[str] | None = None, revalidate: bool = False
) -> list[Question]:
    """Every question of ``test_dir`` (or those named in ``only``, in that order's sort).
    Files its manifest records are not validated again, unless ``revalidate``."""
    folders = question_folders(test_dir)
    if not folders:
        raise no_questions(test_dir)
    by_id = {os.path.basename(folder): folder for folder in folders}
    if only:
        only = [known_id(qid, by_id) for qid in only]
        unknown = [qid for qid in only if qid not in by_id]
        if unknown:
            raise GraderError(
                f"unknown question {', '.join(unknown)}; the questions are "
                f"{', '.join(by_id) or '(none)'}"
            )
        folders = [by_id[qid] for qid in by_id if qid in only]
    known = EMPTY if revalidate else manifest.known(test_dir)
    questions = [load_question(folder, known) for folder in folders]
    _check_dependencies(questions, by_id, known)
    return questions


def _check_dependencies(questions, by_id: dict[str, str], known) -> None:
    """A GraderError naming the question file and ``depends_on`` when a question of
    ``questions``, or one they build on, depends on itself or on a question that builds
    on it in turn (its grade would wait forever). The question files of those built on
    that are not in ``questions`` are read too. A question the folder lacks is no
    dependency: a package of some questions grades them without it, as ``-q`` does."""
    deps = {question.id: question.depends_on for question in questions}
    files = {q.id: shown(os.path.join(q.path, "question.json")) for q in questions}
    todo = list(deps)
    while todo:
        qid = todo.pop()
        for dep in deps[qid]:
            if dep == qid:
                raise GraderError(
                    f"{qid} depends on itself: a question is graded after the ones it "
                    "builds on, so it could never be graded",
                    files[qid],
                    "depends_on",
                )
            if dep not in by_id:
                continue  # a folder of some questions (a package's): graded without it
            if dep not in deps:
                data, files[dep] = _question_file(by_id[dep], known)
                deps[dep] = list(data.get("depends_on", []))
                todo.append(dep)
    state: dict[str, bool] = {}  # False while its dependencies are followed, then True
    for start in deps:
        if start in state:
            continue
        chain, pending = [start], [iter(deps[start])]
        state[start] = False
        while pending:
            dep = next(pending[-1], None)
            if dep is None:
                state[chain.pop()] = True
                pending.pop()
            elif dep not in deps:
                continue  # not in the folder
            elif dep not in state:
                state[dep] = False
                chain.append(dep)
                pending.append(iter(deps[dep]))
            elif not state[dep]:
                cycle = [*chain[chain.index(dep) :], dep]
                raise GraderError(
                    f"{' -> '.join(cycle)} is a cycle: a question is graded after "
                    "the ones it builds on, so none of these could ever be graded",
                    files[dep],
                    "depends_on",
                )


def known_id(name: str, ids) -> str:
    """``name`` as the question id it means, in any case (``Q1`` is ``q1``)."""
    if name in ids:
        return name
    same = [qid for qid in ids if qid.casefold() == name.strip().casefold()]
    return same[0] if len(same) == 1 else name


def single_test(path: str, test_dir: str | None = None) -> Question:
    """A question made of one test file given with ``-t`` (one point by default); not
    validated again when ``test_dir``'s manifest records its content."""
    known = manifest.known(test_dir) if test_dir else EMPTY
    test = load_test(os.path.abspath(path), known)
    return Question(
        id=os.path.splitext(os.path.basename(path))[0],
        title=test.description or os.path.basename(path),
        points=test.points,
        scoring="per_test",
        tests=[test],
    )
