"""The manifest of validated test files (``test_cases/validated.json``): what it records is
not validated again at grading time; everything else still is."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from autograder import discovery, kinds, manifest, schema
from autograder.errors import GraderError

from .conftest import ROOT, run_cli

TEST_CASES = os.path.join(ROOT, "test_cases")


def every_stored_file(test_dir=TEST_CASES):
    for folder in discovery.question_folders(test_dir):
        for name in sorted(os.listdir(folder)):
            if name.endswith(".json"):
                yield os.path.join(folder, name)


def test_the_stored_manifest_records_every_stored_test_file():
    known = manifest.known(TEST_CASES)
    stale = [
        os.path.relpath(path, TEST_CASES)
        for path in every_stored_file()
        if manifest.digest(open(path, "rb").read()) not in known  # noqa: SIM115
    ]
    assert not stale, (
        f"test files changed since the manifest was written: {', '.join(stale)}; "
        "run `python -m autograder verify` (it records them in test_cases/validated.json)"
    )
    tests = [path for path in every_stored_file() if not path.endswith("question.json")]
    headless = [
        os.path.relpath(path, TEST_CASES)
        for path in tests
        if known[manifest.digest(open(path, "rb").read())] is None  # noqa: SIM115
    ]
    assert not headless, f"no head recorded (run `python -m autograder verify`): {headless}"


def test_a_recorded_test_is_decoded_when_first_read_and_is_the_file_it_was(tmp_path, monkeypatch):
    test_dir = copy_of(tmp_path, "q1", "q6")
    manifest.record(test_dir, every_stored_file(test_dir))
    decoded = []
    plain = discovery._decoded
    monkeypatch.setattr(
        discovery, "_decoded", lambda raw, path: decoded.append(path) or plain(raw, path)
    )
    questions = discovery.discover(test_dir)
    assert sorted(os.path.basename(path) for path in decoded) == ["question.json"] * 2
    test = questions[1].tests[4]
    with open(test.path, encoding="utf-8") as handle:
        stored = json.load(handle)
    assert (test.kind, test.points, test.timeout_s) == (
        stored["kind"], float(stored.get("points", 1.0)), stored.get("timeout_s")
    )  # fmt: skip
    assert test.data == stored and decoded[-1] == test.path
    assert test.data is test.data and len(decoded) == 3  # decoded once
    monkeypatch.setattr(discovery, "_decoded", plain)
    assert questions == discovery.discover(test_dir, revalidate=True)


def test_a_malformed_head_costs_a_decoding_at_discovery_never_a_wrong_test(tmp_path, counted):
    test_dir = copy_of(tmp_path, "q1")
    target = manifest.record(test_dir, every_stored_file(test_dir))
    with open(target, encoding="utf-8") as handle:
        document = json.load(handle)
    first = document["files"]["q1/01-tiny-column.json"]
    limit = {"timeout_s": 2}
    bad = [
        *({"kind": 3, "points": 1, **limit}, {"kind": "value_iteration", "points": "1", **limit}),
        *({"points": 1, **limit}, [], None, {"kind": "value_iteration", "points": 1}),
        *({"kind": "value_iteratio", "points": 1, **limit}, {"kind": "value_iteration", **limit}),
        {"kind": "value_iteration", "points": float("inf"), **limit},
        {"kind": "value_iteration", "points": -1, **limit},
        {"kind": "value_iteration", "points": 1, "timeout_s": 0},
        {"kind": "value_iteration", "points": 1, "timeout_s": float("nan")},
        {"kind": "value_iteration", "points": 1, "extra": 1, **limit},
    ]
    for head in bad:
        document["heads"][first] = head
        with open(target, "w", encoding="utf-8") as handle:
            json.dump(document, handle)
        assert manifest.known(test_dir)[first] is None
        test = discovery.discover(test_dir)[0].tests[0]
        assert test.kind == "value_iteration" and test._raw is None  # decoded now
    assert counted == []  # recorded as valid all the same: not validated again


@pytest.fixture
def counted(monkeypatch):
    """How often the schemas and the kinds' checks are asked to validate a file."""
    calls = []
    validate, get = schema.validate, kinds.get

    def counting_validate(document, name, *args, **kw):
        calls.append(name)
        return validate(document, name, *args, **kw)

    class Counting:
        def __init__(self, kind):
            self.kind = kind

        def check(self, data, where):
            calls.append("check")
            return self.kind.check(data, where)

        def __getattr__(self, name):
            return getattr(self.kind, name)

    monkeypatch.setattr(schema, "validate", counting_validate)
    monkeypatch.setattr(kinds, "get", lambda name: Counting(get(name)))
    return calls


def copy_of(tmp_path, *questions):
    for question in questions:
        shutil.copytree(os.path.join(TEST_CASES, question), tmp_path / question)
    return str(tmp_path)


def test_recorded_files_are_read_without_validating_them(tmp_path, counted):
    test_dir = copy_of(tmp_path, "q1", "q6")
    discovery.discover(test_dir)
    assert counted.count("check") == 12 and "question" in counted  # no manifest yet
    manifest.record(test_dir, every_stored_file(test_dir))
    counted.clear()
    questions = discovery.discover(test_dir)
    assert counted == []
    assert [len(question.tests) for question in questions] == [6, 6]
    assert discovery.discover(test_dir, revalidate=True) and counted.count("check") == 12


def test_a_file_edited_by_hand_is_validated_and_refused_with_file_and_field(tmp_path, counted):
    test_dir = copy_of(tmp_path, "q1")
    manifest.record(test_dir, every_stored_file(test_dir))
    path = tmp_path / "q1" / "04-discount-grid.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    data["agent"]["discount"] = "0.9"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(GraderError) as raised:
        discovery.discover(test_dir)
    assert raised.value.path.endswith("04-discount-grid.json")
    assert raised.value.field == "agent.discount"
    assert counted.count("test") == 1  # the other files of q1 were not validated


def test_records_are_of_contents_not_paths_and_survive_crlf(tmp_path, counted):
    test_dir = copy_of(tmp_path, "q1")
    manifest.record(test_dir, every_stored_file(test_dir))
    path = tmp_path / "q1" / "01-tiny-column.json"
    path.write_bytes(path.read_bytes().replace(b"\n", b"\r\n"))
    discovery.single_test(str(path), test_dir)
    discovery.discover(test_dir)
    assert counted == []
    discovery.single_test(str(path))  # no manifest named: validated
    assert "test" in counted


def test_a_manifest_made_against_other_schemas_counts_for_nothing(tmp_path, counted):
    test_dir = copy_of(tmp_path, "q1")
    target = manifest.record(test_dir, every_stored_file(test_dir))
    with open(target, encoding="utf-8") as handle:
        document = json.load(handle)
    assert document["schemas"] == manifest.schemas_digest()
    document["schemas"] = "0" * 64
    with open(target, "w", encoding="utf-8") as handle:
        json.dump(document, handle)
    assert manifest.known(test_dir) == {}
    discovery.discover(test_dir)
    assert counted.count("check") == 6


def test_record_keeps_records_of_unchanged_files_and_drops_changed_ones(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    files = list(every_stored_file(test_dir))
    manifest.record(test_dir, files)
    before = os.stat(os.path.join(test_dir, manifest.NAME)).st_mtime_ns
    manifest.record(test_dir, files[:1])  # the same records: the file is not written
    assert os.stat(os.path.join(test_dir, manifest.NAME)).st_mtime_ns == before
    with open(files[2], "a", encoding="utf-8") as handle:
        handle.write("\n")
    manifest.record(test_dir, files[:1])
    with open(os.path.join(test_dir, manifest.NAME), encoding="utf-8") as handle:
        recorded = json.load(handle)["files"]
    assert sorted(recorded) == sorted(
        os.path.relpath(path, test_dir) for path in files if path != files[2]
    )


def test_a_malformed_manifest_is_ignored(tmp_path):
    test_dir = copy_of(tmp_path, "q1")
    for text in ("{", "[]", '{"schema": "rlgrade.validated/1"}', "\xff"):
        (tmp_path / manifest.NAME).write_text(text, encoding="latin-1")
        assert manifest.known(test_dir) == {}
        assert len(discovery.discover(test_dir)[0].tests) == 6


def test_a_head_that_is_not_the_files_stops_the_grade_naming_the_file(tmp_path):
    """A well-formed head that says other than its file (a manifest edited by hand)
    never grades: reading the test's data refuses it, naming the file, and a grade of it
    is a grader error (exit 2), not a score."""
    test_dir = copy_of(tmp_path, "q1")
    target = manifest.record(test_dir, every_stored_file(test_dir))
    with open(target, encoding="utf-8") as handle:
        document = json.load(handle)
    first = document["files"]["q1/01-tiny-column.json"]
    document["heads"][first] = dict(document["heads"][first], points=5)
    with open(target, "w", encoding="utf-8") as handle:
        json.dump(document, handle)
    test = discovery.discover(test_dir)[0].tests[0]
    assert test.points == 5.0  # the head's word, until the file is read
    with pytest.raises(GraderError) as raised:
        test.data  # noqa: B018
    assert raised.value.path.endswith("01-tiny-column.json")
    assert "verify" in str(raised.value)
    done = run_cli("--student-dir", os.path.join(ROOT, "reference"), "--test-dir", test_dir)
    assert done.returncode == 2, done.stdout[-500:] + done.stderr[-500:]
    assert "01-tiny-column.json" in done.stderr and "records another kind" in done.stderr


def test_a_course_reads_recorded_files_without_validating_them(tmp_path, counted):
    """A grade that follows a course file reads the test folder as discovery does: what
    the manifest records is not validated again (nor decoded before its test runs)."""
    from autograder import course

    test_dir = copy_of(tmp_path / "tests", "q1", "q6")
    manifest.record(test_dir, every_stored_file(test_dir))
    path = tmp_path / "course.json"
    path.write_text(
        json.dumps(
            {
                "schema": course.SCHEMA,
                "title": "two questions",
                "questions": [{"id": "Q1", "question": "q6"}, {"id": "Q2", "question": "q1"}],
            }
        ),
        encoding="utf-8",
    )
    counted.clear()
    questions = course.load(str(path)).questions(test_dir)
    assert [(q.id, len(q.tests)) for q in questions] == [("Q1", 6), ("Q2", 6)]
    assert "test" not in counted and "check" not in counted
    assert all(test._raw is not None for q in questions for test in q.tests)


def test_the_prefetch_decodes_every_recorded_test_and_stops_at_one_it_cannot(tmp_path):
    """``discovery.prefetch`` decodes, in a thread of its own, the tests a grade will
    read; a file its head misdescribes stops it there, unraised (the test tells it)."""
    test_dir = copy_of(tmp_path, "q1", "q6")
    target = manifest.record(test_dir, every_stored_file(test_dir))
    questions = discovery.discover(test_dir)
    discovery.prefetch(questions).join(60)
    assert all(test._raw is None for q in questions for test in q.tests)
    assert discovery.prefetch(questions) is None  # nothing left to decode
    with open(target, encoding="utf-8") as handle:
        document = json.load(handle)
    lying = document["files"]["q6/02-tiny-column.json"]
    document["heads"][lying] = dict(document["heads"][lying], points=5)
    with open(target, "w", encoding="utf-8") as handle:
        json.dump(document, handle)
    questions = discovery.discover(test_dir)
    discovery.prefetch(questions).join(60)
    decoded = [test._raw is None for q in questions for test in q.tests]
    assert decoded == [True] * 7 + [False] * 5  # q1's six, q6's first; then it stopped
    with pytest.raises(GraderError):
        questions[1].tests[1].data  # noqa: B018
