"""The grader process a ``batch`` slot keeps (design note 81): a submission graded after
others in the same process gets the report it gets alone, and a process that was killed
or that ran out of time is replaced."""

from __future__ import annotations

import os
import subprocess

import pytest

from autograder.instructor import batch

from .conftest import FIXTURES, ROOT, posix_only

QUESTIONS = ["-q", "q1,q12"]


def without_times(report: dict) -> dict:
    """A report less what differs between two grades of the same submission."""
    report = dict(report, duration_s=None)
    report["questions"] = [
        dict(q, tests=[dict(t, duration_s=None) for t in q["tests"]]) for q in report["questions"]
    ]
    return report


@pytest.fixture
def server():
    kept = batch.Server(ROOT)
    batch._SLOT.server = kept
    try:
        yield kept
    finally:
        batch._SLOT.server = None
        kept.close()


def submissions(tmp_path) -> dict[str, str]:
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "valueIterationAgents.py").write_text("import sys\nsys.exit(3)\n")
    return {
        "stubs": os.path.join(ROOT, "student"),
        "solution": os.path.join(FIXTURES, "classic_solution"),
        "broken": str(broken),
        "reference": os.path.join(ROOT, "reference"),
    }


def test_each_submission_in_a_kept_process_gets_the_report_it_gets_alone(tmp_path, server):
    folders = submissions(tmp_path)
    alone = {}
    batch._SLOT.server = None  # graded alone: a fresh process each
    for name, path in folders.items():
        alone[name] = without_times(batch.grade_folder(ROOT, path, QUESTIONS, 120))
    batch._SLOT.server = server
    one_after_another = {}
    for name in ("solution", "broken", "stubs", "reference", "solution"):
        one_after_another.setdefault(name, [])
        report = batch.grade_folder(ROOT, folders[name], QUESTIONS, 120)
        one_after_another[name].append(without_times(report))
    assert server.process is not None and server.process.poll() is None, "one process kept"
    for name, reports in one_after_another.items():
        for report in reports:
            assert report == alone[name], name
    assert alone["reference"]["score"] == alone["reference"]["max_score"] > 0
    assert alone["solution"]["questions"][0]["score"] == 6
    assert alone["stubs"]["score"] == alone["broken"]["score"] == 0


@posix_only
def test_a_killed_grader_process_is_replaced_for_the_next_submission(server):
    solution = os.path.join(FIXTURES, "classic_solution")
    first = batch.grade_folder(ROOT, solution, QUESTIONS, 120)
    killed = server.process
    assert killed is not None
    killed.kill()
    killed.wait(timeout=10)
    second = batch.grade_folder(ROOT, solution, QUESTIONS, 120)
    assert server.process is not killed and server.process.poll() is None
    assert without_times(second) == without_times(first)


def test_a_grader_process_out_of_time_is_killed_and_the_next_grade_gets_a_new_one(server):
    solution = os.path.join(FIXTURES, "classic_solution")
    with pytest.raises(subprocess.TimeoutExpired):
        batch.grade_folder(ROOT, solution, ["-q", "q1,q6"], timeout=0.05)
    assert server.process is None, "the process that ran out of time is gone"
    report = batch.grade_folder(ROOT, solution, QUESTIONS, 120)
    assert report["questions"][0]["score"] == 6
