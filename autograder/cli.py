"""Command line of the grader: ``python autograder.py`` and ``python -m autograder``.

Kept light: parsing flags and printing help import nothing beyond the standard library.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from autograder.errors import GraderError
from autograder.instructor import VERBS
from autograder.paths import ROOT, STUDENT_DIR, TEST_DIR, find_agent_folder, shown
from autograder.sandbox.limits import MEMORY_MB, MIN_MEMORY_MB, OUTPUT_CHARS, Limits

EXIT_PASSED, EXIT_FAILED, EXIT_ERROR = 0, 1, 2
HIDDEN_SHARE = 0.5  # of --total-timeout, at most, for making hidden tests


class _Parser(argparse.ArgumentParser):
    """argparse that answers a bad flag with the usage and the list of questions (exit 2)."""

    test_dir = TEST_DIR

    def error(self, message):
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        _print_question_list(self.test_dir, sys.stderr)
        raise SystemExit(EXIT_ERROR)


def _print_question_list(test_dir: str, stream) -> None:
    from autograder import discovery

    ids = discovery.question_ids(test_dir)
    if ids:
        stream.write(f"questions: {' '.join(ids)}\n")


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(
            f"{text!r}: the time limit must be a finite number of seconds above 0"
        )
    return value


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 8:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of workers from 1 to 8")
    return value


def default_workers() -> int:
    """Two workers on a machine (or a container's share of one) with two cores or more."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


def _memory_mb(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of MB") from None
    if value != 0 and value < MIN_MEMORY_MB:
        raise argparse.ArgumentTypeError(
            f"{value} MB is too little for the worker to start (Python, numpy and pymunk "
            f"need about 150 MB); give at least {MIN_MEMORY_MB}, or 0 for no limit"
        )
    return value


def _characters(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value}: the count of characters cannot be negative")
    return value


def build_parser(prog: str = "autograder.py") -> argparse.ArgumentParser:
    parser = _Parser(
        prog=prog,
        description="Grade the reinforcement learning agents in student/ (or another folder).",
        epilog="Exit codes: 0 every test passed, 1 some test failed, 2 the grader could not "
        "run or could not grade some test.",
    )
    parser.add_argument(
        "-q",
        "--question",
        action="append",
        metavar="QUESTION",
        help="grade only this question (repeatable, or comma-separated: -q q1,q2)",
    )
    parser.add_argument(
        "-t",
        "--test",
        metavar="TEST_FILE",
        help="run one test file, from anywhere (one point by default)",
    )
    parser.add_argument(
        "--student-dir",
        default=None,
        metavar="DIR",
        help="the folder of agent files to grade (default: student/)",
    )
    parser.add_argument(
        "--test-dir",
        default=None,
        metavar="DIR",
        help="the folder of questions (default: test_cases/)",
    )
    parser.add_argument("--json", metavar="PATH", help="also write a JSON report ('-': stdout)")
    parser.add_argument("--no-color", action="store_true", help="no colour in the report")
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="show what agent code printed for every test, not only failed ones "
        "(and pip's output if setting up)",
    )
    parser.add_argument("--list", action="store_true", help="list the questions and exit")
    parser.add_argument(
        "--course",
        metavar="FILE",
        help="the course file to follow (a path, a profile's name such as classic-2025, "
        "or 'none'; default: course.json beside autograder.py, if there is one)",
    )
    parser.add_argument(
        "--about", metavar="QUESTION", help="print what a question asks (its write-up) and exit"
    )
    parser.add_argument(
        "--timeout",
        type=_seconds,
        metavar="SECONDS",
        help="time limit per test, instead of each test's own",
    )
    parser.add_argument(
        "--total-timeout",
        type=_seconds,
        metavar="SECONDS",
        help="time limit of the whole run: when it is reached, grading stops and every "
        "report marks the tests left as not graded (exit code 1)",
    )
    parser.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="grade up to N questions at once, each with a worker process of its own "
        "(default: 2 on a machine with two cores or more, for grades of 12 tests or "
        "more; 1 grades one question after another); limits and scores are the same",
    )
    parser.add_argument(
        "--memory-mb",
        type=_memory_mb,
        default=MEMORY_MB,
        metavar="MB",
        help=f"memory limit of the agent's process ({MEMORY_MB}; 0: none)",
    )
    parser.add_argument(
        "--output-chars",
        type=_characters,
        default=OUTPUT_CHARS,
        metavar="N",
        help=f"characters of an agent's printed output kept per test ({OUTPUT_CHARS})",
    )
    parser.add_argument("--junit", metavar="PATH", help="also write a JUnit XML report")
    parser.add_argument("--html", metavar="PATH", help="also write a self-contained HTML report")
    parser.add_argument(
        "--markdown", metavar="PATH", help="also append a Markdown summary (a CI job summary)"
    )
    parser.add_argument(
        "--feedback-dir",
        default="feedback",
        metavar="DIR",
        help="where pictures of failed grid tests go (feedback/)",
    )
    parser.add_argument("--no-pictures", action="store_true", help="no pictures of failed tests")
    parser.add_argument(
        "--all-pictures",
        action="store_true",
        help="a picture for every failed grid test, not only the first of each question",
    )
    parser.add_argument("--gradescope", metavar="PATH", help="also write a Gradescope results.json")
    parser.add_argument(
        "--hidden",
        type=int,
        metavar="SEED",
        help="also grade hidden tests generated now from the reference",
    )
    parser.add_argument(
        "--self-test",
        action="store_true",
        help="set up with the dev extra and run the framework's own tests "
        "(arguments after it go to pytest)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    started = time.monotonic()  # --total-timeout counts from here
    _tolerant_streams()
    _stop_cleanly_when_terminated()
    try:
        return _main(argv, started)
    except BrokenPipeError:  # the report was piped into head or less, which closed early
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("rlgrade: interrupted", file=sys.stderr)
        return 130


def _stop_cleanly_when_terminated() -> None:
    """SIGTERM (a batch timeout, a CI runner giving up) unwinds like Ctrl+C, so that the
    worker and what agent code started are stopped and its slot removed on the way."""
    import signal

    def interrupt(_signal, _frame):
        raise KeyboardInterrupt

    if hasattr(signal, "SIGTERM"):
        try:
            signal.signal(signal.SIGTERM, interrupt)
        except ValueError:  # not the main thread
            pass


def _tolerant_streams() -> None:
    """Where stdout or stderr cannot encode every character (a Windows console redirected
    to a file writes cp1252), write what agent code printed with escapes instead of
    failing on the first character it cannot encode."""
    for stream in (sys.stdout, sys.stderr):
        encoding = (getattr(stream, "encoding", "") or "").lower().replace("-", "")
        if encoding != "utf8" and hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, OSError):
                pass


def _main(argv: list[str] | None, started: float | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in VERBS:
        from autograder import instructor

        return instructor.main(argv)
    pytest_args = []
    if "--self-test" in argv:
        position = argv.index("--self-test")
        argv, pytest_args = argv[: position + 1], argv[position + 1 :]
    parser = build_parser()
    _Parser.test_dir = _peek_test_dir(argv)
    args = parser.parse_args(argv)
    try:
        if args.list and args.about is not None:
            raise GraderError("--list and --about: give one of them")
        if args.list:
            return _list(args)
        if args.about is not None:
            return _about(args)
        from environments import bootstrap

        if not bootstrap.set_up("rlgrade", dev=args.self_test, verbose=args.verbose):
            return EXIT_ERROR
        if args.self_test:
            return _self_test(pytest_args)
        return _grade(args, started)
    except GraderError as error:
        print(f"rlgrade: {error.describe()}", file=sys.stderr)
        if not getattr(args, "reports_begun", False):  # never over a grade's own reports
            _error_reports(args, error.describe())
        return EXIT_ERROR


def _error_reports(args, reason: str) -> None:
    """Every report asked for, when grading could not run: what it could not do, and
    nothing graded (a CI job reading the JSON or JUnit file finds the reason there)."""
    if getattr(args, "gradescope", None):
        _gradescope_error(args.gradescope, reason)
    wanted = [(flag, getattr(args, flag, None)) for flag in ("json", "junit", "markdown", "html")]
    wanted = [(flag, path) for flag, path in wanted if path]
    if not wanted:
        return
    from autograder import report
    from autograder.results import Report

    empty = Report(questions=[], duration_s=0.0, notes=[f"not graded: {reason}"])
    writers = {
        "json": report.write_json,
        "junit": lambda _empty, path: report.write_text(path, _junit_error(reason)),
        "markdown": report.write_markdown,
        "html": report.write_html,
    }
    for flag, path in wanted:
        try:
            writers[flag](empty, path)
        except OSError:
            pass  # the path itself may be what went wrong: stderr says so


def _junit_error(reason: str) -> str:
    """JUnit XML of a grade that could not run: one test in error, with the reason."""
    from xml.etree import ElementTree

    from autograder.display import printable

    suites = ElementTree.Element("testsuites", tests="1", failures="0", errors="1", time="0")
    suite = ElementTree.SubElement(suites, "testsuite", name="rlgrade", tests="1", errors="1")
    case = ElementTree.SubElement(suite, "testcase", classname="rlgrade", name="grading")
    ElementTree.SubElement(case, "error", message=printable(reason)).text = printable(reason)
    return ElementTree.tostring(suites, encoding="unicode", xml_declaration=True) + "\n"


def _gradescope_error(path: str, reason: str) -> None:
    """Gradescope shows results.json even when grading could not run: say why there."""
    import json

    from autograder.report import write_text

    results = {
        "score": 0.0,
        "execution_time": 0.0,
        "tests": [],
        "output": f"The autograder could not grade this submission: {reason}",
    }
    try:
        write_text(path, json.dumps(results, indent=2) + "\n")
    except OSError:
        pass  # the path itself is what went wrong: the error on stderr says so


def _peek_test_dir(argv):
    for index, arg in enumerate(argv):
        if arg == "--test-dir" and index + 1 < len(argv):
            return argv[index + 1]
        if arg.startswith("--test-dir="):
            return arg.split("=", 1)[1]
    return TEST_DIR


def _course(args):
    """The course file grading follows (``--course``, else course.json), or None."""
    from autograder import course

    return course.active(getattr(args, "course", None))


def _list(args) -> int:
    from autograder import discovery
    from autograder.report import points

    test_dir = args.test_dir or TEST_DIR
    found = _course(args)
    if found is None:
        rows = [(q, t, v, False) for q, t, v in discovery.question_titles(test_dir)]
    else:
        rows = found.titles(test_dir)
    if not rows:
        raise discovery.no_questions(test_dir)
    for qid, title, value, is_extra in rows:
        unit = "point " if value == 1 else "points"
        extra = " (extra credit)" if is_extra else ""
        print(f"{qid:<6} {points(value):>4} {unit}  {title}{extra}")
    return EXIT_PASSED


def _about(args) -> int:
    from autograder import discovery, writeup

    test_dir = args.test_dir or TEST_DIR
    course = _course(args)
    if course is not None:
        entry = course.entry(args.about)
        if entry is None:
            raise GraderError(f"no question {args.about!r}; the questions: {' '.join(course.ids)}")
        question = course.questions(test_dir, [entry.id])[0]
        found = course.writeup(test_dir, question)
        if found is None:
            raise GraderError(
                "this question has no write-up", shown(writeup.path_of(test_dir, entry.source))
            )
        sys.stdout.write(writeup.to_terminal(found))
        return EXIT_PASSED
    ids = discovery.question_ids(test_dir)
    about = discovery.known_id(args.about, ids)  # Q6 is q6, as with -q
    if about not in ids:
        raise GraderError(f"no question {args.about!r}; the questions: {' '.join(ids)}")
    found = writeup.load(test_dir, about)
    if found is None:
        raise GraderError("this question has no write-up", shown(writeup.path_of(test_dir, about)))
    sys.stdout.write(writeup.to_terminal(found))
    return EXIT_PASSED


def _self_test(pytest_args: list[str]) -> int:
    """The suite, on every core (pytest-xdist) unless the arguments choose (``-n 0``,
    ``-p no:xdist``) or xdist is not installed: one process more than this process may
    use cores, since a sixth of the suite's time is spent waiting (agent code that sleeps,
    wall-clock guards, pip writing files, the browser), which the extra one fills."""
    import importlib.util
    import subprocess

    chosen = any(a == "no:xdist" or a.startswith(("-n", "--numprocesses")) for a in pytest_args)
    if not chosen and importlib.util.find_spec("xdist") is not None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
        processes = os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS") or str(
            (cores or os.cpu_count() or 1) + 1
        )  # xdist's own variable for -n auto still chooses
        pytest_args = ["-n", processes, "--dist", "worksteal", *pytest_args]
    command = [sys.executable, "-m", "pytest", os.path.join(ROOT, "tests"), *pytest_args]
    return subprocess.run(command, cwd=ROOT, check=False).returncode


def _selected(args) -> list[str] | None:
    if args.question is None:
        return None
    chosen = [part.strip() for value in args.question for part in value.split(",")]
    chosen = [part for part in chosen if part]
    if not chosen:  # -q '' is a selection of nothing, not of everything
        raise GraderError(
            "-q names no question; the questions are " + ", ".join(_question_ids(args))
        )
    return chosen


def _question_ids(args) -> list[str]:
    from autograder import discovery

    return discovery.question_ids(args.test_dir or TEST_DIR)


REPORT_FLAGS = ("json", "junit", "html", "markdown", "gradescope")


def check_report_path(flag: str, path: str) -> None:
    """GraderError unless a report can be written at ``path`` (the value of ``flag``):
    said before grading, not after it, when the report would be lost."""
    target = os.path.abspath(path)
    folder = os.path.dirname(target)
    if os.path.isdir(target):
        raise GraderError(f"{flag} names a folder; give the path of a file to write", path)
    if not os.path.isdir(folder):
        raise GraderError(f"{flag}: the folder {shown(folder)} does not exist", path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise GraderError(f"{flag}: this user cannot write in the folder {shown(folder)}", path)


def _write_reports(args, result, course, questions) -> None:
    from autograder import report

    def written(flag: str, path: str, write) -> None:
        try:
            write()
        except OSError as error:  # the disk filled up, the folder went away meanwhile
            raise GraderError(
                f"--{flag}: the report could not be written ({error.strerror or error})", path
            ) from None

    if args.json:
        written("json", args.json, lambda: report.write_json(result, args.json))
    if args.junit:
        written("junit", args.junit, lambda: report.write_junit(result, args.junit))
    if args.html:
        from autograder import writeup

        if course is None:
            pages = writeup.html_fragments(args.test_dir or TEST_DIR, [q.id for q in questions])
        else:
            pages = course.writeups_html(args.test_dir or TEST_DIR, questions)
        written("html", args.html, lambda: report.write_html(result, args.html, writeups=pages))
    if args.markdown:
        written("markdown", args.markdown, lambda: report.write_markdown(result, args.markdown))
    if args.gradescope:
        written(
            "gradescope", args.gradescope, lambda: report.write_gradescope(result, args.gradescope)
        )


def _grade(args, started: float | None = None) -> int:
    for flag in REPORT_FLAGS:
        path = getattr(args, flag, None)
        if path and path != "-":
            check_report_path(f"--{flag}", path)
    student_dir = os.path.abspath(args.student_dir) if args.student_dir else STUDENT_DIR
    if os.path.exists(student_dir) and not os.path.isdir(student_dir):
        raise GraderError(
            "--student-dir names a file; give the folder that holds the agent files",
            shown(student_dir),
        )
    if not os.path.isdir(student_dir):
        raise GraderError("the student folder does not exist", shown(student_dir))
    student_dir = find_agent_folder(student_dir)
    from autograder.sandbox.grader import Worker

    limits = Limits(memory_mb=args.memory_mb, output_chars=args.output_chars)
    worker = Worker(student_dir, limits)
    try:
        worker.start()  # it boots while the grader reads the test files
        return _grade_with(worker, limits, args, student_dir, started)
    finally:
        worker.close()  # grading closed it already, unless grading never began


def _grade_with(worker, limits: Limits, args, student_dir: str, started: float | None) -> int:
    from autograder import discovery, grading, report

    course = None
    if args.test:
        questions = [discovery.single_test(args.test, args.test_dir or TEST_DIR)]
    else:
        course = _course(args)
        if course is None:
            questions = discovery.discover(args.test_dir or TEST_DIR, _selected(args))
        else:
            questions = course.questions(args.test_dir or TEST_DIR, _selected(args))
    notes = []
    if args.hidden is not None:
        from autograder import hidden
        from autograder.paths import REFERENCE_DIR

        deadline = None
        if args.total_timeout is not None:  # the stored tests get at least half of it
            deadline = (started or time.monotonic()) + args.total_timeout * HIDDEN_SHARE
        left = hidden.hidden_tests(questions, args.hidden, REFERENCE_DIR, deadline)
        if left:
            notes.append(
                f"{left} tests got no hidden sibling: making them took more than "
                f"{HIDDEN_SHARE:.0%} of the total time limit"
            )
    to_stdout = args.json == "-"
    line = report.ProgressLine(sys.stderr) if report.ProgressLine.wanted(sys.stderr) else None
    text = report.TextReport(
        stream=sys.stderr if to_stdout else sys.stdout,
        color=False if args.no_color else None,
        progress_line=line,
        verbose=args.verbose,
    )
    text.write(f"Grading {shown(student_dir)}")
    text.write()
    options = grading.Options(
        agent_dir=student_dir,
        timeout_s=args.timeout,
        limits=limits,
        pictures_dir=None if args.no_pictures else args.feedback_dir,
        all_pictures=args.all_pictures,
        total_timeout_s=args.total_timeout,
        workers=args.workers if args.workers is not None else default_workers(),
        started=started,
        notes=notes,
    )
    result = grading.grade(questions, options, observer=text, worker=worker)
    result.course = course
    text.total(result)
    args.reports_begun = True
    _write_reports(args, result, course, questions)
    if result.not_graded:
        print(f"rlgrade: {result.not_graded_note()}", file=sys.stderr)
        return EXIT_ERROR
    return EXIT_PASSED if result.all_passed else EXIT_FAILED
