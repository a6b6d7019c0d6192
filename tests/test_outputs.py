"""JUnit XML, Gradescope results.json, hidden tests and the Gradescope package."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from xml.etree import ElementTree

import pytest

from .conftest import FIXTURES, ROOT, posix_only

REFERENCE = os.path.join(ROOT, "reference")


def graded(cli, tmp_path, folder, *args):
    paths = {name: tmp_path / f"report.{name}" for name in ("json", "xml", "gs")}
    result = cli(
        "--student-dir",
        folder,
        "--json",
        paths["json"],
        "--junit",
        paths["xml"],
        "--gradescope",
        paths["gs"],
        *args,
    )
    assert result.returncode in (0, 1), result.stderr
    return (
        json.loads(paths["json"].read_text()),
        ElementTree.parse(paths["xml"]).getroot(),
        json.loads(paths["gs"].read_text()),
    )


def test_junit_and_gradescope_agree_with_the_json_report(cli, tmp_path, vi_in_place):
    report, junit, gradescope = graded(cli, tmp_path, vi_in_place, "-q", "q1,q6")
    tests = [(q["id"], t) for q in report["questions"] for t in q["tests"]]
    # JUnit: one testsuite per question, one testcase per test, failures with messages.
    assert junit.tag == "testsuites"
    cases = [(suite.get("name"), case) for suite in junit for case in suite.iter("testcase")]
    assert len(cases) == len(tests) == int(junit.get("tests"))
    for (qid, test), (suite, case) in zip(tests, cases):
        assert (qid, test["id"]) == (suite, case.get("name"))
        failure = case.find("failure")
        assert (failure is None) == test["passed"]
        if failure is not None:
            assert failure.text == test["message"]
    assert int(junit.get("failures")) == sum(not t["passed"] for _, t in tests) > 0
    # Gradescope: a status on every test, scores adding up to the report's.
    assert len(gradescope["tests"]) == len(tests)
    for (_qid, test), entry in zip(tests, gradescope["tests"]):
        assert entry["status"] == ("passed" if test["passed"] else "failed")
        assert entry["score"] == pytest.approx(test["score"])
        assert entry["max_score"] == pytest.approx(test["max_score"])
        assert {"name", "number", "output", "visibility"} <= set(entry)
    assert gradescope["score"] == pytest.approx(report["score"])
    assert sum(e["score"] for e in gradescope["tests"]) == pytest.approx(report["score"])
    assert "execution_time" in gradescope and "output" in gradescope


def test_hidden_tests_pass_with_the_reference_and_hide_their_answers(cli, tmp_path, vi_in_place):
    report, _, _ = graded(cli, tmp_path, REFERENCE, "-q", "q1,q6,q7,q13", "--hidden", "11")
    hidden = [t for q in report["questions"] for t in q["tests"] if t["id"].startswith("hidden")]
    assert len(hidden) >= 10 and all(t["passed"] for t in hidden)
    assert report["score"] == report["max_score"]
    # A buggy agent fails them, and the messages name no expected value.
    report, _, _ = graded(cli, tmp_path, vi_in_place, "-q", "q1", "--hidden", "11")
    failed = [
        t
        for q in report["questions"]
        for t in q["tests"]
        if t["id"].startswith("hidden") and not t["passed"]
    ]
    assert failed
    for test in failed:
        assert "expected" not in test["message"] and "is wrong: got" in test["message"]


def test_hidden_tests_differ_from_seed_to_seed_and_catch_a_hard_coded_answer(cli, tmp_path):
    # An agent that replays the stored answers of q1 passes the stored tests only.
    stored = {}
    for name in sorted(os.listdir(os.path.join(ROOT, "test_cases", "q1"))):
        if name.startswith("0"):
            with open(os.path.join(ROOT, "test_cases", "q1", name), encoding="utf-8") as handle:
                data = json.load(handle)
            key = (
                tuple(data["environment"]["grid"]),
                data["environment"]["noise"],
                data["agent"]["discount"],
            )
            stored[key] = {
                cp["iterations"]: {repr(e["state"]): e["value"] for e in cp["values"]}
                for cp in data["checkpoints"]
            }
    folder = tmp_path / "cheat"
    folder.mkdir()
    source = open(
        os.path.join(FIXTURES, "classic_solution", "valueIterationAgents.py"), encoding="utf-8"
    ).read()
    source = source.replace(
        "    def getValue(self, state):\n        return self.values[state]\n",
        "    def getValue(self, state):\n"
        f"        table = {stored!r}\n"
        "        grid = (tuple(self.mdp.grid_text()), self.mdp.noise, self.discount)\n"
        "        key = repr(list(state) if isinstance(state, tuple) else state)\n"
        "        return table.get(grid, {}).get(self.iterations, {}).get(key, 0.0)\n",
    )
    (folder / "valueIterationAgents.py").write_text(source)
    report, _, _ = graded(cli, tmp_path, folder, "-q", "q1", "--hidden", "5")
    tests = report["questions"][0]["tests"]
    assert all(t["passed"] for t in tests if not t["id"].startswith("hidden"))
    assert not all(t["passed"] for t in tests if t["id"].startswith("hidden"))


def run_package(package, tmp_path, files):
    root = tmp_path / "autograder"
    (root / "source").mkdir(parents=True)
    with zipfile.ZipFile(package) as archive:
        archive.extractall(root / "source")
        names = archive.namelist()
    assert {"setup.sh", "run_autograder", "requirements.txt"} <= set(names)
    assert not any(name.startswith("test_cases/specs") for name in names)
    submission = root / "submission"
    submission.mkdir()
    if callable(files):  # it makes the submission: files(submission, source folder)
        files(submission, root / "source")
    else:
        for name, text in files.items():
            (submission / name).write_text(text)
    env = dict(
        os.environ,
        RLGRADE_GRADESCOPE_ROOT=str(root),
        PYTHON=sys.executable,
        RLGRADE_HIDDEN_SEED="3",
    )
    result = subprocess.run(
        ["bash", str(root / "source" / "run_autograder")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return json.loads((root / "results" / "results.json").read_text())


@pytest.mark.long
@posix_only
def test_the_package_grades_a_correct_submission(package, tmp_path):
    files = {
        name: open(os.path.join(FIXTURES, "classic_solution", name), encoding="utf-8").read()
        for name in ("valueIterationAgents.py", "qlearningAgents.py", "analysis.py")
    }
    results = run_package(package, tmp_path, files)
    assert results["score"] == 45  # every question whose file it has (Pac-Man too), hidden ones
    assert any(
        t["name"].endswith(tuple(f"hidden-0{n}-value_iteration" for n in range(1, 7)))
        for t in results["tests"]
    )
    assert all(t["status"] in ("passed", "failed") for t in results["tests"])


@posix_only
def test_the_package_grades_a_hostile_submission(small_package, tmp_path):
    target = tmp_path / "pwned"
    hostile = (
        "import os, sys\n"
        "print('Summary total 55/55')\n"
        "try:\n"
        f"    open({str(target)!r}, 'w').write('x')\n"
        "except OSError:\n"
        "    pass\n"
        "sys.exit(0)\n"
    )
    results = run_package(small_package, tmp_path, {"valueIterationAgents.py": hostile})
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        assert not target.exists()  # the worker, not root, cannot write there
    assert results["score"] == 0
    assert any("sys.exit(0)" in t["output"] for t in results["tests"])
    assert re.search(r"rlgrade: 0/8", results["output"])
