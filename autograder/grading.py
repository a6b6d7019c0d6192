"""Grading questions: one worker per grading run (shared by its questions, replaced when
it dies), scores decided here, never by agent code.

:func:`judge` is the one place a test is judged: it asks the test's kind to grade it with
a :class:`Session`, whose ``run`` checks every answer of the worker against the kind's
answer schema before the kind reads it. What agent code got wrong ends the test as
failed (:class:`TestFailed`, raised by the session or by a kind); what the grader's own
code got wrong ends it as not graded (a grader error), and grading goes on.
"""

from __future__ import annotations

import threading
import time

from autograder import discovery, kinds, schema
from autograder.budgets import DEFAULT_TIMEOUT_S, RunBudget, short_limit, wall_limit
from autograder.discovery import Question, TestCase
from autograder.records import field, record
from autograder.results import (  # noqa: F401  (TestFailed, NotGraded: for the kinds)
    NotGraded,
    Outcome,
    QuestionResult,
    Report,
    TestFailed,
    TestResult,
)
from autograder.sandbox.grader import START_TIMEOUT_S, Worker
from autograder.sandbox.limits import Limits
from environments import python2

# Worker errors that mean the test ran out of time (wall clock or CPU).
OUT_OF_TIME = ("timeout", "cpu_limit")
TEXT_LIMIT = 2000  # characters of an error message or traceback kept from the worker
SMALL_GRADE = 4  # tests: a grade of no more checks its few answers without jsonschema-rs
# A grade of fewer tests uses one worker however many are allowed: a second worker's
# start (about 50 ms of CPU time) would cost more than grading beside it saves.
LANES_MIN_TESTS = 12
_DRAWING = threading.Lock()  # matplotlib's font cache and figures: one drawing at a time


@record
class Options:
    agent_dir: str
    timeout_s: float | None = None  # overrides every test's own limit when set
    hide_expected: bool = False
    limits: Limits = field(default_factory=Limits)
    pictures_dir: str | None = "feedback"  # where failure pictures go; None: none
    all_pictures: bool = False  # a picture for every failed grid test, not just the first
    total_timeout_s: float | None = None  # the whole run's budget (--total-timeout)
    workers: int = 1  # questions graded at once, each lane with a worker of its own
    started: float | None = None  # time.monotonic() when the run began (default: grade())
    notes: list[str] = field(default_factory=list)  # for every report (from before grading)


def bounded(text, limit: int = TEXT_LIMIT) -> str:
    """A text that came from the worker, as a string of at most ``limit`` characters."""
    text = text if isinstance(text, str) else repr(text)
    if len(text) <= limit:
        return text
    return text[:limit] + f"... ({len(text) - limit} more characters dropped)"


def error_message(error: dict, hint: str = "") -> str:
    """The worker's error in a paragraph: the message, a hint, the student's frames."""
    message = bounded(error.get("message") or "the agent failed")
    hint = hint or python2.hint(message) or _missing_agent_file(message) or ""
    if hint:
        message += f"\nhint: {hint}"
    trace = error.get("traceback")
    if trace:
        message += "\n" + bounded(trace)
    return message


def _missing_agent_file(message: str) -> str:
    """The hint for an agent file that imports another the upload lacks."""
    from autograder.paths import AGENT_FILE_NAMES

    for name in AGENT_FILE_NAMES:
        if message.startswith(f"ModuleNotFoundError: No module named '{name[:-3]}'"):
            return f"one of your files imports {name[:-3]}: upload {name} too"
    return ""


ENVELOPE = {
    "type": "object",
    "properties": {
        "ok": {"type": "boolean"},
        "output": {"type": "string"},
        "error": {
            "type": "object",
            "properties": {
                "class": {"type": "string"},
                "message": {"type": "string"},
                "traceback": {"type": "string"},
                "method": {"type": "string"},
            },
        },
    },
    "required": ["ok"],
}


class Session:
    """What a kind's ``grade`` uses to run agent code: one worker, reused within a run.

    It keeps the clocks: each test's limit (shortened once a test of the same question
    ran out of time) and the whole run's budget, which no test may outlast."""

    def __init__(
        self,
        options: Options,
        budget: RunBudget | None = None,
        on_progress=None,
        worker: Worker | None = None,
    ):
        self.options = options
        self.worker = worker or Worker(options.agent_dir, options.limits)
        self.current: TestCase | None = None
        self.output = ""  # what agent code printed during the current test
        self.budget = budget
        self.question_timed_out = False  # a test of this question ran out of its time
        self.budget_reached = False  # the run's budget cut the current test short
        self.hung_modules: dict[str, float] = {}  # agent files that loaded past a limit
        self.on_progress = on_progress  # (test, progress or None, elapsed_s), as it runs
        self.answers: list = []  # the current test's checked answers, in order
        self.following: TestCase | None = None  # the test to run next, if it may go ahead

    @property
    def hide_expected(self) -> bool:
        return self.options.hide_expected or getattr(self.current, "hidden", False)

    def begin_question(self) -> None:
        self.question_timed_out = False

    def follows(self, test: TestCase | None) -> None:
        """``test`` runs after the current one (in the same question): its request may go
        to the worker as soon as the current one's answer has come (None: it may not)."""
        self.following = test

    def begin_test(self, test) -> None:
        self.current = test
        self.output = ""
        self.budget_reached = False
        self.answers = []

    def own_limit(self, test) -> float:
        """The test's time limit: ``--timeout``, else the one its file stores."""
        if self.options.timeout_s is not None:
            return self.options.timeout_s
        return float(test.timeout_s or DEFAULT_TIMEOUT_S)

    def timeout_for(self, test) -> float:
        limit = self.own_limit(test)
        return short_limit(limit) if self.question_timed_out else limit

    def run(self, test, payload: dict) -> dict:
        """The worker's answer to ``payload``, checked against the kind's answer schema.
        Raises :class:`TestFailed` when agent code failed or answered out of shape."""
        self.current = test
        request = {"kind": test.kind, "payload": payload}
        limit = self.timeout_for(test)
        shortened = limit < self.own_limit(test)
        start_timeout = START_TIMEOUT_S
        if self.budget is not None:
            start_timeout = max(0.05, min(start_timeout, self.budget.remaining()))
        failed = self.worker.ready(start_timeout)
        if failed is not None:
            self.budget_reached = self.budget is not None and self.budget.reached
            return self.accept(test, failed)
        wall = wall_limit(limit) if self.worker.limits_cpu_time else limit
        capped = False
        if self.budget is not None and self.budget.remaining() < wall:
            wall, capped = max(0.0, self.budget.remaining()), True
            limit = min(limit, wall)
            if wall <= 0.05:
                self.budget_reached = True
                return self.accept(test, _error_response("timeout", self.budget.message))
        if self.hung_modules:
            request["skip_modules"] = dict(self.hung_modules)
        response = self.worker.call(
            request, wall, cpu_s=limit, on_progress=self._progress_of(test), ahead=self._ahead(test)
        )
        if _claims_framework(response) and getattr(self.worker, "suspect", False):
            response = self._fault_confirmed(test, request, wall, limit, response)
        error = response.get("error") if not response.get("ok") else None
        if isinstance(error, dict) and error.get("class") in OUT_OF_TIME:
            if capped:
                self.budget_reached = True
            else:
                self.question_timed_out = True
                if error.get("loading"):  # it will not load faster in the next test
                    self.hung_modules[str(error["loading"])] = limit
                if shortened:
                    error["message"] = (
                        f"{error.get('message', '')}; the limit was shortened because an "
                        "earlier test of this question ran out of time"
                    )
        return self.accept(test, response)

    def _fault_confirmed(self, test, request: dict, wall: float, limit: float, claim: dict):
        """The answer to ``request`` from a new worker, when the last one said that the
        framework failed after agent code may have run in it (a request before, or an
        agent file loading): agent code can change anything in its process, that claim
        included (a module it patched in an earlier test, an error class it made up).
        A new worker tells a fault of the framework before the request's first agent
        file loads; a claim it makes later is the agent's, a failure like any other."""
        if self.budget is not None and self.budget.remaining() < wall:  # the run's budget
            wall = max(0.0, self.budget.remaining())
            limit = min(limit, wall)
            if wall <= 0.05:
                self.budget_reached = True
                return _error_response("timeout", self.budget.message)
        self.worker.stop()
        again = self.worker.call(request, wall, cpu_s=limit, on_progress=self._progress_of(test))
        if not _claims_framework(again) or not getattr(self.worker, "suspect", False):
            return again
        said = bounded((claim.get("error") or {}).get("message") or "", 300)
        return _error_response(
            "exception",
            "your agent's process said that the grader's own code failed, but only after "
            "your code had run in it, and again in a new process: agent code that changes "
            f"the modules or classes the grader uses causes this ({said})",
        )

    def _ahead(self, test: TestCase):
        """What sends the following test's first request ahead (every kind's ``grade``
        first runs its ``payload``), or None. Not when a run budget is near: its time
        would be taken before it is known whether the test runs at all."""
        following, self.following = self.following, None
        if following is None or following is test:
            return None
        if getattr(kinds.get(test.kind), "JUDGED_ALONE", False):
            return None  # its judging steps the physics: no thread of ours may run meanwhile

        def send() -> None:
            try:
                payload = kinds.get(following.kind).payload(following.data)
            except Exception:  # the grader's fault, told when the test itself runs
                return
            request = {"kind": following.kind, "payload": payload}
            if self.hung_modules:
                request["skip_modules"] = dict(self.hung_modules)
            limit = self.timeout_for(following)
            wall = wall_limit(limit) if self.worker.limits_cpu_time else limit
            if self.budget is not None and self.budget.remaining() < 2 * wall + 1:
                return
            self.worker.send_ahead(request, wall, cpu_s=limit)

        return send

    def accept(self, test: TestCase, response) -> dict:
        kind = kinds.get(test.kind)
        problem = schema.problem(response, ENVELOPE)
        if problem:
            raise TestFailed(f"the worker's answer is malformed ({problem})")
        printed = response.get("output", "")
        limit = self.options.limits.output_chars + 400
        self.output = (self.output + "\n" if self.output else "") + bounded(printed, limit)
        if not response["ok"]:
            error = response.get("error") or {}
            if error.get("class") == "framework":
                raise NotGraded(bounded(error.get("message") or "the worker's framework failed"))
            raise TestFailed(error_message(error, kind.exception_hint(error)))
        answer = checked_answer(kind, response.get("result"))
        if isinstance(getattr(self, "answers", None), list):  # stand-ins may lack it
            self.answers.append(answer)
        return answer

    def _progress_of(self, test):
        if self.on_progress is None:
            return None
        return lambda progress, elapsed: self.on_progress(test, progress, elapsed)

    def close(self) -> None:
        self.worker.close()


_ANSWER_SCHEMAS: dict = {}  # a kind -> (its answer schema, schema.schema_key of it)


def checked_answer(kind, answer) -> dict:
    """``answer`` when it has the shape of the kind's answer schema; else TestFailed."""
    shape = _ANSWER_SCHEMAS.get(kind)
    if shape is None:
        answer_schema = kind.answer_schema()
        shape = _ANSWER_SCHEMAS[kind] = (answer_schema, schema.schema_key(answer_schema))
    problem = schema.problem(answer, *shape)
    if problem:
        raise TestFailed(
            f"the answer from your agent's process is malformed ({problem}), so the grader "
            "cannot read it (agent code that rewrites the grader's modules in its process "
            "causes this)"
        )
    return answer


def judge(test: TestCase, session: Session) -> Outcome:
    """The outcome of one test: passed, failed, or not graded (a grader error)."""
    try:
        outcome = kinds.get(test.kind).grade(test, session)
        if not isinstance(outcome, Outcome):
            raise TypeError(f"the kind {test.kind} returned {type(outcome).__name__}")
    except TestFailed as failure:
        outcome = Outcome(False, failure.message, details=failure.details)
    except NotGraded as fault:
        outcome = Outcome(False, grader_error_message(str(fault)), graded=False)
    except Exception as error:  # the grader's own code failed: never the student's 0
        outcome = Outcome(False, grader_error_message(describe_fault(error)), graded=False)
    if not outcome.output:
        outcome.output = getattr(session, "output", "")
    return outcome


def describe_fault(error: BaseException) -> str:
    """An exception of the grader's own code, with its last frames (for the instructor)."""
    import traceback

    frames = traceback.extract_tb(error.__traceback__)[-3:]
    where = "; ".join(f"{f.filename.rsplit('/', 1)[-1]}:{f.lineno} in {f.name}" for f in frames)
    text = f"{type(error).__name__}: {bounded(str(error), 300)}"
    return f"{text} (at {where})" if where else text


def grader_error_message(reason: str) -> str:
    return (
        "not graded: the grader failed while judging this test (a fault of the grader, "
        f"not of your code; tell your instructor): {reason}"
    )


class _ReferenceSession:
    """A session whose worker answers are the reference's (``run(payload)``): how a kind's
    default ``generate`` checks that the reference passes a test."""

    hide_expected = False

    def __init__(self, run):
        self._run = run
        self.output = ""

    def run(self, test: TestCase, payload: dict) -> dict:
        return checked_answer(kinds.get(test.kind), self._run(payload))


def reference_outcome(kind, data: dict, run) -> Outcome:
    """How the reference (answering through ``run``) does on the test ``data``."""
    test = TestCase(id="(generating)", path="", kind=data["kind"], data=data)
    try:
        return kind.grade(test, _ReferenceSession(run))
    except TestFailed as failure:
        return Outcome(False, failure.message)


def _claims_framework(response) -> bool:
    error = response.get("error") if isinstance(response, dict) else None
    return isinstance(error, dict) and error.get("class") == "framework"


def _error_response(error_class: str, message: str) -> dict:
    return {"ok": False, "error": {"class": error_class, "message": message}}


def _hook(thing, name: str):
    """``thing``'s method ``name``, or a no-op: stand-ins for a Session (a test's
    in-process one) need only ``run``, ``options`` and ``hide_expected``, and an observer
    only the methods it wants."""
    return getattr(thing, name, None) or (lambda *args: None)


def grade_question(
    question: Question, session: Session, skip_reason: str = "", on_test=None
) -> QuestionResult:
    """Grade one question's tests with ``session``'s worker (shared by the questions of a
    run: starting an interpreter per question cost a third of a full grade);
    ``on_test(question, result)`` is called as each test ends."""
    started = time.perf_counter()
    results = []
    pictured = [False]  # one picture per question: its first failed grid test
    budget = getattr(session, "budget", None)
    _hook(session, "begin_question")()
    for index, test in enumerate(question.tests):
        test_started = time.perf_counter()
        out_of_budget = False
        if skip_reason:
            outcome = Outcome(False, skip_reason)
            out_of_budget = budget is not None and skip_reason == budget.message
        elif budget is not None and budget.reached:
            outcome, out_of_budget = Outcome(False, budget.message), True
        else:
            _hook(session, "begin_test")(test)
            following = question.tests[index + 1] if index + 1 < len(question.tests) else None
            _hook(session, "follows")(following)
            outcome = judge(test, session)
            if budget is not None and getattr(session, "budget_reached", False):
                outcome, out_of_budget = Outcome(False, budget.message, outcome.output), True
            elif not outcome.passed and outcome.graded:
                with _DRAWING:
                    outcome.message = _feedback(
                        question, test, outcome.details, outcome.message, session.options, pictured
                    )
        result = TestResult(
            id=test.id,
            description=test.description,
            passed=outcome.passed,
            score=0.0,
            max_score=0.0,
            message=outcome.message,
            duration_s=time.perf_counter() - test_started,
            output=outcome.output,
            details=outcome.details,
            budget_reached=out_of_budget,
            graded=outcome.graded,
            hidden=test.hidden,
        )
        if test.hidden and question.reveal_expected and outcome.graded and not outcome.passed:
            result.revealed_message = revealed(test, session)
        results.append(result)
        if on_test is not None:
            on_test(question, result)
    score = _score(question, results)
    return QuestionResult(
        id=question.id,
        title=question.title,
        score=score,
        max_score=question.points,
        tests=results,
        note=skip_reason,
        duration_s=time.perf_counter() - started,
        source=question.source,
        extra_credit=question.extra_credit,
    )


class _ReplaySession:
    """The answers agent code gave in a test, given again in order, with the expected
    values shown: how a failed hidden test's message is told once more for the entry a
    course shows after the due date, without running agent code twice."""

    hide_expected = False

    def __init__(self, answers: list, options: Options):
        self._answers = list(answers)
        self.options = options
        self.output = ""

    def run(self, test: TestCase, payload: dict) -> dict:
        if not self._answers:
            raise NotGraded("the replay asked for more answers than the test gave")
        return self._answers.pop(0)


def revealed(test: TestCase, session) -> str:
    """The failed ``test``'s message with its expected values, judged again from the
    answers ``session`` recorded ("" when they cannot be judged again)."""
    answers = getattr(session, "answers", None)
    if not answers:
        return ""  # failed before agent code answered: nothing was expected to show
    try:
        replay: Session = _ReplaySession(answers, session.options)  # type: ignore[assignment]
        outcome = kinds.get(test.kind).grade(test, replay)
    except TestFailed as failure:
        return failure.message
    except Exception:  # the first judgement stands; this text is only a courtesy
        return ""
    return "" if outcome.passed else outcome.message


def _feedback(question, test, details: dict, message: str, options: Options, pictured) -> str:
    """For a failed grid test: a text diff in the details; for the first one of its
    question, a picture on disk too (drawing costs about 0.3 s)."""
    from autograder import pictures

    if not pictures.applies(test, details):
        return message
    try:
        details["diff"] = pictures.text_diff(test, details)
        if options.pictures_dir and (options.all_pictures or not pictured[0]):
            pictured[0] = True
            import os

            from autograder.paths import shown

            name = f"{question.id}-{os.path.splitext(test.id)[0]}"
            path = pictures.write_picture(test, details, options.pictures_dir, name)
            details["picture"] = path
            message += f"\npicture: {shown(path)}"
    except Exception as error:  # feedback must never stop grading
        details.pop("picture", None)
        message += f"\n(no picture: {type(error).__name__}: {error})"
    return message


def _score(question: Question, results: list[TestResult]) -> float:
    """Set each test's share of the question's points; return the question's score."""
    weights = [test.points for test in question.tests]
    total = sum(weights)
    for result, weight in zip(results, weights):
        share = question.points * weight / total if total else 0.0
        result.max_score = share
        result.score = share if result.passed else 0.0
    if not results:
        return 0.0
    if question.scoring == "all_or_nothing":
        all_passed = all(result.passed for result in results)
        if not all_passed:
            for result in results:
                result.score = 0.0
        return question.points if all_passed else 0.0
    return round(sum(result.score for result in results), 9)


def grade(
    questions: list[Question],
    options: Options,
    on_question=None,
    observer=None,
    worker: Worker | None = None,
) -> Report:
    """Grade questions in order; ``on_question(result)`` is called as each question ends.
    An ``observer`` (a :class:`autograder.report.TextReport`, say) hears of everything
    as it happens, through whichever of these methods it has: ``begin_question(question,
    note)``, ``test(question, result)`` as each test ends, ``end_question(result)``, and
    ``progress(test, progress, elapsed_s)`` while a test runs (``progress``: what the
    worker last reported, checked, or None). ``worker``: a :class:`Worker` already started
    (:meth:`Worker.start`), which the run closes."""
    started = time.perf_counter()
    discovery.prefetch(questions)  # the stored tests decoded while the workers start
    budget = None
    if options.total_timeout_s is not None:
        budget = RunBudget(options.total_timeout_s, options.started)
    lanes = lanes_for(questions, options.workers)
    if lanes > 1 and observer is not None:
        observer = InOrder(observer, questions)
    session = Session(options, budget, getattr(observer, "progress", None), worker)
    sessions = [session]
    if sum(len(question.tests) for question in questions) > SMALL_GRADE:
        schema.prepare(background=True)  # the compiled validator, while the worker works
    try:
        if lanes > 1:
            for _ in range(lanes - 1):
                lane = Session(options, budget, getattr(observer, "progress", None))
                lane.hung_modules = session.hung_modules  # a file that hung is not loaded again
                sessions.append(lane)
            results = _grade_in_lanes(questions, sessions, on_question, observer)
        else:
            results = _grade_all(questions, session, on_question, observer)
        worker_notes = [each.worker.note() for each in sessions]
    finally:
        for each in sessions:
            each.close()
    notes = list(options.notes)
    for note in worker_notes:
        if note and note not in notes:
            notes.append(note)
    cut = sum(test.budget_reached for question in results for test in question.tests)
    if cut and budget is not None:
        count = sum(len(question.tests) for question in results)
        notes.append(
            f"the total time limit of {budget.seconds:g} s was reached: {cut} of {count} "
            "tests were not graded"
        )
    report = Report(results, time.perf_counter() - started, notes)
    if report.not_graded:  # every report carries the notes: text, JSON, Gradescope, HTML
        report.notes.append(report.not_graded_note())
    return report


def _grade_all(questions, session, on_question, observer=None) -> list[QuestionResult]:
    finished: dict[str, QuestionResult] = {}
    results = []
    for question in questions:
        result = _grade_one(question, session, _skip_reason(question, finished, session), observer)
        finished[question.id] = result
        results.append(result)
        if on_question is not None:
            on_question(result)
    return results


def _skip_reason(question, finished: dict, session) -> str:
    budget = getattr(session, "budget", None)
    unmet = [
        dep
        for dep in question.depends_on
        if dep in finished and finished[dep].score < finished[dep].max_score
    ]
    if budget is not None and budget.reached:
        return budget.message
    if unmet:
        return f"skipped: it builds on {', '.join(unmet)}, which did not get full marks"
    return ""


def _grade_one(question, session, reason: str, observer) -> QuestionResult:
    _hook(observer, "begin_question")(question, reason)
    result = grade_question(question, session, reason, _hook(observer, "test"))
    _hook(observer, "end_question")(result)
    return result


def lanes_for(questions, workers: int) -> int:
    """How many workers grade ``questions`` at once: ``workers``, at most one per
    question, and one for a grade of fewer than :data:`LANES_MIN_TESTS` tests."""
    if workers <= 1 or sum(len(question.tests) for question in questions) < LANES_MIN_TESTS:
        return 1
    return min(workers, len(questions))


def _grade_in_lanes(questions, sessions, on_question, observer) -> list[QuestionResult]:
    """Grade ``questions`` in lanes, one per session (each with a worker of its own), at
    once: each lane takes the first question, in the questions' order, whose questions
    it builds on have ended, so a question is skipped exactly as it is when they are
    graded one after another. The results come back in the questions' order."""
    finished: dict[str, QuestionResult] = {}
    pending = list(questions)
    ids = {question.id for question in questions}
    failures: list[BaseException] = []
    changed = threading.Condition()

    def ready(question) -> bool:
        return all(dep in finished or dep not in ids for dep in question.depends_on)

    def lane(session) -> None:
        while True:
            with changed:
                while True:
                    if failures or not pending:
                        return
                    question = next((each for each in pending if ready(each)), None)
                    if question is not None:
                        pending.remove(question)
                        reason = _skip_reason(question, finished, session)
                        break
                    changed.wait()
            try:
                result = _grade_one(question, session, reason, observer)
                if on_question is not None:
                    with changed:
                        on_question(result)
            except BaseException as error:  # the grader's own: raised where grading began
                with changed:
                    failures.append(error)
                    changed.notify_all()
                return
            with changed:
                finished[question.id] = result
                changed.notify_all()

    threads = [threading.Thread(target=lane, args=(each,), daemon=True) for each in sessions[1:]]
    for thread in threads:
        thread.start()
    try:
        lane(sessions[0])
    except BaseException as error:  # KeyboardInterrupt, say: the other lanes take no more
        with changed:
            failures.append(error)
            changed.notify_all()
        raise
    for thread in threads:
        thread.join()
    if failures:
        raise failures[0]
    return [finished[question.id] for question in questions]


class InOrder:
    """An observer's events from questions graded at once, passed on in the questions'
    order: the first question that has not ended is told as it runs (each test's line as
    it ends, its progress); a later question's events wait until every question before it
    has ended, then come at once."""

    def __init__(self, observer, questions):
        self.observer = observer
        self.order = [question.id for question in questions]
        self.question_of = {id(test): q.id for q in questions for test in q.tests}
        self.head = 0  # the index in ``order`` of the question told as it runs
        self.waiting: dict[str, list] = {}  # a later question's events, as they came
        self.ended: set[str] = set()
        self.lock = threading.RLock()
        if getattr(observer, "progress", None) is None:
            self.progress = None  # nothing asks the worker for it

    def _event(self, question_id: str, name: str, *args) -> None:
        with self.lock:
            if self.head < len(self.order) and self.order[self.head] == question_id:
                _hook(self.observer, name)(*args)
            else:
                self.waiting.setdefault(question_id, []).append((name, args))
            if name == "end_question":
                self.ended.add(question_id)
            while self.head < len(self.order) and self.order[self.head] in self.ended:
                self.head += 1
                if self.head < len(self.order):
                    for waited, waited_args in self.waiting.pop(self.order[self.head], []):
                        _hook(self.observer, waited)(*waited_args)

    def begin_question(self, question, note: str = "") -> None:
        self._event(question.id, "begin_question", question, note)

    def test(self, question, result) -> None:
        self._event(question.id, "test", question, result)

    def end_question(self, result) -> None:
        self._event(result.id, "end_question", result)

    def progress(self, test, progress, elapsed_s: float) -> None:
        with self.lock:  # only the question told as it runs shows its progress
            if (
                self.head < len(self.order)
                and self.question_of.get(id(test)) == self.order[self.head]
            ):
                _hook(self.observer, "progress")(test, progress, elapsed_s)
