"""What grading produces: outcomes of tests, results of tests and questions.

A test ends in one of three states (:data:`STATES`): passed, failed (the agent's work
was judged and fell short), or not graded (the grader's own code failed while judging
it: a grader error, never the student's fault). A report with a test not graded makes
the grader exit with code 2, and every report says which tests were not graded.
"""

from __future__ import annotations

from autograder.records import field, record

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:
    from autograder.course import Course

PASSED, FAILED, NOT_GRADED = "passed", "failed", "not_graded"
STATES = (PASSED, FAILED, NOT_GRADED)


class TestFailed(Exception):
    """The agent's part of a test fell short: its code raised, its answer is malformed or
    lacks an item. Raised by the session or a kind; the engine makes it the failed
    outcome with this message."""

    def __init__(self, message: str, details: dict | None = None):
        super().__init__(message)
        self.message = message
        self.details = details or {}


class NotGraded(Exception):
    """The framework failed while judging a test (in the grader, or as the worker
    reports): the test is not graded, never failed."""


@record
class Outcome:
    """What a kind's ``grade`` decides about one test."""

    passed: bool
    message: str = ""
    output: str = ""  # what agent code printed, truncated
    details: dict = field(default_factory=dict)  # for pictures and richer reports
    graded: bool = True  # False: a grader error kept the test from being judged


@record
class TestResult:
    id: str
    description: str
    passed: bool
    score: float
    max_score: float
    message: str
    duration_s: float
    output: str = ""
    details: dict = field(default_factory=dict)
    budget_reached: bool = False  # not graded: the run's total time limit came first
    graded: bool = True  # False: a grader error kept the test from being judged
    hidden: bool = False  # a hidden test (made at grading time)
    # A failed hidden test's message with the expected values, for an entry Gradescope
    # shows after the due date (only when the course file asks; never in other reports).
    revealed_message: str = ""

    @property
    def status(self) -> str:
        """One of :data:`STATES`."""
        if not self.graded:
            return NOT_GRADED
        return PASSED if self.passed else FAILED


@record
class QuestionResult:
    id: str
    title: str
    score: float
    max_score: float
    tests: list[TestResult]
    note: str = ""
    duration_s: float = 0.0
    source: str = ""  # the question folder, where a course file numbers it otherwise
    extra_credit: bool = False  # scored, not counted in the maximum

    @property
    def passed(self) -> bool:
        return all(test.passed for test in self.tests) and bool(self.tests)


@record
class Report:
    questions: list[QuestionResult]
    duration_s: float
    notes: list[str] = field(default_factory=list)  # e.g. limits this platform lacks
    course: Course | None = None  # the course file graded by, if any

    @property
    def score(self) -> float:
        return sum(q.score for q in self.questions)

    @property
    def max_score(self) -> float:
        """The maximum: extra credit is scored but not counted here."""
        return sum(q.max_score for q in self.questions if not q.extra_credit)

    @property
    def all_passed(self) -> bool:
        return all(test.passed for q in self.questions for test in q.tests)

    @property
    def not_graded(self) -> list[tuple[QuestionResult, TestResult]]:
        """The tests a grader error kept from being judged (exit code 2 when any)."""
        return [(q, t) for q in self.questions for t in q.tests if not t.graded]

    def not_graded_note(self) -> str:
        """One sentence for every report when some test was not graded, else ""."""
        missing = self.not_graded
        if not missing:
            return ""
        names = ", ".join(f"{q.id}/{t.id}" for q, t in missing[:5])
        if len(missing) > 5:
            names += f" and {len(missing) - 5} more"
        count = f"{len(missing)} test{'s were' if len(missing) > 1 else ' was'}"
        return (
            f"{count} not graded because the grader itself failed ({names}): this is a "
            "fault of the grader, not of the submission; they score 0 until graded again"
        )
