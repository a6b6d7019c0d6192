"""Questions graded at once (``--workers 2``): the same report as one after another, told
in the questions' order, skipping exactly what the serial order skips."""

from __future__ import annotations

import json
import os
import shutil
import sys

from autograder import grading

from .conftest import FIXTURES, ROOT

# q2, q3 and q11 build on q1, q8 on q6: a value iteration that updates in place fails q1.
QUESTIONS = "q1,q2,q3,q4,q6,q8,q11,q12,q13"


def without_times(value):
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if k != "duration_s"}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def in_place_copy(tmp_path) -> str:
    sys.path.insert(0, FIXTURES)
    from variants import variant

    folder = tmp_path / "in-place"
    shutil.copytree(os.path.join(ROOT, "reference"), folder)
    name, source = variant("vi_buggy", "in_place")
    (folder / name).write_text(source, encoding="utf-8")
    return str(folder)


def test_two_workers_give_the_report_of_one(cli, tmp_path):
    folder = in_place_copy(tmp_path)
    runs = {}
    for workers in ("1", "2"):
        result = cli("--student-dir", folder, "-q", QUESTIONS, "--workers", workers, "--json", "-")
        assert result.returncode == 1, result.stderr
        runs[workers] = without_times(json.loads(result.stdout))
    assert runs["1"] == runs["2"]
    questions = {q["id"]: q for q in runs["2"]["questions"]}
    assert list(questions) == QUESTIONS.split(",")
    assert questions["q1"]["score"] < questions["q1"]["max_score"]
    for skipped in ("q2", "q3", "q11"):
        assert "builds on q1" in questions[skipped]["tests"][0]["message"]
    assert questions["q6"]["score"] == questions["q6"]["max_score"] == 6
    assert questions["q8"]["tests"][0]["passed"]


def test_the_text_report_is_in_the_questions_order(cli, tmp_path):
    result = cli("--student-dir", os.path.join(ROOT, "reference"), "-q", QUESTIONS)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    heads = [line.split()[1].rstrip(":") for line in lines if line.startswith("Question ")]
    assert heads == QUESTIONS.split(","), result.stdout
    for question in heads:  # each question's tests between its heading and its score
        start = lines.index(next(x for x in lines if x.startswith(f"Question {question}:")))
        end = lines.index(next(x for x in lines if x.strip().startswith(f"{question} score:")))
        assert start < end and all(x.startswith("  PASS") for x in lines[start + 1 : end])


class Named:
    def __init__(self, id, tests=(), depends_on=()):
        self.id, self.tests, self.depends_on = id, list(tests), list(depends_on)


def test_events_from_later_questions_wait_for_the_earlier_ones():
    heard = []

    class Observer:
        def begin_question(self, question, note=""):
            heard.append(("begin", question.id))

        def test(self, question, result):
            heard.append(("test", question.id, result))

        def end_question(self, result):
            heard.append(("end", result.id))

        def progress(self, test, progress, elapsed_s):
            heard.append(("progress", test))

    first, second = object(), object()
    questions = [Named("a", [first]), Named("b", [second]), Named("c")]
    ordered = grading.InOrder(Observer(), questions)
    ordered.begin_question(questions[1])
    ordered.progress(second, None, 1.0)  # not the question told now: dropped
    ordered.test(questions[1], "b1")
    ordered.begin_question(questions[0])
    assert heard == [("begin", "a")]
    ordered.progress(first, None, 1.0)
    ordered.end_question(Named("b"))  # b ended before a
    ordered.begin_question(questions[2])
    ordered.test(questions[0], "a1")
    ordered.end_question(Named("a"))
    assert heard == [
        ("begin", "a"),
        ("progress", first),
        ("test", "a", "a1"),
        ("end", "a"),
        ("begin", "b"),
        ("test", "b", "b1"),
        ("end", "b"),
        ("begin", "c"),
    ]
    ordered.end_question(Named("c"))
    assert heard[-1] == ("end", "c")


def test_small_grades_and_one_worker_use_one_lane():
    many = [Named(f"q{n}", [object()] * 6) for n in range(3)]
    assert grading.lanes_for(many, 2) == 2
    assert grading.lanes_for(many, 1) == 1
    assert grading.lanes_for([Named("q1", [object()] * 12)], 2) == 1  # one question
    assert grading.lanes_for(many, 8) == 3  # at most one lane per question
    assert grading.lanes_for([Named("q1", [object()] * 5), Named("q2", [object()])], 2) == 1
