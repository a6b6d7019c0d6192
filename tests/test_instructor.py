"""``python -m autograder generate`` and ``verify``."""

from __future__ import annotations

import filecmp
import json
import os
import shutil

import pytest

from autograder.instructor import warm

from .conftest import ROOT

TEST_CASES = os.path.join(ROOT, "test_cases")


@pytest.mark.long
def test_generate_reproduces_the_stored_test_cases_byte_for_byte(cli, tmp_path):
    result = cli("generate", "--all", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 0, result.stderr
    questions = sorted(n[:-5] for n in os.listdir(os.path.join(TEST_CASES, "specs")))
    assert len(questions) == 16
    for question in questions:
        stored = os.path.join(TEST_CASES, question)
        fresh = tmp_path / question
        names = sorted(n for n in os.listdir(stored) if n != "README.md")  # the write-up
        assert names == sorted(os.listdir(fresh))
        match, mismatch, errors = filecmp.cmpfiles(stored, fresh, names, shallow=False)
        assert errors == []
        for name in mismatch:
            if not only_the_time_limit_differs(os.path.join(stored, name), fresh / name):
                recorded_by_another_physics_engine(os.path.join(stored, name), fresh / name)


def only_the_time_limit_differs(stored_path, fresh_path) -> bool:
    """A time limit is a measurement of the reference's CPU time: generated from scratch
    (no stored file to keep it) it may come out another round number, at least half the
    stored one (verify's check) and at most four times less (the stored limits were
    measured on a busier machine: q7's corridor, stored 5 s, costs 0.04 s on a quiet one,
    which rounds to 2 s or 3 s); everything else must be the same."""
    with open(stored_path, encoding="utf-8") as handle:
        stored = json.load(handle)
    fresh = json.loads(fresh_path.read_text(encoding="utf-8"))
    old, new = stored.pop("timeout_s", None), fresh.pop("timeout_s", None)
    if stored != fresh or old is None or new is None:
        return False
    assert new / 2 <= old <= new * 4, f"{stored_path}: limit {old} s, generated now {new} s"
    return True


def recorded_by_another_physics_engine(stored_path, fresh_path):
    """A crawler recording made with another pymunk differs in its rewards (and so in its
    expected values) and in nothing else: the same seed explores the same states."""
    with open(stored_path, encoding="utf-8") as handle:
        stored = json.load(handle)
    fresh = json.loads(fresh_path.read_text(encoding="utf-8"))
    assert stored.get("recorded_with") != fresh.get("recorded_with"), (
        f"{stored_path} differs although the physics is the same"
    )
    assert fresh["recorded_with"].startswith("pymunk ")
    rest = {"transitions", "checkpoints", "recorded_with", "timeout_s"}  # the limit: as above
    assert {k: v for k, v in stored.items() if k not in rest} == {
        k: v for k, v in fresh.items() if k not in rest
    }
    old, new = stored.get("timeout_s"), fresh.get("timeout_s")
    assert old is not None and new is not None and new / 2 <= old <= new * 2, (old, new)
    assert [t[:3] for t in stored["transitions"]] == [t[:3] for t in fresh["transitions"]]


def test_generate_does_not_overwrite_without_force(cli, tmp_path):
    assert cli("generate", "q1", "--test-dir", tmp_path, module="autograder").returncode == 0
    target = tmp_path / "q1" / "05-book-grid.json"
    target.write_text("{}")
    result = cli("generate", "q1", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 1
    assert "--force" in result.stderr and target.read_text() == "{}"
    result = cli("generate", "q1", "--test-dir", tmp_path, "--force", module="autograder")
    assert result.returncode == 0 and target.read_text() != "{}"


def test_a_recording_from_another_physics_engine_is_kept_and_explained(cli, tmp_path):
    shutil.copytree(os.path.join(TEST_CASES, "q9"), tmp_path / "q9")
    target = tmp_path / "q9" / "01-replay.json"
    data = json.loads(target.read_text(encoding="utf-8"))
    data["recorded_with"] = "pymunk 0.1 (Chipmunk 0.1)"
    for transition in data["transitions"]:
        transition[3] += 1.0  # what another engine might have measured
    before = json.dumps(data)
    target.write_text(before, encoding="utf-8")
    result = cli("generate", "q9", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 1
    assert "recorded with pymunk 0.1 (Chipmunk 0.1), recorded now with pymunk " in result.stdout
    assert "grades the same everywhere" in result.stdout
    assert target.read_text(encoding="utf-8") == before  # kept without --force


@pytest.mark.long
def test_verify_passes_on_the_stored_test_cases(cli):
    """verify of one question, its write-up's commands run. Every question is verified
    by .ci/run's last step (20 s of CPU time here, where this takes 4), and every stored
    file is made again from the reference by the byte-for-byte test above."""
    result = cli("verify", "q6", module="autograder", timeout=600)
    assert result.returncode == 0, result.stderr
    assert "verified 6 test files in 1 questions against the reference" in result.stdout
    assert "checked the 1 write-ups; the 4 commands they show run" in result.stdout
    assert "q6: its tests tell 12 of the 12 known mistakes its hints name" in result.stdout


def test_verify_names_the_file_and_field_of_a_wrong_expectation(cli, tmp_path):
    shutil.copytree(os.path.join(TEST_CASES, "q1"), tmp_path / "q1")
    path = tmp_path / "q1" / "04-discount-grid.json"
    data = json.loads(path.read_text())
    data["checkpoints"][2]["qvalues"][5]["value"] += 0.01
    path.write_text(json.dumps(data))
    result = cli("verify", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 2
    assert "04-discount-grid.json: field checkpoints[2].qvalues[5]" in result.stderr
    assert "the reference computes" in result.stderr


@pytest.mark.long
def test_handout_has_no_reference_and_grades_as_stated(cli, tmp_path):
    target = tmp_path / "handout"
    result = cli("handout", target, module="autograder", timeout=600)  # draws the pictures
    assert result.returncode == 0, result.stderr
    assert "its stubs score 0 of 55" in result.stdout
    assert "a copy solved with the reference gets full marks (55)" in result.stdout
    names = set(os.listdir(target))
    assert {
        "autograder.py",
        "autograder",
        "environments",
        "student",
        "test_cases",
        "README.md",
        "pyproject.toml",
    } <= names
    assert not names & {"reference", "tests", "bench", ".ci", "docs"}
    assert not os.path.exists(target / "test_cases" / "specs")
    assert "python autograder.py" in (target / "README.md").read_text()
    assert "assignment.html" in (target / "README.md").read_text()
    page = (target / "assignment.html").read_text(encoding="utf-8")
    assert page.count("<section id='q") == 16 and page.count("src='data:image/") == 12
    assert (target / "assignment.md").read_text(encoding="utf-8").count("\n## q") == 16
    again = cli("handout", target, module="autograder")
    assert again.returncode == 2 and "not empty" in again.stderr
    # Its own check ran the handout's code: none of that bytecode is handed out.
    cached = [
        os.path.join(folder, name)
        for folder, dirs, files in os.walk(target)
        for name in dirs + files
        if name == "__pycache__" or name.endswith(".pyc")
    ]
    assert cached == []


def test_a_handout_that_fails_its_check_leaves_nothing_behind(cli, tmp_path):
    """Solutions left in student/: refused, and neither the folder nor the solutions in it
    stay on disk. (A course of q1 alone: its stubs are graded on 6 points, not on every
    question's 55, the same refusal for a tenth of the grading.)"""
    import subprocess

    from autograder import course

    project = tmp_path / "project"
    files = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    for name in files:
        os.makedirs(project / os.path.dirname(name), exist_ok=True)
        shutil.copy(os.path.join(ROOT, name), project / name)
    for name in os.listdir(os.path.join(ROOT, "reference")):
        if name.endswith(".py"):
            shutil.copy(os.path.join(ROOT, "reference", name), project / "student" / name)
    one_question = tmp_path / "course.json"
    one_question.write_text(
        json.dumps({"schema": course.SCHEMA, "questions": [{"id": "q1", "question": "q1"}]})
    )
    for target in (tmp_path / "new", tmp_path / "empty"):
        if target.name == "empty":
            target.mkdir()
        result = cli("handout", target, "--course", one_question, module="autograder", cwd=project)
        assert result.returncode == 2
        assert "stubs score 6, not 0 (are solutions still in student/?)" in result.stderr
        assert "the handout was removed" in result.stderr
        assert not target.exists() if target.name == "new" else os.listdir(target) == []


def test_batch_grades_every_submission_and_resumes(cli, tmp_path, vi_in_place):
    import csv
    import zipfile

    subs = tmp_path / "subs"
    fixtures = os.path.join(ROOT, "tests", "fixtures")
    shutil.copytree(os.path.join(fixtures, "classic_solution"), subs / "alice")
    shutil.copytree(vi_in_place, subs / "bob")
    shutil.copytree(os.path.join(ROOT, "student"), subs / "carol")
    (subs / "dave").mkdir()
    (subs / "dave" / "valueIterationAgents.py").write_text("import sys\nsys.exit(0)\n")
    (subs / "empty").mkdir()
    with zipfile.ZipFile(subs / "erin.zip", "w") as archive:
        for name in ("valueIterationAgents.py", "qlearningAgents.py"):
            archive.write(os.path.join(ROOT, "reference", name), f"erin/{name}")
    (subs / "frank.zip").write_text("not a zip")
    shutil.copytree(os.path.join(ROOT, "reference"), subs / "gina")
    (subs / "gina" / "valueIterationAgents.py").write_text("class ValueIterationAgent(:\n")
    shutil.copytree(os.path.join(ROOT, "reference"), subs / "hal")
    (subs / "hal" / "qlearningAgents.py").write_text("import os\nos._exit(3)\n")
    gradebook = tmp_path / "grades.csv"
    result = cli("batch", subs, "--csv", gradebook, "-j", "2", "-q", "Q1,q6", module="autograder")
    # Two rows are errors: the exit code says so, and stderr says which.
    assert result.returncode == 1, result.stderr
    assert "2 submissions could not be graded" in result.stderr
    assert "empty, frank; delete a row" in result.stderr
    with open(gradebook, encoding="utf-8", newline="") as handle:
        rows = {row["submission"]: row for row in csv.DictReader(handle)}
    assert set(rows) == {"alice", "bob", "carol", "dave", "empty", "erin", "frank", "gina", "hal"}
    assert rows["alice"]["total"] == rows["erin"]["total"] == "12"
    assert rows["alice"]["q1"] == "6" and rows["alice"]["status"] == "graded"
    assert float(rows["bob"]["q1"]) < 6 and rows["bob"]["q6"] == "0"
    # Wrong numbers in q1 are no reason to point at; a missing file is.
    assert rows["bob"]["status"] == "graded; q6: file not found: bob/qlearningAgents.py"
    assert rows["carol"]["total"] == rows["dave"]["total"] == "0"
    assert rows["empty"]["status"].startswith("error: no agent files")
    assert rows["frank"]["status"] == "error: not a valid zip file"
    # A file that fails as it loads: graded (0), with the reason.
    assert rows["carol"]["status"].startswith("graded; q1: not implemented: ")
    assert rows["dave"]["status"] == (
        "graded; q1: agent code called sys.exit(0) (while loading dave/valueIterationAgents.py)"
        " | q6: file not found: dave/qlearningAgents.py"
    )
    assert rows["gina"]["status"].startswith("graded; q1: ")
    assert "valueIterationAgents.py, line 1: SyntaxError" in rows["gina"]["status"]
    assert rows["gina"]["q6"] == "6"
    assert rows["hal"]["status"] == (
        "graded; q6: the agent's process ended during the test (exit code 3)"
    )
    # Interrupted or not, a second run grades only what is missing.
    rows_before = gradebook.read_text()
    result = cli("batch", subs, "--csv", gradebook, "-q", "q1,q6", module="autograder")
    assert "graded 0 submissions (9 already" in result.stdout
    assert result.returncode == 1 and "2 submissions could not be graded" in result.stderr
    assert gradebook.read_text() == rows_before


@pytest.mark.skipif(not warm.available(), reason="warm interpreters fork: Linux only")
def test_a_command_ends_in_a_warm_interpreter_as_it_ends_in_a_new_one(tmp_path):
    """What verify and handout see of a write-up's command: its exit code, its output, the
    folder and arguments it ran with, a time-out, whether it runs warm or alone."""
    import subprocess
    import sys

    scripts = {
        "prints.py": "import os, sys\nprint(sys.argv, os.getcwd(), sys.path[0])\n"
        "print('to stderr', file=sys.stderr)\n",
        "exits.py": "import sys\nsys.exit(3)\n",
        "says.py": "import sys\nsys.exit('a sentence')\n",
        "raises.py": "import atexit\natexit.register(print, 'at exit')\nraise KeyError('x')\n",
        "reads.py": "import sys\nprint(repr(sys.stdin.read()))\n",
    }
    for name, text in scripts.items():
        (tmp_path / name).write_text(text)
    folder = tmp_path / "here"
    folder.mkdir()
    lines = [[sys.executable, str(tmp_path / name), "-x", "1"] for name in scripts]
    lines.append([sys.executable, "-m", "environments.gridworld", "--no-such-flag"])
    with warm.pool(2) as run:
        for args in lines:
            warmed, alone = run(args, str(folder), 60), warm.cold(args, str(folder), 60)
            assert (warmed.returncode, warmed.stdout) == (alone.returncode, alone.stdout), args
            assert warmed.stderr.splitlines()[-1:] == alone.stderr.splitlines()[-1:], args
        (tmp_path / "sleeps.py").write_text("import time\ntime.sleep(30)\n")
        with pytest.raises(subprocess.TimeoutExpired):
            run([sys.executable, str(tmp_path / "sleeps.py")], str(folder), 0.5)
        assert run(lines[1], str(folder), 60).returncode == 3  # still serving
