"""Reports: text for people (colour only on a terminal), JSON for programs."""

from __future__ import annotations

import json
import os
import sys

from autograder.results import QuestionResult, Report

REPORT_SCHEMA = "rlgrade.report/1"


def points(value: float) -> str:
    text = f"{value:.2f}".rstrip("0").rstrip(".")
    return text or "0"


class TextReport:
    def __init__(self, stream=None, color: bool | None = None):
        self.stream = stream or sys.stdout
        if color is None:
            color = (
                hasattr(self.stream, "isatty")
                and self.stream.isatty()
                and "NO_COLOR" not in os.environ
                and os.environ.get("TERM") != "dumb"
            )
        self.color = color

    def _paint(self, text: str, code: str) -> str:
        return f"\033[{code}m{text}\033[0m" if self.color else text

    def write(self, text: str = "") -> None:
        self.stream.write(text + "\n")
        self.stream.flush()

    def question(self, result: QuestionResult) -> None:
        self.write(f"Question {result.id}: {result.title}")
        if result.note:
            self.write(f"  {result.note}")
        for test in result.tests:
            mark = self._paint("PASS", "1;34") if test.passed else self._paint("FAIL", "1;31")
            about = f"  {test.description}" if test.description else ""
            self.write(f"  {mark}  {test.id}{about}  ({test.duration_s:.2f} s)")
            if not test.passed and test.message and not result.note:
                for line in test.message.splitlines():
                    self.write(f"        {line}")
            if test.output and not test.passed:
                self.write("        what your code printed:")
                for line in test.output.splitlines()[:20]:
                    self.write(f"        | {line}")
        total = f"{points(result.score)}/{points(result.max_score)}"
        self.write(f"  {result.id} score: {self._paint(total, '1')}")
        self.write()

    def total(self, report: Report) -> None:
        self.write("Summary")
        width = max([len("total")] + [len(q.id) for q in report.questions])
        for q in report.questions:
            self.write(f"  {q.id:<{width}}  {points(q.score):>6}/{points(q.max_score)}")
        self.write(f"  {'total':<{width}}  {points(report.score):>6}/{points(report.max_score)}")


def as_json(report: Report) -> dict:
    return {
        "schema": REPORT_SCHEMA,
        "score": report.score,
        "max_score": report.max_score,
        "duration_s": round(report.duration_s, 4),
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


def write_json(report: Report, path: str) -> None:
    text = json.dumps(as_json(report), indent=2) + "\n"
    if path == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(text)
