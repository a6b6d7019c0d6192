"""Bad input to ``generate`` and ``batch``: a clear error (exit 2), never a traceback,
and nothing written or graded for nothing."""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys

import pytest

from .conftest import ROOT

SPEC = os.path.join(ROOT, "test_cases", "specs", "q1.json")


def generate(spec_dir, test_dir, *args, file_limit=None):
    """``python -m autograder generate q1`` with these folders (``file_limit``: the
    largest file, in bytes, the process may write)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    return subprocess.run(
        [sys.executable, "-m", "autograder", "generate", "q1"]
        + ["--spec-dir", str(spec_dir), "--test-dir", str(test_dir), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit if file_limit else None,
    )


def spec_folder(tmp_path, edit=None):
    """A spec folder holding q1's spec, changed by ``edit`` (spec -> the new document)."""
    folder = tmp_path / "specs"
    folder.mkdir()
    with open(SPEC, encoding="utf-8") as handle:
        spec = json.load(handle)
    if edit is not None:
        spec = edit(spec)
    (folder / "q1.json").write_text(json.dumps(spec), encoding="utf-8")
    return folder


def assert_clear_error(result, *words):
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in result.stderr, result.stderr


def test_a_write_that_fails_partway_leaves_the_old_test_file(tmp_path):
    specs = spec_folder(tmp_path)
    tests = tmp_path / "tests"
    assert generate(specs, tests).returncode == 0  # also prepares the reference's worker
    target = tests / "q1" / "06-maze-grid.json"
    before = target.read_bytes()
    assert len(before) > 8192

    def edit(spec):
        spec["tests"][5]["description"] = "the maze, described anew"
        return spec

    shutil.rmtree(specs)
    specs = spec_folder(tmp_path, edit)
    result = generate(specs, tests, "--force", file_limit=8192)
    assert_clear_error(result, "06-maze-grid.json", "cannot write")
    assert target.read_bytes() == before
    written = sorted(t["file"] for t in json.loads((specs / "q1.json").read_text())["tests"])
    # No temporary file is left behind.
    assert sorted(os.listdir(tests / "q1")) == sorted(["question.json", *written])
    assert generate(specs, tests, "--force").returncode == 0
    assert b"the maze, described anew" in target.read_bytes()


def _file(index, name):
    def edit(spec):
        spec["tests"][index]["file"] = name
        return spec

    return edit


@pytest.mark.parametrize(
    "name",
    [
        "../q2/01-tiny-column.json",
        "sub/01.json",
        "question.json",
        "Question.json",
        "notjson.txt",
        "01.JSON",
        ".hidden.json",
        ".json",
        "",
        "02-tiny-column-noisy.json",  # tests[1]'s
    ],
)
def test_a_test_file_name_grading_would_not_read_is_refused_before_anything_is_written(
    tmp_path, name
):
    specs = spec_folder(tmp_path, _file(3, name))
    tests = tmp_path / "tests"
    (tests / "q2").mkdir(parents=True)
    result = generate(specs, tests)
    assert_clear_error(result, "q1.json", "field tests[3].file")
    assert os.listdir(tests) == ["q2"] and os.listdir(tests / "q2") == []


@pytest.mark.parametrize(
    ("document", "field", "words"),
    [
        ([1], "(top level)", "a JSON object"),
        ({"schema": "rlgrade.spec/1", "question": 5, "tests": []}, "question", "object"),
        ({"schema": "rlgrade.spec/1", "tests": 5}, "tests", "list"),
        ({"schema": "rlgrade.spec/1", "tests": [5]}, "tests[0]", "object"),
        ({"tests": [{"kind": "value_iteration", "file": 5}]}, "tests[0].file", "string"),
        ({"tests": [{"kind": 5, "file": "a.json"}]}, "tests[0].kind", "string"),
        ({"tests": [{"file": "a.json"}]}, "tests[0].kind", "required, and missing"),
        ({"tests": [{"kind": "value_iteration"}]}, "tests[0].file", "required, and missing"),
    ],
)
def test_a_malformed_spec_is_refused_naming_the_field(tmp_path, document, field, words):
    specs = spec_folder(tmp_path, lambda spec: document)
    tests = tmp_path / "tests"
    tests.mkdir()
    result = generate(specs, tests)
    assert_clear_error(result, "q1.json", f"field {field}:", words)
    assert os.listdir(tests) == []


def batch(tmp_path, *args):
    submissions = tmp_path / "submissions"
    (submissions / "alice").mkdir(parents=True, exist_ok=True)
    shutil.copy(os.path.join(ROOT, "reference", "valueIterationAgents.py"), submissions / "alice")
    return subprocess.run(
        [sys.executable, "-m", "autograder", "batch", str(submissions), "-q", "q1", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--timeout", "-1"),
        ("--timeout", "0"),
        ("--timeout", "nan"),
        ("--timeout", "1e12"),
        ("-j", "0"),
        ("-j", "-2"),
        ("-j", "two"),
        ("--memory-mb", "5"),
        ("--memory-mb", "lots"),
    ],
)
def test_an_out_of_range_batch_flag_is_a_usage_error(tmp_path, flag, value):
    gradebook = tmp_path / "grades.csv"
    result = batch(tmp_path, "--csv", str(gradebook), flag, value)
    named = flag if flag.startswith("--") else "-j/--jobs"
    shown = f"{value} MB" if value == "5" else repr(value)
    assert_clear_error(result, "usage:", f"error: argument {named}: {shown}")
    assert not gradebook.exists()


def test_batch_grades_each_submission_within_its_memory_mb(tmp_path):
    import csv

    alice = tmp_path / "submissions" / "alice"
    alice.mkdir(parents=True)
    with open(os.path.join(ROOT, "reference", "valueIterationAgents.py"), encoding="utf-8") as f:
        source = f.read()
    hoard = "_HOARD = bytearray(400 << 20)  # 400 MB as the file loads\n"
    (alice / "valueIterationAgents.py").write_text(hoard + source)
    scores = []
    for limit in ("256", "0"):
        gradebook = tmp_path / f"grades-{limit}.csv"
        result = subprocess.run(
            [sys.executable, "-m", "autograder", "batch", str(alice.parent), "-q", "q1",
             "--csv", str(gradebook), "--memory-mb", limit],
            cwd=ROOT, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        (row,) = csv.DictReader(gradebook.open(encoding="utf-8"))
        scores.append((float(row["q1"]), "ran out of memory" in row["status"]))
    assert scores == [(0, True), (6, False)]


@pytest.mark.parametrize(
    ("where", "words"),
    [
        ("missing/grades.csv", "does not exist"),
        ("submissions", "is a folder"),
        ("submissions/alice/valueIterationAgents.py/grades.csv", "is not a folder"),
    ],
)
def test_a_gradebook_that_cannot_be_written_is_refused_before_grading(tmp_path, where, words):
    result = batch(tmp_path, "--csv", str(tmp_path / where))
    assert_clear_error(result, str(tmp_path / where), words)
    assert "graded" not in result.stdout and "[1/1]" not in result.stderr


@pytest.mark.parametrize(
    "first_lines",
    ["name,score\nalice,3\n", "submission,q2,total,duration_s,status\n", "\xff\xfe"],
    ids=["another-file", "other-questions", "not-text"],
)
def test_a_gradebook_of_other_columns_is_never_appended_to(tmp_path, first_lines):
    gradebook = tmp_path / "grades.csv"
    gradebook.write_bytes(first_lines.encode("latin-1"))
    result = batch(tmp_path, "--csv", str(gradebook))
    assert_clear_error(result, str(gradebook), "gradebook")
    assert gradebook.read_bytes() == first_lines.encode("latin-1")


@pytest.mark.parametrize(
    "question, file, list_name, field",
    [
        ("q1", "01-tiny-column.json", "policy", "checkpoints[0].policy[1].actions"),
        ("q6", "02-tiny-column.json", "qvalues", "checkpoints[0].qvalues[1].action"),
    ],
)
def test_an_expected_action_that_is_not_legal_is_refused(
    tmp_path, question, file, list_name, field
):
    # A right answer could never pass it: the test is wrong, not the student
    folder = tmp_path / "tests"
    shutil.copytree(os.path.join(ROOT, "test_cases", question), folder / question)
    path = folder / question / file
    data = json.loads(path.read_text(encoding="utf-8"))
    entry = data["checkpoints"][0][list_name][1]
    if list_name == "policy":
        entry["actions"] = ["fly"]
    else:
        entry["action"] = "fly"
    path.write_text(json.dumps(data), encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "autograder.py", "--student-dir", "reference", "--test-dir", folder],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stdout + done.stderr
    assert field in done.stderr and "'fly' is not a legal action" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("name", ["../q1", "q1/x", "schema", ".q1"])
def test_a_question_name_that_is_not_a_plain_name_is_refused(tmp_path, name):
    result = subprocess.run(
        [sys.executable, "-m", "autograder", "generate", name, "--test-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert_clear_error(result, f"{name!r} is not a question's name")
    assert os.listdir(tmp_path) == []


def test_an_empty_gradebook_left_by_a_batch_that_ended_early_is_resumed(tmp_path):
    gradebook = tmp_path / "grades.csv"
    gradebook.write_text("")
    result = batch(tmp_path, "--csv", str(gradebook))
    assert result.returncode == 0, result.stderr
    lines = gradebook.read_text().splitlines()
    assert lines[0].startswith("submission,q1,") and lines[1].startswith("alice,6,")


@pytest.mark.parametrize("limit", ["soon", -1, 10**6])
def test_a_spec_s_time_limit_is_checked_when_only_the_limits_are_sized(tmp_path, limit):
    def with_limit(spec):
        spec["tests"][0]["timeout_s"] = limit
        return spec

    specs = spec_folder(tmp_path, with_limit)
    tests = tmp_path / "tests"
    shutil.copytree(os.path.join(ROOT, "test_cases", "q1"), tests / "q1")
    first = tests / "q1" / json.loads(spec_text())["tests"][0]["file"]
    before = first.read_bytes()
    result = generate(specs, tests, "--time-limits", "--force")
    assert_clear_error(result, "timeout_s")
    assert first.read_bytes() == before


def spec_text():
    with open(SPEC, encoding="utf-8") as handle:
        return handle.read()
