"""Bad input to discovery is refused naming the file and the field, never a traceback nor
a grade that waits forever: dependencies that cannot be met, a manifest record of a file
in another role, numbers too large, JSON nested too deeply, a test folder without
questions."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from autograder import course, discovery, manifest, schema
from autograder.errors import GraderError

from .conftest import ROOT, run_cli

TEST_CASES = os.path.join(ROOT, "test_cases")
HUGE = 10**399  # 400 digits
DEEP = "[" * 100000


def copy_of(tmp_path, *questions) -> str:
    """A test folder with ``questions`` of test_cases/ and the stored manifest."""
    for question in questions:
        shutil.copytree(os.path.join(TEST_CASES, question), tmp_path / question)
    shutil.copy(os.path.join(TEST_CASES, manifest.NAME), tmp_path / manifest.NAME)
    return str(tmp_path)


def edit(path, **fields) -> None:
    with open(path, encoding="utf-8") as handle:
        data = json.load(handle)
    data.update(fields)
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(data, handle)


def refused(test_dir, only=None) -> GraderError:
    with pytest.raises(GraderError) as raised:
        discovery.discover(test_dir, only)
    return raised.value


# -- depends_on ---------------------------------------------------------------------------
def test_a_cycle_of_dependencies_is_refused_naming_the_question_file(tmp_path):
    test_dir = copy_of(tmp_path, "q1", "q4")
    edit(tmp_path / "q1" / "question.json", depends_on=["q4"])
    edit(tmp_path / "q4" / "question.json", depends_on=["q1"])
    for only in (None, ["q1"], ["q4"]):  # a cycle reached from the selection
        error = refused(test_dir, only)
        assert error.field == "depends_on" and error.path.endswith("question.json")
        assert "cycle" in error.reason
    assert refused(test_dir).reason.startswith("q1 -> q4 -> q1 ")


def test_a_grade_of_a_cycle_ends_at_once_with_exit_2(tmp_path):
    test_dir = copy_of(tmp_path, "q1", "q4")
    edit(tmp_path / "q1" / "question.json", depends_on=["q4"])
    edit(tmp_path / "q4" / "question.json", depends_on=["q1"])
    reference = os.path.join(ROOT, "reference")
    done = run_cli("--student-dir", reference, "--test-dir", test_dir, "-q", "q1,q4", timeout=60)
    assert done.returncode == 2, done.stdout[-500:] + done.stderr[-500:]
    assert "depends_on" in done.stderr and "Traceback" not in done.stderr


def test_a_question_that_depends_on_itself_is_refused(tmp_path):
    test_dir = copy_of(tmp_path, "q1", "q4")
    path = tmp_path / "q1" / "question.json"
    edit(path, depends_on=["q1"])
    error = refused(test_dir)
    assert (error.path, error.field) == (str(path), "depends_on")
    assert "itself" in error.reason


def test_a_dependency_the_folder_lacks_is_none(tmp_path):
    # a package of some questions (gradescope -q q1,q9) keeps q9's depends_on q6
    test_dir = copy_of(tmp_path, "q1", "q4")
    edit(tmp_path / "q1" / "question.json", depends_on=["q6"])
    assert [q.id for q in discovery.discover(test_dir)] == ["q1", "q4"]


def test_a_selection_that_builds_on_a_question_left_out_still_loads(tmp_path):
    test_dir = copy_of(tmp_path, "q1", "q4")
    edit(tmp_path / "q1" / "question.json", depends_on=["q4"])
    (question,) = discovery.discover(test_dir, ["q1"])
    assert question.id == "q1" and question.depends_on == ["q4"]
    edit(tmp_path / "q4" / "question.json", depends_on=["q4"])  # read though left out
    assert refused(test_dir, ["q1"]).path.endswith(os.path.join("q4", "question.json"))


# -- a record counts for one role ---------------------------------------------------------
def test_a_question_file_given_as_a_test_is_validated_as_a_test(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    path = os.path.join(test_dir, "q1", "question.json")
    with pytest.raises(GraderError) as raised:
        discovery.single_test(path, test_dir)
    assert (raised.value.path, raised.value.field) == (path, "kind")
    shutil.copy(path, tmp_path / "q1" / "07-copy.json")
    error = refused(test_dir)
    assert (error.path, error.field) == (str(tmp_path / "q1" / "07-copy.json"), "kind")


def test_a_test_file_over_a_question_file_is_validated_as_a_question(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    path = tmp_path / "q1" / "question.json"
    shutil.copy(tmp_path / "q1" / "01-tiny-column.json", path)
    error = refused(test_dir)
    assert error.path == str(path) and error.field in ("title", "kind")
    with pytest.raises(GraderError):
        discovery.question_titles(test_dir)


# -- numbers too large --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "field", "value"),
    [
        ("01-tiny-column.json", "points", HUGE),
        ("01-tiny-column.json", "timeout_s", HUGE),
        ("01-tiny-column.json", "timeout_s", 3601),
        ("question.json", "points", HUGE),
        ("question.json", "points", 1001),
    ],
)
def test_points_and_time_limits_are_bounded(tmp_path, name, field, value):
    test_dir = copy_of(tmp_path, "q1")
    path = tmp_path / "q1" / name
    edit(path, **{field: value})
    error = refused(test_dir)
    assert (error.path, error.field) == (str(path), field)
    assert "above the maximum" in error.reason


def test_a_huge_number_in_a_manifest_head_costs_a_decoding_not_a_crash(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    target = tmp_path / manifest.NAME
    document = json.loads(target.read_text(encoding="utf-8"))
    first = document["files"]["q1/01-tiny-column.json"]
    for head in ({"points": HUGE}, {"timeout_s": HUGE}):
        document["heads"][first].update({"points": 1, "timeout_s": 2, **head})
        target.write_text(json.dumps(document), encoding="utf-8")
        assert manifest.known(test_dir)[first] is None
        test = discovery.discover(test_dir)[0].tests[0]
        assert (test.points, test.timeout_s) == (1.0, 2)


def test_huge_points_in_a_course_file_are_refused(tmp_path):
    for fields in ({"total_points": HUGE}, {"points": HUGE}):
        entry = {"id": "q1", "question": "q1", **{k: v for k, v in fields.items() if k == "points"}}
        data = {"schema": course.SCHEMA, "title": "one", "questions": [entry]}
        data.update({k: v for k, v in fields.items() if k == "total_points"})
        path = tmp_path / "course.json"
        path.write_text(json.dumps(data), encoding="utf-8")
        with pytest.raises(GraderError) as raised:
            course.load(str(path)).questions(TEST_CASES)
        assert raised.value.path == str(path)
        assert raised.value.field in ("total_points", "questions[0].points")


# -- JSON the decoder cannot read ---------------------------------------------------------
@pytest.mark.parametrize("name", ["01-tiny-column.json", "question.json"])
@pytest.mark.parametrize("text", [DEEP, '{"points": ' + "9" * 5000 + "}"])
def test_json_nested_too_deeply_or_with_too_many_digits_is_refused(tmp_path, name, text):
    test_dir = copy_of(tmp_path, "q1")
    path = tmp_path / "q1" / name
    path.write_text(text, encoding="utf-8")
    error = refused(test_dir)
    assert error.path == str(path) and "not valid JSON" in error.reason


def test_a_document_too_deep_to_check_is_refused_naming_the_file():
    """One that a shallower stack than a test's decodes reaches the validator."""
    with open(os.path.join(TEST_CASES, "q1", "04-discount-grid.json"), encoding="utf-8") as f:
        data = json.load(f)
    deep: list = []
    for _ in range(100000):
        deep = [deep]
    data["agent"]["discount"] = deep
    with pytest.raises(GraderError) as raised:
        schema.validate(data, data["kind"], "q1/04-discount-grid.json")
    assert raised.value.path == "q1/04-discount-grid.json"
    assert "nested too deeply" in raised.value.reason


def test_a_manifest_nested_too_deeply_is_ignored(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    (tmp_path / manifest.NAME).write_text(DEEP, encoding="utf-8")
    assert manifest.known(test_dir) == {}
    assert len(discovery.discover(test_dir)[0].tests) == 6


# -- a test folder without questions -------------------------------------------------------
def test_a_test_folder_without_questions_is_refused(tmp_path):
    for test_dir in (os.path.join(TEST_CASES, "q1"), os.path.join(TEST_CASES, "schema"), tmp_path):
        error = refused(str(test_dir))
        assert error.reason.startswith("no questions in ")
        assert os.path.basename(test_dir) in error.reason
    reference = os.path.join(ROOT, "reference")
    done = run_cli("--student-dir", reference, "--test-dir", tmp_path, timeout=60)
    assert done.returncode == 2, done.stdout[-500:] + done.stderr[-500:]
    assert "no questions in" in done.stderr
    listed = run_cli("--list", "--test-dir", tmp_path, timeout=60)
    assert listed.returncode == 2 and "no questions in" in listed.stderr
