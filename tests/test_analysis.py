"""The analysis questions: answers graded by what the policy does, with messages that
say what it did instead."""

from __future__ import annotations

import json
import os
import shutil

from .conftest import ROOT

ANSWERS = """
def question2():
    return 0.9, 0.2
def question3a():
    return 0.9, 0.2, 0.0
def question3b():
    return "NOT POSSIBLE"
def question3c():
    return 0.9
def question3d():
    return 0.3, 0.0, 0.0
def question3e():
    return 0.9, 0.0, 0.0
def question8():
    return 0.5, 0.5
"""


def graded(cli, tmp_path, answers):
    folder = tmp_path / "submission"
    folder.mkdir()
    for name in ("valueIterationAgents.py", "qlearningAgents.py"):
        shutil.copy(os.path.join(ROOT, "reference", name), folder / name)
    (folder / "analysis.py").write_text(answers)
    result = cli("--student-dir", folder, "-q", "q1,q2,q3,q6,q8", "--json", "-")
    report = json.loads(result.stdout)
    return {t["id"]: t for q in report["questions"] for t in q["tests"]}, report


def test_wrong_answers_say_what_the_policy_did(cli, tmp_path):
    tests, report = graded(cli, tmp_path, ANSWERS)
    by_q = {q["id"]: q for q in report["questions"]}
    assert by_q["q2"]["score"] == by_q["q3"]["score"] == by_q["q8"]["score"] == 0
    assert (
        "the policy from (1, 1) goes to the +1 exit at (0, 1)" in tests["01-bridge.json"]["message"]
    )
    message = tests["01-question3a.json"]["message"]
    assert "goes to the +10 exit at (4, 2), away from the cliff" in message
    assert "asks for a policy that goes to the +1 exit at (2, 2), risking the cliff" in message
    assert "says 'NOT POSSIBLE', but it is possible" in tests["02-question3b.json"]["message"]
    assert "return 3 numbers" in tests["03-question3c.json"]["message"]
    assert "next to the cliff" in tests["04-question3d.json"]["message"]
    assert "never reaches an exit" in tests["05-question3e.json"]["message"]
    assert "in 0 of 20 seeded runs" in tests["01-bridge-learning.json"]["message"]


def test_right_answers_pass(cli, tmp_path):
    with open(os.path.join(ROOT, "reference", "analysis.py"), encoding="utf-8") as handle:
        tests, report = graded(cli, tmp_path, handle.read())
    assert all(t["passed"] for t in tests.values())


def test_the_impossible_answer_is_not_stored_in_plain_text():
    with open(
        os.path.join(ROOT, "test_cases", "q8", "01-bridge-learning.json"), encoding="utf-8"
    ) as handle:
        text = handle.read()
    assert "not possible" not in text.lower()
    assert json.loads(text)["not_possible_sha256"]
