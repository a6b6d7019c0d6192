"""``python -m autograder batch SUBMISSIONS --csv grades.csv``: grade a class.

Every submission (a folder or a zip) is graded by a grader process, several at once with
``-j``, and gets one CSV row as soon as it is graded; a second run skips the rows
already written. Each of the ``-j`` slots keeps one grader process (:class:`Server`) for
the submissions it grades one after the other: the grader's start (the interpreter, its
modules, numpy and pymunk where the grader replays a crawler) is paid once per slot,
while every submission still gets a worker process of its own, with its own user and
folder, as a grade from the command line does. A grader process that outlives a
submission's ``--timeout`` is killed and replaced.
"""

from __future__ import annotations

import csv
import json
import os
import queue
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor, as_completed

from autograder import course
from autograder.display import plural
from autograder.errors import GraderError
from autograder.paths import AGENT_FILE_NAMES, ROOT, find_agent_folder, shown

HELP = "grade a folder of submissions into a CSV"


def add_arguments(parser) -> None:
    parser.add_argument("submissions", metavar="SUBMISSIONS_DIR")
    parser.add_argument("--csv", required=True, metavar="PATH", help="the gradebook to write")
    parser.add_argument("-j", "--jobs", type=_jobs, default=1, help="submissions at once (1)")
    parser.add_argument("-q", "--question", action="append", help="grade only these questions")
    parser.add_argument(
        "--timeout",
        type=_timeout,
        default=900,
        help="seconds per submission (900): its grader stops a little before, with a report",
    )
    parser.add_argument(
        "--memory-mb",
        type=_memory_mb,
        metavar="MB",
        help="memory limit of each submission's agent process (0: none; default: autograder.py's)",
    )
    course.add_argument(parser, "its numbers and leaderboard are the gradebook's columns")


def _memory_mb(text: str) -> int:
    """``--memory-mb``: autograder.py's own check."""
    from autograder.cli import _memory_mb as check

    return check(text)


MAX_TIMEOUT = 7 * 24 * 3600  # seconds; far more would overflow the waits' clocks


def _timeout(text: str) -> float:
    """``--timeout``: autograder.py's own check of a time limit, and at most a week."""
    import argparse

    from autograder.cli import _seconds

    value = _seconds(text)
    if value > MAX_TIMEOUT:
        raise argparse.ArgumentTypeError(
            f"{text!r}: the time limit must be at most {MAX_TIMEOUT} seconds (a week)"
        )
    return value


def _jobs(text: str) -> int:
    """``-j``: a whole number of submissions at once, 1 or more (as autograder.py's
    ``--workers``, without its cap of 8: each slot grades with one worker)."""
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number of submissions at once, 1 or more"
        )
    return value


def check_csv_path(csv_path: str) -> None:
    """A GraderError naming ``csv_path`` unless a gradebook can be written there: its
    folder exists, and it is not itself a folder. Checked before anything is graded."""
    if os.path.isdir(csv_path):
        raise GraderError("the gradebook (--csv) is a folder, not a file", shown(csv_path))
    folder = os.path.dirname(os.path.abspath(csv_path))
    if not os.path.exists(folder):
        raise GraderError(f"the gradebook's folder {shown(folder)} does not exist", shown(csv_path))
    if not os.path.isdir(folder):
        raise GraderError(
            f"the gradebook's folder {shown(folder)} is not a folder", shown(csv_path)
        )


def budget_within(timeout: float) -> float:
    """The whole-run budget (``--total-timeout``) of a grader that must end within
    ``timeout`` seconds: a margin for starting it and writing its report."""
    return max(1.0, timeout - max(10.0, 0.05 * timeout))


_SLOT = threading.local()  # .server: the grader process of the batch slot of this thread


def grade_folder(project: str, student_dir: str, extra=(), timeout: float = 900) -> dict:
    """Grade ``student_dir`` with the grader of ``project``: in a fresh process, or in the
    grader process this thread's batch slot keeps (a :class:`Server`), either way a grade
    that stops before ``timeout`` (what is left is marked not graded in its report) and
    is killed at ``timeout`` if it has not ended by then."""
    server = getattr(_SLOT, "server", None)
    if server is not None and server.project != project:
        server = None
    with tempfile.TemporaryDirectory() as scratch:
        report = os.path.join(scratch, "report.json")
        arguments = [
            "--student-dir",
            student_dir,
            "--json",
            report,
            "--no-color",
            "--no-pictures",  # a gradebook needs scores, not pictures in the project folder
            "--workers",  # batch's own -j shares the cores among submissions
            "1",
            "--total-timeout",
            f"{budget_within(timeout):g}",
            *extra,
        ]
        if server is not None:
            code, stderr = server.grade(arguments, timeout)
        else:
            command = [sys.executable, os.path.join(project, "autograder.py"), *arguments]
            result = subprocess.run(
                command, cwd=project, capture_output=True, text=True, timeout=timeout
            )
            code, stderr = result.returncode, result.stderr
        # Exit 2 with a report: graded, but some test was not (a grader error).
        if code not in (0, 1, 2) or not os.path.exists(report):
            reason = (stderr.strip().splitlines() or ["no report"])[-1]
            raise GraderError(f"grading failed: {reason}", shown(student_dir))
        with open(report, encoding="utf-8") as handle:
            return json.load(handle)


_SERVE = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from autograder.instructor.batch import serve; sys.exit(serve())"
)


class Server:
    """One grader process kept for a batch slot: it grades submission after submission,
    each as ``python autograder.py ARGUMENTS`` would (:func:`serve`), so each gets a
    worker, a user and a folder of its own. The grader's own start is paid once."""

    def __init__(self, project: str = ROOT):
        self.project = project
        self.process: subprocess.Popen | None = None
        self._replies: queue.Queue | None = None  # the running process's lines

    def _start(self) -> subprocess.Popen:
        process = subprocess.Popen(
            [sys.executable, "-c", _SERVE, self.project],
            cwd=self.project,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            encoding="utf-8",
        )
        replies: queue.Queue = queue.Queue()

        def read(stream=process.stdout) -> None:
            for line in stream:
                replies.put(line)
            replies.put(None)

        threading.Thread(target=read, daemon=True).start()
        self.process, self._replies = process, replies
        return process

    def grade(self, arguments: list[str], timeout: float) -> tuple[int, str]:
        """``(exit code, stderr)`` of grading with ``arguments``; raises
        subprocess.TimeoutExpired (the process killed) after ``timeout`` seconds."""
        process = self.process
        if process is None or process.poll() is not None:
            process = self._start()
        assert process.stdin is not None and self._replies is not None
        try:
            process.stdin.write(json.dumps({"argv": arguments}) + "\n")
            process.stdin.flush()
        except OSError:
            self.close()
            return 3, "the batch's grader process ended"
        try:
            line = self._replies.get(timeout=timeout)
        except queue.Empty:
            self.close()
            raise subprocess.TimeoutExpired(arguments, timeout) from None
        if line is None:
            self.close()
            return 3, "the batch's grader process ended"
        reply = json.loads(line)
        return int(reply["code"]), str(reply["stderr"])

    def close(self) -> None:
        process, self.process = self.process, None
        if process is None:
            return
        if process.poll() is None:
            process.kill()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover
            pass
        for stream in (process.stdin, process.stdout):
            try:
                if stream is not None:
                    stream.close()
            except OSError:
                pass


def serve() -> int:
    """A :class:`Server`'s process: reads ``{"argv": [...]}`` lines, grades each with the
    command line's own code (its text report and messages kept apart, never mixed with
    the replies), and answers ``{"code", "stderr"}`` (stderr's last 4,000 characters)."""
    import io
    import traceback

    from autograder import cli

    replies = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())  # nothing else can write into the replies
    os.close(devnull)
    for line in sys.stdin:
        request = json.loads(line)
        out, err = io.StringIO(), io.StringIO()
        sys.stdout, sys.stderr = out, err
        try:
            code = cli.main(list(request["argv"]))
        except SystemExit as done:  # argparse's errors
            code = done.code if isinstance(done.code, int) else 2
        except BaseException:  # the grader's own failure: this submission's row says so
            code = 3
            err.write(traceback.format_exc())
        finally:
            sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
        replies.write(json.dumps({"code": code, "stderr": err.getvalue()[-4000:]}) + "\n")
        replies.flush()
    return 0


def submissions_in(folder: str) -> list[tuple[str, str]]:
    """``(identifier, path)`` of every submission: each subfolder and each zip file."""
    if not os.path.isdir(folder):
        raise GraderError("the submissions folder does not exist", shown(folder))
    found = []
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if name.startswith("."):
            continue
        if os.path.isdir(path):
            found.append((name, path))
        elif name.endswith(".zip"):
            found.append((name[:-4], path))
    return found


def _unpacking_order(member) -> tuple[bool, bool]:
    name = member.filename.replace("\\", "/")
    return (name.rsplit("/", 1)[-1] not in AGENT_FILE_NAMES, not name.endswith(".py"))


def _unpack(path: str, scratch: str) -> str:
    """A submission's folder: ``path`` itself, or a zip unpacked into ``scratch`` within
    the limits the worker's copy keeps (files, bytes of each and in all: a small zip
    may unpack to gigabytes). Names written with backslashes (as some Windows tools
    write them) are folders; a member that would land outside, or a symbolic link, is
    left out."""
    from autograder.sandbox.slot import MAX_FILE_BYTES, MAX_FILES, MAX_TOTAL_BYTES

    if os.path.isdir(path):
        return path
    target = os.path.join(scratch, "submission")
    os.makedirs(target)
    files, room = 0, MAX_TOTAL_BYTES
    with zipfile.ZipFile(path) as archive:
        # The agent files first, then other Python files, then the rest: a zip's other
        # folders (.git, a venv) must not use up the limits before the agent files come
        members = sorted(archive.infolist(), key=_unpacking_order)
        for member in members:
            name = os.path.normpath(member.filename.replace("\\", "/"))
            if name.startswith(("..", "/")) or os.path.isabs(name) or name == ".":
                continue  # no member may land outside the folder
            if stat.S_ISLNK(member.external_attr >> 16):
                continue  # a link's target as a file's text would be graded as code
            destination = os.path.join(target, name)
            if member.is_dir() or member.filename.endswith("\\"):
                os.makedirs(destination, exist_ok=True)
                continue
            if files >= MAX_FILES or member.file_size > min(MAX_FILE_BYTES, room):
                continue
            files, room = files + 1, room - member.file_size
            try:
                os.makedirs(os.path.dirname(destination), exist_ok=True)
                with archive.open(member) as source, open(destination, "wb") as out:
                    shutil.copyfileobj(source, out)  # zipfile stops at the declared size
            except (OSError, zipfile.BadZipFile, EOFError, RuntimeError):
                # a member over a file of the same name, corrupt, or encrypted: left out
                if os.path.isfile(destination):
                    os.unlink(destination)
    return target


def grade_submission(
    identifier: str,
    path: str,
    questions,
    timeout: float,
    course_file: str | None = None,
    memory_mb: int | None = None,
) -> dict:
    started = time.perf_counter()
    row = {"id": identifier, "scores": {}, "total": 0.0, "status": "graded"}
    try:
        with tempfile.TemporaryDirectory() as scratch:
            folder = _unpack(path, scratch)
            folder = find_agent_folder(folder)
            if not any(name.endswith(".py") for name in os.listdir(folder)):
                row["status"] = "error: no agent files (.py) in the submission"
            extra = ["-q", ",".join(questions)] if questions else []
            extra += ["--course", course_file or course.NONE]
            if memory_mb is not None:
                extra += ["--memory-mb", str(memory_mb)]
            report = grade_folder(ROOT, folder, extra, timeout)
            row["scores"] = {q["id"]: q["score"] for q in report["questions"]}
            row["leaderboard"] = {e["name"]: e["value"] for e in report.get("leaderboard", [])}
            row["total"] = report["score"]
            row["max"] = report["max_score"]
            reason = why_questions_failed(report)
            missing = [t for q in report["questions"] for t in q["tests"]]
            missing = [t for t in missing if t.get("status") == "not_graded"]
            if missing and row["status"] == "graded":
                row["status"] = (
                    f"error: {len(missing)} test{'s' if len(missing) > 1 else ''} not graded "
                    "(a grader error, not the submission's)"
                )
            elif reason and row["status"] == "graded":
                row["status"] = f"graded; {reason}"
    except zipfile.BadZipFile:
        row["status"] = "error: not a valid zip file"
    except subprocess.TimeoutExpired:
        row["status"] = f"error: grading took longer than {timeout:g} s"
        from autograder.sandbox import slot

        slot.reclaim()  # the killed grader's worker slot: its processes and files
    except GraderError as error:
        row["status"] = f"error: {error.reason}"
    except OSError as error:
        row["status"] = f"error: {error}"
    row["duration_s"] = time.perf_counter() - started
    return row


REASON_CHARS = 200  # of each message in a gradebook cell


def why_questions_failed(report: dict) -> str:
    """The reasons a graded submission lost whole questions, for its gradebook row.

    A question all of whose tests failed with one message (a file that does not import,
    a process that ends as its file loads, a method left unwritten) names that message,
    as ``q1, q4: message``; a message must be shared by at least two tests, so that a
    single wrong number is not taken for a reason. "" when there is none."""
    by_message: dict[str, list[str]] = {}
    tests: dict = {}
    for question in report["questions"]:
        if not question["tests"] or any(t["passed"] for t in question["tests"]):
            continue
        firsts = {(t["message"] or "").strip().partition("\n")[0] for t in question["tests"]}
        message = firsts.pop() if len(firsts) == 1 else ""
        if message and not message.startswith("skipped:"):
            by_message.setdefault(message, []).append(question["id"])
            tests[message] = tests.get(message, 0) + len(question["tests"])
    reasons = []
    for message, ids in by_message.items():
        if tests[message] >= 2:
            if len(message) > REASON_CHARS:
                message = message[: REASON_CHARS - 3] + "..."
            reasons.append(f"{', '.join(ids)}: {message}")
    return " | ".join(reasons)


def run(args) -> int:
    questions = [q for v in args.question or [] for q in v.split(",") if q] or None
    chosen = course.chosen_file(getattr(args, "course", None))
    return batch(
        args.submissions, args.csv, args.jobs, questions, args.timeout, chosen, args.memory_mb
    )


def columns(questions=None, course_file: str | None = None) -> tuple[list[str], list[str]]:
    """The gradebook's question columns and leaderboard columns: the course file's
    numbers and leaderboard where there is one (autograder.course), else test_cases/'s."""
    from autograder import discovery
    from autograder.paths import TEST_DIR

    wanted = {q.casefold() for q in questions or []}
    found = course.load(course_file) if course_file else None
    if found is None:
        ids, boards = discovery.question_ids(TEST_DIR), []
    else:
        found.check(TEST_DIR)
        ids, boards = found.ids, [board.name for board in found.leaderboard]
    return [q for q in ids if not wanted or q.casefold() in wanted], boards


def _resumed(csv_path: str, header: list[str]) -> tuple[set, set]:
    """The submissions an existing gradebook has rows of (not graded again), and those
    whose row is an error. A file whose columns are not these is refused: rows appended
    to it would be read under the wrong columns."""
    done: set = set()
    errors: set = set()
    if not os.path.exists(csv_path) or os.path.getsize(csv_path) == 0:
        return done, errors  # a new gradebook (or one whose batch ended before a row)
    try:
        with open(csv_path, newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            found = next(reader, None)
            if found != header:
                shown_header = ",".join(found or [])[:200] or "nothing"
                raise GraderError(
                    "this file is not a gradebook of these columns, so no row is added to "
                    f"it: its first line is {shown_header!r}, where this batch writes "
                    f"{','.join(header)!r}; give another --csv path (or the same questions "
                    "and course as the batch that began it)",
                    csv_path,
                )
            for row in reader:
                if not row:
                    continue
                done.add(row[0])
                if len(row) == len(header) and row[-1].startswith("error"):
                    errors.add(row[0])
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise GraderError(f"the gradebook cannot be read ({error})", csv_path) from None
    return done, errors


def batch(
    folder: str,
    csv_path: str,
    jobs: int = 1,
    questions=None,
    timeout: float = 900,
    course_file: str | None = None,
    memory_mb: int | None = None,
) -> int:
    """Grade every submission of ``folder`` into ``csv_path`` (``course_file``: the
    course to follow, None for none; ``memory_mb``: each grade's memory limit, None
    for autograder.py's default)."""
    check_csv_path(csv_path)
    ids, boards = columns(questions, course_file)
    header = ["submission", *ids, "total", *boards, "duration_s", "status"]
    done, errors = _resumed(csv_path, header)
    todo = [(i, p) for i, p in submissions_in(folder) if i not in done]
    from autograder.sandbox.grader import hide_from_others

    hide_from_others(folder)  # as root: one submission's worker cannot read another's
    new_file = not os.path.exists(csv_path) or os.path.getsize(csv_path) == 0
    lock = threading.Lock()
    progress = _Progress(len(todo), len(done))
    with open(csv_path, "a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        if new_file:
            writer.writerow(header)
        servers: queue.Queue = queue.Queue()  # a grader process per slot, kept
        for _ in range(max(1, jobs)):
            servers.put(Server())

        def graded(identifier: str, path: str) -> dict:
            _SLOT.server = servers.get()
            try:
                return grade_submission(
                    identifier, path, questions, timeout, course_file, memory_mb
                )
            finally:
                servers.put(_SLOT.server)
                _SLOT.server = None

        try:
            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                futures = [pool.submit(graded, i, p) for i, p in todo]
                for future in as_completed(futures):
                    row = future.result()
                    if row["status"].startswith("error"):
                        errors.add(row["id"])
                    with lock:
                        writer.writerow(
                            [
                                row["id"],
                                *[_cell(row["scores"].get(q)) for q in ids],
                                _cell(row["total"]),
                                *[_cell(row.get("leaderboard", {}).get(b)) for b in boards],
                                f"{row['duration_s']:.2f}",
                                row["status"],
                            ]
                        )
                        handle.flush()
                        progress.step(row["id"])
        finally:  # a grader process never outlives the batch, even on Ctrl+C
            while not servers.empty():
                servers.get().close()
    progress.close()
    print(f"graded {plural(len(todo), 'submission')} ({len(done)} already in {shown(csv_path)})")
    if errors:
        print(
            f"{plural(len(errors), 'submission')} could not be graded (status 'error: ...' "
            f"in {shown(csv_path)}): {', '.join(sorted(errors))}; delete a row to grade that "
            "submission again",
            file=sys.stderr,
        )
        return 1
    return 0


def _cell(value) -> str:
    if value is None:
        return ""
    return f"{value:.4f}".rstrip("0").rstrip(".")


class _Progress:
    def __init__(self, total: int, skipped: int):
        self.total, self.done = total, 0
        self.tty = sys.stderr.isatty()
        self.started = time.perf_counter()
        if skipped:
            print(f"resuming: {plural(skipped, 'submission')} already graded", file=sys.stderr)

    def step(self, identifier: str) -> None:
        self.done += 1
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed * 60 if elapsed else 0.0
        if self.tty:
            bar = "#" * int(25 * self.done / max(1, self.total))
            sys.stderr.write(f"\r[{bar:<25}] {self.done}/{self.total}  {rate:.1f}/min")
            sys.stderr.flush()
        else:
            print(f"[{self.done}/{self.total}] {identifier}", file=sys.stderr)

    def close(self) -> None:
        if self.tty:
            sys.stderr.write("\n")
