"""Reports: text for people (colour only on a terminal), JSON for programs."""

from __future__ import annotations

import json
import os
import re
import sys

from autograder.display import plural, printable, printable_tree
from autograder.results import FAILED, NOT_GRADED, PASSED, QuestionResult, Report

REPORT_SCHEMA = "rlgrade.report/1"


def points(value: float) -> str:
    text = f"{value:.2f}".rstrip("0").rstrip(".")
    return text or "0"


def skipped(result: QuestionResult) -> str:
    """Why a question was not graded ("" when it was): it builds on one that failed."""
    return result.note.removeprefix("skipped: ") if result.note else ""


# The text report's own colour marks: a token agent code cannot know, between private-use
# characters that printable() escapes (so no mark survives unescaped from agent text).
_MARK = os.urandom(8).hex()
_PAINT, _PAINT_END = f"\ue000{_MARK}", "\ue001"
_PAINTED = re.compile(re.escape(printable(_PAINT)) + "([0-9;]+)" + re.escape(printable(_PAINT_END)))


class TextReport:
    def __init__(
        self, stream=None, color: bool | None = None, verbose: bool = False, progress_line=None
    ):
        self.stream = stream or sys.stdout
        self.verbose = verbose  # what agent code printed, for passed tests too
        self.progress_line = progress_line  # a ProgressLine, on a terminal
        self._skipping = ""  # why the current question is skipped, if it is
        self._question_id = ""
        if color is None:
            color = (
                hasattr(self.stream, "isatty")
                and self.stream.isatty()
                and "NO_COLOR" not in os.environ
                and os.environ.get("TERM") != "dumb"
                and (os.name != "nt" or _windows_console_colors())
            )
        self.color = color

    def _paint(self, text: str, code: str) -> str:
        """``text`` marked for colour ``code``; :meth:`write` turns the marks into escape
        sequences after escaping every control character (agent code's included)."""
        return f"{_PAINT}{code}{_PAINT_END}{text}{_PAINT}0{_PAINT_END}" if self.color else text

    def write(self, text: str = "") -> None:
        text = printable(text)
        if self.color:
            text = _PAINTED.sub(lambda match: f"\033[{match.group(1)}m", text)
        self.stream.write(text + "\n")
        self.stream.flush()

    def _mark(self, test) -> str:
        if test.budget_reached:  # not graded: the run's time ran out first
            return self._paint("----", "1")
        return self._paint(*_MARKS[test.status])

    def begin_question(self, question, note: str = "") -> None:
        """A question's heading (``question``: a Question or a QuestionResult), and why it
        is skipped when ``note`` says so."""
        self.clear_progress()
        self.write(f"Question {question.id}: {question.title}")
        self._question_id = question.id
        self._skipping = note.removeprefix("skipped: ") if note else ""
        if self._skipping:
            mark = self._paint("SKIPPED", "1;33")
            count = plural(len(question.tests), "test")
            self.write(f"  {mark}  {self._skipping} ({count} not run)")

    def test(self, question, test) -> None:
        """One test's line (and what went wrong), as it ends."""
        if self._skipping:
            return
        self.clear_progress()
        mark = self._mark(test)
        about = f"  {test.description}" if test.description else ""
        self.write(f"  {mark}  {test.id}{about}  ({test.duration_s:.2f} s)")
        if test.message:  # a passed test's message is a note (a classic name used)
            for line in test.message.splitlines():
                self.write(f"        {line}")
            for line in test.details.get("diff", []):
                self.write(f"        {line}")
        if test.output and (self.verbose or not test.passed):
            self.write("        what your code printed:")
            for line in test.output.splitlines()[:20]:
                self.write(f"        | {line}")

    def end_question(self, result: QuestionResult) -> None:
        self.clear_progress()
        total = f"{points(result.score)}/{points(result.max_score)}"
        self.write(f"  {result.id} score: {self._paint(total, '1')}")
        self.write()
        self._skipping = ""

    def question(self, result: QuestionResult) -> None:
        """A whole question at once."""
        self.begin_question(result, result.note)
        for test in result.tests:
            self.test(result, test)
        self.end_question(result)

    def progress(self, test, progress, elapsed_s: float) -> None:
        """What runs now, on the progress line (when there is one)."""
        if self.progress_line is not None:
            label = f"{self._question_id} {getattr(test, 'id', '')}".strip()
            self.progress_line.update(label, progress, elapsed_s)

    def clear_progress(self) -> None:
        if self.progress_line is not None:
            self.progress_line.clear()

    def total(self, report: Report) -> None:
        self.clear_progress()
        for note in report.notes:
            self.write(f"note: {note}")
            self.write()
        self.write("Summary")
        width = max([len("total")] + [len(q.id) for q in report.questions])
        for q in report.questions:
            extra = "  (extra credit)" if q.extra_credit else ""
            self.write(f"  {q.id:<{width}}  {points(q.score):>6}/{points(q.max_score)}{extra}")
        self.write(f"  {'total':<{width}}  {points(report.score):>6}/{points(report.max_score)}")


_MARKS = {  # how the text report marks a test's status, and its colour
    PASSED: ("PASS", "1;34"),
    FAILED: ("FAIL", "1;31"),
    NOT_GRADED: ("NOT GRADED", "1;33"),
}


_HTML_CLASSES = {PASSED: "pass", FAILED: "fail", NOT_GRADED: "not-graded"}


class ProgressLine:
    """One line on a terminal (stderr, so that ``--json -`` stays pure JSON) saying what
    runs now, once a test has run for about a second: the test, its seconds, and what the
    worker last reported (``episode 180 of 400``). Redrawn at most every 0.25 s; cleared
    before any line of the report is written."""

    AFTER_S = 1.0
    EVERY_S = 0.25

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.width = 0  # characters shown now
        self.label = None
        self.what = ""
        self.drawn_at = 0.0

    @staticmethod
    def wanted(stream) -> bool:
        """A progress line is for people: only when ``stream`` is a terminal."""
        return hasattr(stream, "isatty") and stream.isatty() and os.environ.get("TERM") != "dumb"

    def update(self, label: str, progress, elapsed_s: float) -> None:
        """``label`` (the test) has run ``elapsed_s``; ``progress`` is what the worker
        just reported (checked), or None."""
        import time

        from autograder.sandbox.channel import describe_progress

        if label != self.label:
            self.label, self.what, self.drawn_at = label, "", 0.0
        if progress is not None:
            self.what = describe_progress(progress)
        now = time.monotonic()
        if elapsed_s < self.AFTER_S or now - self.drawn_at < self.EVERY_S:
            return
        self.drawn_at = now
        text = f"  ... {label}  {elapsed_s:.0f} s" + (f"  {self.what}" if self.what else "")
        self._draw(text[: self._columns()])

    def clear(self) -> None:
        if self.width:
            self._draw("")
            self.stream.write("\r")
            self.stream.flush()

    def _draw(self, text: str) -> None:
        # Spaces over what was there, not an escape sequence: any console understands.
        self.stream.write("\r" + text.ljust(self.width))
        self.stream.flush()
        self.width = len(text)

    @staticmethod
    def _columns() -> int:
        import shutil

        return max(20, shutil.get_terminal_size((80, 24)).columns - 1)


def _windows_console_colors() -> bool:  # pragma: no cover - Windows only
    """Turn on escape sequences in this Windows console; False where that is refused (an
    old console would print them as text)."""
    if sys.platform != "win32":
        return False
    try:
        import ctypes

        kernel32 = ctypes.windll.kernel32
        handle = kernel32.GetStdHandle(-11)  # STD_OUTPUT_HANDLE
        mode = ctypes.c_uint32()
        if not kernel32.GetConsoleMode(handle, ctypes.byref(mode)):
            return False
        return bool(kernel32.SetConsoleMode(handle, mode.value | 0x0004))
    except Exception:  # no console, or ctypes refused: no colour
        return False


def as_json(report: Report) -> dict:
    """The JSON report, every text in it printable (see :func:`printable`)."""
    tree = _json_tree(report)
    if report.course is not None:  # a course file's folders, visibility, leaderboard
        tree = report.course.decorate_json(report, tree)
    return printable_tree(tree)


def _json_tree(report: Report) -> dict:
    return {
        "schema": REPORT_SCHEMA,
        "score": report.score,
        "max_score": report.max_score,
        "duration_s": round(report.duration_s, 4),
        "notes": list(report.notes),
        "questions": [
            {
                "id": q.id,
                "title": q.title,
                "score": q.score,
                "max_score": q.max_score,
                "tests": [
                    {
                        "id": t.id,
                        "passed": t.passed,
                        "status": t.status,
                        "score": t.score,
                        "max_score": t.max_score,
                        "message": t.message,
                        "duration_s": round(t.duration_s, 4),
                    }
                    for t in q.tests
                ],
            }
            for q in report.questions
        ],
    }


def output_mode() -> int:
    """The mode of every file a grading run writes (reports and pictures alike): what the
    umask gives a new file (0644 by default), or 0600 as root, where agent code runs as
    another user and must not read an earlier run's report."""
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        return 0o600
    umask = os.umask(0o022)  # reading the umask means setting it: put it back at once
    os.umask(umask)
    return 0o666 & ~umask


def write_text(path: str, text: str) -> None:
    """Write a report file atomically: a temporary file in the same folder, then a
    rename over the target. Whatever agent code left at that path (a file, a symlink
    pointing elsewhere) is replaced, never written through."""
    if path == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    import tempfile

    folder = os.path.dirname(os.path.abspath(path))
    handle, temporary = tempfile.mkstemp(prefix=".rlgrade-", dir=folder)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.chmod(temporary, output_mode())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def write_json(report: Report, path: str) -> None:
    write_text(path, json.dumps(as_json(report), indent=2) + "\n")


def as_junit(report: Report) -> str:
    """JUnit XML in the shape pytest writes: one testsuite per question, one testcase per
    test, a failure element with the message for each failed test."""
    from xml.etree import ElementTree as ET

    def count(tests, status):
        return str(sum(t.status == status for t in tests))

    every = [t for q in report.questions for t in q.tests]
    root = ET.Element(
        "testsuites",
        {
            "tests": str(len(every)),
            "failures": str(
                sum(t.status == FAILED for q in report.questions if not skipped(q) for t in q.tests)
            ),
            "errors": count(every, NOT_GRADED),
            "time": f"{report.duration_s:.3f}",
        },
    )
    for question in report.questions:
        suite = ET.SubElement(
            root,
            "testsuite",
            {
                "name": question.id,
                "tests": str(len(question.tests)),
                "failures": "0" if skipped(question) else count(question.tests, FAILED),
                "errors": count(question.tests, NOT_GRADED),
                "skipped": str(len(question.tests)) if skipped(question) else "0",
                "time": f"{question.duration_s:.3f}",
            },
        )
        for test in question.tests:
            case = ET.SubElement(
                suite,
                "testcase",
                {
                    "classname": question.id,
                    "name": test.id,
                    "time": f"{test.duration_s:.3f}",
                },
            )
            # The points, for readers that want more than passed or failed.
            properties = ET.SubElement(case, "properties")
            for name, value in (("score", test.score), ("max_score", test.max_score)):
                ET.SubElement(properties, "property", {"name": name, "value": f"{value:g}"})
            if skipped(question):
                ET.SubElement(case, "skipped", {"message": skipped(question)})
            elif not test.passed:
                first = test.message.splitlines()[0] if test.message else "failed"
                tag = "error" if test.status == NOT_GRADED else "failure"
                failure = ET.SubElement(case, tag, {"message": first})
                failure.text = test.message
            if test.output:
                ET.SubElement(case, "system-out").text = test.output
            if report.course is not None:  # when the course shows it (Gradescope's words)
                seen = report.course.visibility_of(question.id).of(test.hidden)
                found = case.find("properties")
                found = ET.SubElement(case, "properties") if found is None else found
                ET.SubElement(found, "property", {"name": "visibility", "value": seen})
    for element in root.iter():  # XML 1.0 allows no control character but tab and newline
        if element.text:
            element.text = printable(element.text)
        for key, text in element.attrib.items():
            element.set(key, printable(text))
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def as_gradescope(report: Report, visibility: str = "visible") -> dict:
    """A Gradescope results.json, every text in it printable."""
    tree = _gradescope_tree(report, visibility)
    if report.course is not None:  # visibility per test, extra credit, a leaderboard
        tree = report.course.decorate_gradescope(report, tree)
    return printable_tree(tree)


def _gradescope_tree(report: Report, visibility: str) -> dict:
    """A Gradescope results.json: one entry per test, each with its status always set."""
    tests = []
    number = 0
    for question in report.questions:
        for test in question.tests:
            number += 1
            output = test.message or "passed"
            if test.output:
                output += "\n\nwhat your code printed:\n" + test.output
            tests.append(
                {
                    "name": f"{question.id} {question.title}: {test.id}",
                    "number": f"{question.id}.{number}",
                    "score": round(test.score, 6),
                    "max_score": round(test.max_score, 6),
                    "status": "passed" if test.passed else "failed",
                    "output": output,
                    "visibility": visibility,
                }
            )
    summary = ", ".join(f"{q.id} {points(q.score)}/{points(q.max_score)}" for q in report.questions)
    output = f"rlgrade: {points(report.score)}/{points(report.max_score)} ({summary})"
    for note in report.notes:
        output += f"\nnote: {note}"
    return {
        "score": round(report.score, 6),
        "execution_time": round(report.duration_s, 3),
        "output": output,
        "visibility": visibility,
        "stdout_visibility": "hidden",
        "tests": tests,
    }


def write_junit(report: Report, path: str) -> None:
    write_text(path, as_junit(report))


def write_gradescope(report: Report, path: str) -> None:
    write_text(path, json.dumps(as_gradescope(report), indent=2) + "\n")


MARKDOWN_MESSAGE_CHARS = 200


def _markdown_cell(text: str) -> str:
    """One line of a message as table text: bounded, and nothing in it (agent code's
    words included) can close the table, start markup or run HTML."""
    import html

    line = printable((text.splitlines() or [""])[0])  # control characters as escapes
    if len(line) > MARKDOWN_MESSAGE_CHARS:
        line = line[:MARKDOWN_MESSAGE_CHARS] + "..."
    line = html.escape(line, quote=False)
    for mark in "\\`*_[]|#~":
        line = line.replace(mark, "\\" + mark)
    return line


def as_markdown(report: Report) -> str:
    """A Markdown summary (GitHub's job summary): the total, a table of the questions,
    and the first line of each failed test's message."""
    lines = [f"### rlgrade: {points(report.score)}/{points(report.max_score)}", ""]
    lines += ["| question | title | points | tests passed |", "|---|---|---:|---:|"]
    for q in report.questions:
        passed = sum(t.passed for t in q.tests)
        lines.append(
            f"| {q.id} | {_markdown_cell(q.title)} | {points(q.score)}/{points(q.max_score)}"
            f" | {passed}/{len(q.tests)} |"
        )
    failed = [(q, t) for q in report.questions for t in q.tests if not t.passed]
    if failed:
        lines += ["", "Failed tests:", ""]
        lines += [
            f"- {q.id} {_markdown_cell(t.id)}: {_markdown_cell(t.message)}" for q, t in failed
        ]
    for note in report.notes:
        lines += ["", f"note: {_markdown_cell(note)}"]
    return "\n".join(lines) + "\n"


def write_markdown(report: Report, path: str) -> None:
    """Append the summary to ``path`` (a job summary file collects every step's)."""
    if path == "-":
        sys.stdout.write(as_markdown(report))
        return
    with open(path, "a", encoding="utf-8") as stream:
        stream.write(as_markdown(report))


def as_html(report: Report, writeups: dict | None = None) -> str:
    """One self-contained page: every question and test, messages, durations, and the
    failure pictures inline. No scripts or styles from anywhere else. ``writeups`` maps
    a question to its write-up as HTML, shown folded under its results."""
    import base64
    import html

    def esc(text) -> str:
        return html.escape(printable(text))

    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<title>rlgrade report</title><style>",
        "body{font-family:system-ui,sans-serif;margin:2em;max-width:70em;color:#222}",
        "h2{margin-top:1.6em;border-bottom:1px solid #ccc}",
        ".pass{color:#1f5fa8;font-weight:bold}.fail{color:#b3261e;font-weight:bold}",
        ".skip{color:#8a6100;font-weight:bold}.not-graded{color:#8a5a00;font-weight:bold}",
        "pre{background:#f4f4f4;padding:.6em;overflow-x:auto;font-size:.85em}",
        "table{border-collapse:collapse}td,th{padding:.2em .8em;text-align:left}",
        "img{max-width:100%;border:1px solid #ddd;margin:.4em 0}",
        "</style></head><body>",
        f"<h1>rlgrade: {esc(points(report.score))} / {esc(points(report.max_score))}</h1>",
        "".join(f"<p class='note'>note: {esc(note)}</p>" for note in report.notes),
        f"<p>graded in {report.duration_s:.2f} s</p><table><tr><th>question</th>"
        "<th>title</th><th>score</th></tr>",
    ]
    for q in report.questions:
        parts.append(
            f"<tr><td><a href='#{esc(q.id)}'>{esc(q.id)}</a></td><td>{esc(q.title)}"
            f"</td><td>{esc(points(q.score))}/{esc(points(q.max_score))}</td></tr>"
        )
    parts.append("</table>")
    for q in report.questions:
        parts.append(
            f"<h2 id='{esc(q.id)}'>{esc(q.id)}: {esc(q.title)} "
            f"({esc(points(q.score))}/{esc(points(q.max_score))})</h2>"
        )
        if skipped(q):
            parts.append(
                f"<p class='skip'>SKIPPED: {esc(skipped(q))} "
                f"({esc(plural(len(q.tests), 'test'))} not run)</p>"
            )
        for t in [] if skipped(q) else q.tests:
            label = _MARKS[t.status][0]
            mark = f"<span class='{_HTML_CLASSES[t.status]}'>{label}</span>"
            parts.append(
                f"<h3 class='test'>{mark} {esc(t.id)} <small>{esc(t.description)} "
                f"({t.duration_s:.2f} s)</small></h3>"
            )
            if t.message:
                parts.append(f"<pre class='message'>{esc(t.message)}</pre>")
                if t.details.get("diff"):
                    parts.append(f"<pre class='diff'>{esc(chr(10).join(t.details['diff']))}</pre>")
            picture = t.details.get("picture")
            if picture and os.path.exists(picture):
                with open(picture, "rb") as handle:
                    data = base64.b64encode(handle.read()).decode("ascii")
                parts.append(
                    f"<img alt='expected and actual values of {esc(t.id)}' "
                    f"src='data:image/png;base64,{data}'>"
                )
            if t.output and not t.passed:
                parts.append(f"<p>what your code printed:</p><pre>{esc(t.output)}</pre>")
        if writeups and q.id in writeups:  # our own text, escaped when it was rendered
            parts.append(
                f"<details class='writeup' id='about-{esc(q.id)}'><summary>What {esc(q.id)} "
                f"asks</summary>{writeups[q.id]}</details>"
            )
    parts.append("</body></html>\n")
    return "\n".join(parts)


def write_html(report: Report, path: str, writeups: dict | None = None) -> None:
    write_text(path, as_html(report, writeups))
