"""What agent code says about itself is its word: an error class it makes up, a module it
patches for the tests after it, an exception that breaks its own description, an object
whose repr spells an action. None of these is a fault of the grader (exit 2), and none
passes a test. And a report the grader could not write is said before grading, not
after it, when it would be lost."""

from __future__ import annotations

import json
import os
import re
import shutil

import pytest

from autograder import grading
from autograder.errors import STUDENT_ERROR_CLASSES
from autograder.results import NotGraded

from .conftest import ROOT, run_cli

REFERENCE = os.path.join(ROOT, "reference")


def submission(tmp_path, file: str, appended: str):
    folder = tmp_path / "submission"
    shutil.copytree(REFERENCE, folder)
    with open(folder / file, "a", encoding="utf-8") as handle:
        handle.write("\n" + appended)
    return folder


def graded(folder, questions: str, *more):
    done = run_cli("--student-dir", folder, "-q", questions, "--json", "-", *more)
    return done, json.loads(done.stdout)


def all_tests(report: dict) -> list[dict]:
    return [test for question in report["questions"] for test in question["tests"]]


def test_an_error_class_agent_code_makes_up_is_its_own_failure(tmp_path):
    folder = submission(
        tmp_path,
        "valueIterationAgents.py",
        "from autograder.errors import StudentError as _SE\n"
        "def _init(self, *a, **k):\n    raise _SE('framework', 'forged')\n"
        "ValueIterationAgent.__init__ = _init\n",
    )
    done, report = graded(folder, "q1")
    assert done.returncode == 1, done.stderr
    assert {test["status"] for test in all_tests(report)} == {"failed"}
    assert all("forged" in test["message"] for test in all_tests(report))


def test_a_module_agent_code_patched_for_later_tests_fails_them_as_its_own(tmp_path):
    # random.seed is called by the framework before the next request loads agent code:
    # the worker blames its own frames, the grader asks a new worker, which does not
    folder = submission(tmp_path, "qlearningAgents.py", "import random\nrandom.seed = len\n")
    done, report = graded(folder, "q6")
    assert done.returncode == 1, done.stderr
    statuses = [test["status"] for test in all_tests(report)]
    assert statuses and set(statuses) == {"failed"}, statuses
    assert "grader failed" not in done.stdout


class _Claims:
    """A stand-in worker whose answers claim a fault of the framework: the first as the
    agent's word (suspect), the second as ``second_suspect`` says."""

    limits_cpu_time = False

    def __init__(self, second_suspect: bool):
        self.answers = [True, second_suspect]
        self.suspect = False
        self.stopped = 0

    def ready(self, start_timeout):
        return None

    def call(self, request, wall, cpu_s=None, on_progress=None, ahead=None):
        self.suspect = self.answers.pop(0)
        return {"ok": False, "error": {"class": "framework", "message": "ImportError: x"}}

    def stop(self):
        self.stopped += 1


@pytest.mark.parametrize("second_suspect", [False, True])
def test_a_claimed_fault_of_the_framework_is_believed_from_a_new_worker_only(second_suspect):
    from autograder.discovery import discover
    from autograder.paths import TEST_DIR

    (question,) = discover(TEST_DIR, ["q1"])
    test = question.tests[0]
    worker = _Claims(second_suspect)
    session = grading.Session(grading.Options(REFERENCE), worker=worker)
    if second_suspect:  # said again after agent code loaded: the agent's failure
        with pytest.raises(grading.TestFailed, match="only after your code had run"):
            session.run(test, {"anything": 1})
    else:  # said by a new worker before any agent code: the grader's fault
        with pytest.raises(NotGraded, match="ImportError: x"):
            session.run(test, {"anything": 1})
    assert worker.stopped == 1 and worker.answers == []


@pytest.mark.parametrize(
    "code",
    [
        "import util\nraise util.NotDefinedError.__new__(util.NotDefinedError)\n",
        "from autograder.errors import StudentError\n"
        "class X(StudentError):\n    def __str__(self):\n        raise RuntimeError('x')\n"
        "raise X('missing_class', 'm')\n",
    ],
    ids=["without-attributes", "unprintable"],
)
def test_an_exception_that_breaks_its_own_description_is_a_plain_failure(tmp_path, code):
    folder = submission(tmp_path, "valueIterationAgents.py", code)
    done, report = graded(folder, "q1")
    assert done.returncode == 1, done.stderr
    for test in all_tests(report):
        assert test["status"] == "failed"
        assert "child.py" not in test["message"] and "process ended" not in test["message"]


def test_an_object_whose_repr_spells_an_action_is_not_that_action(tmp_path):
    folder = submission(
        tmp_path,
        "qlearningAgents.py",
        "class _Act:\n    def __init__(self, a):\n        self.a = a\n"
        "    def __repr__(self):\n        return self.a\n"
        "_get = QLearningAgent.getAction\n"
        "QLearningAgent.getAction = lambda self, s: (lambda a: None if a is None else _Act(a))"
        "(_get(self, s))\n",
    )
    done, report = graded(folder, "q7")
    assert done.returncode == 1, done.stderr
    (question,) = report["questions"]
    assert question["score"] == 0
    assert all("not a string" in test["message"] for test in question["tests"])


def test_the_markdown_summary_escapes_control_characters(tmp_path):
    folder = submission(
        tmp_path,
        "valueIterationAgents.py",
        "def _init(self, *a, **k):\n    raise ValueError('a\\x1b[31mb\\x00\\x07\\u202ec')\n"
        "ValueIterationAgent.__init__ = _init\n",
    )
    summary = tmp_path / "summary.md"
    done = run_cli("--student-dir", folder, "-q", "q1", "--markdown", summary)
    assert done.returncode == 1, done.stderr
    text = summary.read_text(encoding="utf-8")
    assert "x1b" in text and not re.search("[\x00-\x08\x1b\u202e]", text)


@pytest.mark.parametrize("flag", ["--json", "--junit", "--html", "--markdown", "--gradescope"])
def test_a_report_that_cannot_be_written_is_refused_before_grading(tmp_path, flag):
    missing = tmp_path / "missing" / "report.out"
    done = run_cli("--student-dir", REFERENCE, "-q", "q1", flag, missing)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and "Grading" not in done.stdout
    assert f"{flag}: the folder" in done.stderr and "does not exist" in done.stderr
    done = run_cli("--student-dir", REFERENCE, "-q", "q1", flag, tmp_path)
    assert done.returncode == 2 and f"{flag} names a folder" in done.stderr


def test_the_framework_raises_student_errors_of_known_classes_only():
    made = set()
    for folder in ("autograder", "environments"):
        for base, _dirs, files in os.walk(os.path.join(ROOT, folder)):
            for name in files:
                if name.endswith(".py"):
                    with open(os.path.join(base, name), encoding="utf-8") as handle:
                        made |= set(re.findall(r'StudentError\(\s*"([a-z_]+)"', handle.read()))
    assert made and made <= STUDENT_ERROR_CLASSES
    assert "framework" not in STUDENT_ERROR_CLASSES


def test_every_report_says_why_when_grading_cannot_run(tmp_path):
    from xml.etree import ElementTree

    tests = tmp_path / "tests" / "q1"
    tests.mkdir(parents=True)
    shutil.copy(os.path.join(ROOT, "test_cases", "q1", "question.json"), tests)
    (tests / "01-broken.json").write_text('{"schema": "rlgrade.test/1", "kind": "value_iteration"}')
    out = {name: tmp_path / name for name in ("r.json", "r.xml", "r.md", "r.html", "gs.json")}
    done = run_cli(
        "--student-dir", REFERENCE, "--test-dir", tmp_path / "tests",
        "--json", out["r.json"], "--junit", out["r.xml"], "--markdown", out["r.md"],
        "--html", out["r.html"], "--gradescope", out["gs.json"],
    )  # fmt: skip
    assert done.returncode == 2
    why = "01-broken.json: field environment: is required but missing"
    assert why in done.stderr
    assert why in json.loads(out["r.json"].read_text())["notes"][0]
    assert why in ElementTree.parse(out["r.xml"]).getroot().find(".//error").get("message")
    assert why in json.loads(out["gs.json"].read_text())["output"]
    assert why in out["r.md"].read_text() and out["r.html"].exists()


def test_a_report_that_fails_to_write_after_grading_leaves_the_others_whole(tmp_path):
    # /proc takes no new file: as root the folder passes the check and the write fails
    written = tmp_path / "r.json"
    done = run_cli(
        "--student-dir", REFERENCE, "-q", "q12", "--json", written, "--html", "/proc/r.html"
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    report = json.loads(written.read_text())
    if "Grading" in done.stdout:  # as root: graded, then the HTML could not be written
        assert [q["id"] for q in report["questions"]] == ["q12"]
    else:  # refused before grading: this user may not write in /proc
        assert report["questions"] == [] and "/proc" in report["notes"][0]
