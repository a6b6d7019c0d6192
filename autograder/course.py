"""The instructor's course file: ``course.json`` at the project root.

A course file says which of ``test_cases/`` make the assignment, in which order, under
which number and title (a course keeps the classic project's numbering), with how many
points, which are extra credit (scored, not counted in the maximum), which build on
which, what Gradescope shows of each test and when, and which of the grader's own
measurements make a leaderboard. Its form is ``test_cases/schema/course.json``; ready
profiles live in ``autograder/profiles/`` (``python -m autograder course init
classic-2025``). Without a course file nothing here applies and grading is what it
always was.

Grading reads it through :func:`active` (the ``--course`` flag, else ``course.json``
beside ``autograder.py``) and :meth:`Course.questions` (discovered questions renamed,
reordered and re-pointed); the reports consult the :class:`Course` attached to the
report (:meth:`Course.decorate_json`, :meth:`Course.decorate_gradescope`).
"""

from __future__ import annotations

import copy
import os
import re

from autograder.errors import GraderError
from autograder.paths import ROOT, shown
from autograder.records import field, record

FILE = "course.json"
SCHEMA = "rlgrade.course/1"
PROFILE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "profiles")
WHEN = ("visible", "after_due_date", "after_published", "hidden")
_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")

# What the grader measures itself (never a number agent code reports): the kinds that
# measure it put it in their outcome's details["measures"]; a leaderboard names these.
MEASURES = {
    "crawler_speed": {
        "kinds": ("crawler_live",),
        "order": "desc",
        "about": "the greedy crawler's average speed forwards (units per action), as the "
        "grader measured it replaying the evaluation's actions on its own robot",
    },
    "crawler_speed_backwards": {
        "kinds": ("crawler_live",),
        "order": "desc",
        "about": "the same, for a test whose reward is inverted (speed backwards)",
    },
    "pacman_average_score": {
        "kinds": ("pacman_live",),
        "order": "desc",
        "about": "Pac-Man's average score over the test games, as the grader played them",
    },
    "pacman_win_rate": {
        "kinds": ("pacman_live",),
        "order": "desc",
        "about": "the share of the test games Pac-Man won, as the grader played them",
    },
}


@record
class Visibility:
    """What Gradescope shows of a question's tests, and when (``WHEN``)."""

    tests: str = "visible"
    hidden_tests: str = "visible"
    expected_after_due_date: bool = False

    def merged(self, data: dict | None) -> Visibility:
        data = data or {}
        return Visibility(
            tests=data.get("tests", self.tests),
            hidden_tests=data.get("hidden_tests", self.hidden_tests),
            expected_after_due_date=data.get(
                "expected_after_due_date", self.expected_after_due_date
            ),
        )

    def of(self, hidden: bool) -> str:
        return self.hidden_tests if hidden else self.tests


@record
class Entry:
    """One question of the course: ``id`` as the course numbers it, ``source`` the
    question folder of ``test_cases/`` it grades."""

    id: str
    source: str
    title: str | None = None  # None: the folder's title
    points: float | None = None  # None: the folder's points
    extra_credit: bool = False
    scoring: str | None = None
    depends_on: list[str] | None = None  # None: the folder's, renumbered
    visibility: Visibility = field(default_factory=Visibility)
    index: int = 0  # its place in the file's questions list


@record
class Board:
    name: str
    measure: str
    order: str = "desc"


@record
class Course:
    path: str
    title: str = ""
    entries: list[Entry] = field(default_factory=list)
    total_points: float | None = None
    visibility: Visibility = field(default_factory=Visibility)
    leaderboard: list[Board] = field(default_factory=list)

    # -- finding a question -------------------------------------------------------------
    @property
    def ids(self) -> list[str]:
        return [entry.id for entry in self.entries]

    def entry(self, name: str) -> Entry | None:
        """The entry ``name`` names (the course's number, in any case), or None."""
        for entry in self.entries:
            if entry.id == name:
                return entry
        same = [e for e in self.entries if e.id.casefold() == name.strip().casefold()]
        return same[0] if len(same) == 1 else None

    def known_entry(self, name: str) -> Entry:
        """The entry ``name`` names, which a checked course file has (GraderError if not)."""
        found = self.entry(name)
        if found is None:
            raise GraderError(f"names no question {name!r}", shown(self.path))
        return found

    def field_of(self, entry: Entry, name: str) -> str:
        return f"questions[{entry.index}].{name}"

    # -- checking against the tests present ----------------------------------------------
    def problems(self, test_dir: str, deep: bool = False) -> list[tuple[str, str]]:
        """Every ``(field, what is wrong)`` against the questions in ``test_dir``; with
        ``deep``, the questions' tests are read too (for the leaderboard's measures)."""
        from autograder import discovery

        found = []
        present = {qid: None for qid in discovery.question_ids(test_dir)}
        seen_ids: dict[str, int] = {}
        seen_sources: dict[str, str] = {}
        for entry in self.entries:
            field = self.field_of
            if not _ID.match(entry.id):
                found.append((field(entry, "id"), f"{entry.id!r}: letters, digits, _ . - only"))
            folded = entry.id.casefold()
            if folded in seen_ids:
                found.append((field(entry, "id"), f"{entry.id!r} is used twice"))
            seen_ids.setdefault(folded, entry.index)
            if entry.source not in present:
                known = " ".join(present) or "(none)"
                found.append(
                    (
                        field(entry, "question"),
                        f"there is no question {entry.source!r} in {shown(test_dir)} "
                        f"(the questions: {known})",
                    )
                )
            elif entry.source in seen_sources:
                found.append(
                    (
                        field(entry, "question"),
                        f"{entry.source} is already graded as {seen_sources[entry.source]}",
                    )
                )
            seen_sources.setdefault(entry.source, entry.id)
        order = {entry.id: entry.index for entry in self.entries}
        for entry in self.entries:
            for dep in entry.depends_on or ():
                other = self.entry(dep)
                if other is None:
                    found.append(
                        (
                            self.field_of(entry, "depends_on"),
                            f"{dep!r} is not a question of this course (left out, or a "
                            f"folder's name instead of the course's number: the course's "
                            f"questions are {' '.join(self.ids)})",
                        )
                    )
                elif order[other.id] >= entry.index:
                    found.append(
                        (
                            self.field_of(entry, "depends_on"),
                            f"{dep} comes after {entry.id} (or is itself): a question is "
                            "graded after the ones it builds on, so list those first",
                        )
                    )
        if self.total_points is not None and not [f for f, _ in found if f.endswith("question")]:
            counted = self._counted_points(test_dir)
            if counted is not None and abs(counted - self.total_points) > 1e-9:
                found.append(
                    (
                        "total_points",
                        f"the questions that count (extra credit aside) add up to "
                        f"{_points(counted)}, not {_points(self.total_points)}",
                    )
                )
        kinds_present = self._kinds(test_dir, present) if deep else None
        for index, board in enumerate(self.leaderboard):
            where = f"leaderboard[{index}].measure"
            measured = MEASURES.get(board.measure)
            if measured is None:
                found.append(
                    (where, f"{board.measure!r} is not measured (known: {', '.join(MEASURES)})")
                )
            elif kinds_present is not None and not set(measured["kinds"]) & kinds_present:
                found.append(
                    (
                        where,
                        f"no question of this course has a test that measures {board.measure} "
                        f"(a test of kind {' or '.join(measured['kinds'])})",
                    )
                )
        return found

    def _counted_points(self, test_dir: str) -> float | None:
        from autograder import discovery

        titles = {qid: points for qid, _title, points in discovery.question_titles(test_dir)}
        total = 0.0
        for entry in self.entries:
            if entry.extra_credit:
                continue
            points = entry.points if entry.points is not None else titles.get(entry.source)
            if points is None:
                return None
            total += points
        return total

    def _kinds(self, test_dir: str, present) -> set[str]:
        from autograder import discovery, manifest

        known = manifest.known(test_dir)  # files recorded as valid: not validated again
        kinds = set()
        for entry in self.entries:
            if entry.source not in present:
                continue
            folder = os.path.join(test_dir, entry.source)
            for test in discovery.load_question(folder, known).tests:
                kinds.add(test.kind)
        return kinds

    def check(self, test_dir: str) -> None:
        """GraderError naming the file and the field of the first problem."""
        problems = self.problems(test_dir)
        if problems:
            where, reason = problems[0]
            raise GraderError(reason, shown(self.path), where)

    # -- the questions, as this course grades them ----------------------------------------
    def questions(self, test_dir: str, only: list[str] | None = None) -> list:
        """The course's questions read from ``test_dir``, in the course's order (those
        named in ``only``, by the course's numbers in any case), each renamed, its points,
        scoring and dependencies the course's; ``question.origin`` is the question as
        its folder has it, ``question.source`` the folder."""
        from autograder import discovery, manifest

        self.check(test_dir)
        entries = self.entries
        if only:
            picked = []
            for name in only:
                entry = self.entry(name)
                if entry is None:
                    raise GraderError(
                        f"unknown question {name}; the questions of this course "
                        f"({shown(self.path)}) are {' '.join(self.ids)}"
                    )
                picked.append(entry.id)
            entries = [entry for entry in self.entries if entry.id in picked]
        renumber = self._renumbering()
        known = manifest.known(test_dir)  # as discovery.discover reads the folder
        result = []
        for entry in entries:
            original = discovery.load_question(os.path.join(test_dir, entry.source), known)
            result.append(self.apply(entry, original, renumber))
        return result

    def _renumbering(self) -> dict[str, str]:
        return {entry.source: entry.id for entry in self.entries}

    def apply(self, entry: Entry, original, renumber: dict[str, str] | None = None):
        """``original`` (a discovered Question) as ``entry`` grades it."""
        renumber = self._renumbering() if renumber is None else renumber
        question = copy.copy(original)
        question.origin = original
        question.source = entry.source
        question.id = entry.id
        question.title = entry.title or original.title
        question.points = float(entry.points) if entry.points is not None else original.points
        question.scoring = entry.scoring or original.scoring
        question.extra_credit = entry.extra_credit
        question.reveal_expected = entry.visibility.expected_after_due_date
        if entry.depends_on is not None:
            question.depends_on = [self.known_entry(dep).id for dep in entry.depends_on]
        else:  # the folder's own, where those questions are graded before this one
            before = {e.source for e in self.entries[: entry.index]}
            question.depends_on = [renumber[d] for d in original.depends_on if d in before]
        question.tests = list(original.tests)
        return question

    def titles(self, test_dir: str) -> list[tuple[str, str, float, bool]]:
        """``(id, title, points, extra_credit)`` of each question, reading only the
        question files (for ``--list``)."""
        from autograder import discovery

        self.check(test_dir)
        ours = {qid: (title, points) for qid, title, points in discovery.question_titles(test_dir)}
        rows = []
        for entry in self.entries:
            title, points = ours[entry.source]
            rows.append(
                (
                    entry.id,
                    entry.title or title,
                    float(entry.points) if entry.points is not None else points,
                    entry.extra_credit,
                )
            )
        return rows

    def writeup(self, test_dir: str, question):
        """The write-up of ``question`` (as :meth:`questions` gives it) as this course
        shows it: its number, title and points, questions renumbered; None if none."""
        from autograder import writeup

        found = writeup.load(test_dir, question.source or question.id)
        if found is None:
            return None
        return writeup.relabel(
            found, question.id, question.title, question.points, self._renumbering()
        )

    def writeups_html(self, test_dir: str, questions) -> dict:
        """``{question: its write-up as HTML}``, as :func:`writeup.html_fragments` gives
        them, each as this course shows it."""
        from autograder import writeup

        pages = {}
        for question in questions:
            try:
                found = self.writeup(test_dir, question)
            except GraderError:
                continue  # a report is still written; verify names the file
            if found is not None:
                pages[question.id] = writeup.to_html(found, heading_offset=2)
        return pages

    def left_out(self, test_dir: str) -> list[str]:
        """The questions of ``test_dir`` this course does not grade."""
        from autograder import discovery

        used = {entry.source for entry in self.entries}
        return [qid for qid in discovery.question_ids(test_dir) if qid not in used]

    # -- what the reports add ------------------------------------------------------------
    def visibility_of(self, question_id: str) -> Visibility:
        entry = self.entry(question_id)
        return entry.visibility if entry is not None else self.visibility

    def leaderboard_of(self, report) -> list[dict]:
        """The leaderboard entries of ``report``: each measure averaged over the stored
        tests that measured it (hidden tests draw their own seeds, so they are left out:
        every submission is compared on the same runs); an entry with no such test is
        left out."""
        rows = []
        for board in self.leaderboard:
            values = [
                float(test.details["measures"][board.measure])
                for question in report.questions
                for test in question.tests
                if not getattr(test, "hidden", False)
                and board.measure in (test.details.get("measures") or {})
            ]
            if not values:
                continue
            row = {"name": board.name, "value": round(sum(values) / len(values), 6)}
            if board.order == "asc":
                row["order"] = "asc"
            rows.append(row)
        return rows

    def decorate_json(self, report, data: dict) -> dict:
        """``data`` (the JSON report of ``report``) with what the course adds: the course,
        each question's folder and extra credit, each test's visibility, the
        leaderboard."""
        data["course"] = {"title": self.title, "file": os.path.basename(self.path)}
        data["extra_credit_score"] = sum(q.score for q in report.questions if q.extra_credit)
        for question, entry in zip(report.questions, data["questions"]):
            entry["source"] = question.source
            entry["extra_credit"] = question.extra_credit
            seen = self.visibility_of(question.id)
            for test, item in zip(question.tests, entry["tests"]):
                item["visibility"] = seen.of(test.hidden)
        data["leaderboard"] = self.leaderboard_of(report)
        return data

    def decorate_gradescope(self, report, results: dict) -> dict:
        """``results`` (Gradescope's results.json of ``report``) with the course's
        visibility per test, extra credit (a test worth no points of the maximum, whose
        score Gradescope adds on top), the expected values of failed hidden tests in
        entries shown after the due date when the course allows it, and the
        leaderboard."""
        tests = []
        entries = iter(results["tests"])
        for question in report.questions:
            seen = self.visibility_of(question.id)
            for test in question.tests:
                item = next(entries)
                item["visibility"] = seen.of(test.hidden)
                if question.extra_credit:
                    item["max_score"] = 0.0
                    item["name"] += " (extra credit)"
                tests.append(item)
                revealed = getattr(test, "revealed_message", "")
                if revealed and seen.expected_after_due_date:
                    tests.append(
                        {
                            "name": f"{item['name']}: what was expected",
                            "number": f"{item['number']}.expected",
                            "score": 0.0,
                            "max_score": 0.0,
                            "status": item["status"],
                            "output": revealed,
                            "visibility": "after_due_date",
                        }
                    )
        results["tests"] = tests
        board = self.leaderboard_of(report)
        if board:
            results["leaderboard"] = board
        return results


def _points(value: float) -> str:
    text = f"{value:.2f}".rstrip("0").rstrip(".")
    return text or "0"


# -- reading a course file ---------------------------------------------------------------
def load(path: str) -> Course:
    """The course file at ``path``, checked against its schema (GraderError naming the
    file and the field)."""
    from autograder import discovery, schema

    data = discovery.read_json(path)
    where = shown(path)
    schema.validate(data, "course", where)
    for index, item in enumerate(data["questions"]):  # bounds the schema leaves open
        if "points" in item:
            schema.bounded(item["points"], where, f"questions[{index}].points", schema.MAX_POINTS)
    if data.get("total_points") is not None:
        most = schema.MAX_POINTS * len(data["questions"])  # what the questions could add to
        schema.bounded(data["total_points"], where, "total_points", most)
    base = Visibility().merged(data.get("visibility"))
    course = Course(
        path=path,
        title=data.get("title", ""),
        total_points=data.get("total_points"),
        visibility=base,
        leaderboard=[
            Board(item["name"], item["measure"], item.get("order", "desc"))
            for item in data.get("leaderboard", [])
        ],
    )
    for index, item in enumerate(data["questions"]):
        course.entries.append(
            Entry(
                id=item["id"],
                source=item["question"],
                title=item.get("title"),
                points=item.get("points"),
                extra_credit=item.get("extra_credit", False),
                scoring=item.get("scoring"),
                depends_on=item.get("depends_on"),
                visibility=base.merged(item.get("visibility")),
                index=index,
            )
        )
    return course


def profiles() -> list[str]:
    """The names of the ready profiles (``classic-2025``, ...)."""
    if not os.path.isdir(PROFILE_DIR):
        return []
    return sorted(n[:-5] for n in os.listdir(PROFILE_DIR) if n.endswith(".json"))


def locate(name: str) -> str:
    """The file a ``--course`` value names: a path, or the name of a ready profile."""
    if os.path.exists(name) or os.sep in name or "/" in name or name.endswith(".json"):
        if not os.path.isfile(name):
            raise GraderError("no such course file", shown(name))
        return os.path.abspath(name)
    path = os.path.join(PROFILE_DIR, f"{name}.json")
    if not os.path.isfile(path):
        raise GraderError(
            f"no course file or profile {name!r} (the profiles: {', '.join(profiles())})"
        )
    return path


NONE = "none"  # --course none: grade test_cases/ as it is, even where course.json exists


def add_argument(parser, what: str) -> None:
    """The ``--course`` flag of an instructor's verb (``what``: what it does with it)."""
    parser.add_argument(
        "--course",
        metavar="FILE",
        help=f"the course file to follow: a path, a profile's name (classic-2025, "
        f"classic-2018) or 'none' (default: {FILE} at the project root, if any); {what}",
    )


def chosen_file(flag: str | None, root: str = ROOT) -> str | None:
    """The course file a verb's ``--course`` means (default: ``course.json`` in ``root``
    when it exists); None for no course."""
    if flag == NONE:
        return None
    if flag is not None:
        return locate(flag)
    path = os.path.join(root, FILE)
    return path if os.path.isfile(path) else None


def active(flag: str | None = None, root: str = ROOT) -> Course | None:
    """The course grading follows: the one ``flag`` names (``--course``: a path, a
    profile's name, or ``none``), else ``course.json`` in ``root``, else None."""
    if flag is not None:
        return None if flag == NONE else load(locate(flag))
    path = os.path.join(root, FILE)
    return load(path) if os.path.isfile(path) else None
