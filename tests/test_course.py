"""The instructor's course file (issue 22): numbering, points, extra credit, dependencies,
visibility, a leaderboard of the grader's own measurements, ``course check``."""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import re
import shutil
import zipfile
from xml.etree import ElementTree

import pytest

from autograder import course, discovery, report, schema
from autograder import results as outcome
from autograder.errors import GraderError

from .conftest import FIXTURES, ROOT

TEST_DIR = os.path.join(ROOT, "test_cases")

# The classic's 2025 numbering and points (our folder -> the course's number, points);
# q4, prioritized sweeping, is its extra credit.
CLASSIC_2025 = {
    "q1": ("q1", 5),
    "q2": ("q2", 1),
    "q3": ("q3", 5),
    "q5": ("q4", 1),
    "q6": ("q5", 5),
    "q7": ("q6", 3),
    "q8": ("q7", 1),
    "q15": ("q8", 1),
    "q10": ("q9", 4),
}


def write_course(folder, **fields) -> str:
    data = {"schema": course.SCHEMA, **fields}
    path = os.path.join(folder, "course.json")
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(data, handle)
    return path


def classic_2025_submission(folder) -> str:
    spec = importlib.util.spec_from_file_location(
        "make_classic_2025", os.path.join(FIXTURES, "classic_2025", "make.py")
    )
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    return make.make(str(folder))


# -- the file and its profiles -----------------------------------------------------------
@pytest.mark.parametrize("name", course.profiles())
def test_every_profile_is_valid_and_checks_clean(name):
    path = course.locate(name)
    with open(path, encoding="utf-8") as handle:
        document = json.load(handle)
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.Draft202012Validator(schema.load_schema("course")).validate(document)
    assert schema.is_valid(document, "course")
    assert course.load(path).problems(TEST_DIR, deep=True) == []


def test_the_profiles_follow_the_readme_table_of_classic_numbers():
    """README: 'Our questions and the classic's numbers for the same task'. Each profile
    numbers each of our questions as its year's column does."""
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as handle:
        readme = handle.read()
    if "| here | task |" not in readme:
        pytest.skip("the README's table of the classic years has not landed yet")
    rows = [line.split("|")[1:-1] for line in readme.splitlines() if line.startswith("| q")]
    header = next(line for line in readme.splitlines() if line.startswith("| here | task |"))
    years = [cell.strip() for cell in header.split("|")[1:-1]]
    table = {row[0].strip(): dict(zip(years, (cell.strip() for cell in row))) for row in rows}
    for profile, column in (("classic-2025", "2025"), ("classic-2018", "2018, 2019, 2024")):
        found = course.load(course.locate(profile))
        for entry in found.entries:
            if entry.source in table:  # Pac-Man's questions have a row of their own
                assert table[entry.source][column].lower() == entry.id, (profile, entry.source)


def test_the_2025_profile_has_the_classics_numbers_points_and_extra_credit():
    found = course.load(course.locate("classic-2025"))
    assert {e.source: (e.id, e.points) for e in found.entries} == CLASSIC_2025
    assert [e.id for e in found.entries if e.extra_credit] == ["q4"]
    assert found.total_points == sum(p for qid, (n, p) in CLASSIC_2025.items() if n != "q4")


def test_without_a_course_file_nothing_changes(tmp_path):
    assert course.active(root=str(tmp_path)) is None
    assert course.active(course.NONE) is None
    questions = discovery.discover(TEST_DIR, ["q1"])
    assert questions[0].source == "" and not questions[0].extra_credit
    test = outcome.TestResult("t.json", "", True, 1.0, 1.0, "", 0.1)
    question = outcome.QuestionResult("q1", "Value iteration", 1.0, 1.0, [test])
    result = outcome.Report([question], 0.2)
    data = report.as_json(result)
    assert set(data) == {"schema", "score", "max_score", "duration_s", "notes", "questions"}
    assert set(data["questions"][0]) == {"id", "title", "score", "max_score", "tests"}
    assert "visibility" not in data["questions"][0]["tests"][0]
    results = report.as_gradescope(result)
    assert "leaderboard" not in results and results["tests"][0]["visibility"] == "visible"
    assert "visibility" not in report.as_junit(result)


# -- course check ------------------------------------------------------------------------
def test_course_check_names_the_file_and_field_of_every_problem(cli, tmp_path):
    path = write_course(
        tmp_path,
        total_points=10,
        questions=[
            {"id": "q1", "question": "q1", "points": 4},
            {"id": "q2", "question": "q99", "points": 3},
            {"id": "q3", "question": "q6", "points": 3, "depends_on": ["q4"]},
            {"id": "Q1", "question": "q7", "depends_on": ["q3"]},
        ],
        leaderboard=[{"name": "Speed", "measure": "no_such_measure"}],
    )
    result = cli("course", "check", path, module="autograder")
    assert result.returncode == 2, result.stdout + result.stderr
    out = result.stdout
    assert "field questions[1].question: there is no question 'q99'" in out
    assert "field questions[2].depends_on: 'q4' is not a question of this course" in out
    assert "field questions[3].id: 'Q1' is used twice" in out
    assert "field leaderboard[0].measure: 'no_such_measure' is not measured" in out
    assert out.count(str(tmp_path)) >= 4 or out.count("course.json") >= 4


def test_course_check_finds_points_that_do_not_add_up_and_a_measure_no_test_takes(tmp_path):
    path = write_course(
        tmp_path,
        total_points=10,
        questions=[
            {"id": "q1", "question": "q1", "points": 4},
            {"id": "q2", "question": "q6", "points": 5},
            {"id": "ec", "question": "q5", "points": 2, "extra_credit": True},
        ],
        leaderboard=[{"name": "Crawler", "measure": "crawler_speed"}],
    )
    problems = dict(course.load(path).problems(TEST_DIR, deep=True))
    assert problems["total_points"] == (
        "the questions that count (extra credit aside) add up to 9, not 10"
    )
    assert (
        "no question of this course has a test that measures crawler_speed"
        in (problems["leaderboard[0].measure"])
    )


def test_a_malformed_course_file_is_refused_by_grading_naming_the_field(cli, tmp_path):
    path = write_course(tmp_path, questions=[{"id": "q1", "question": "q1", "points": "4"}])
    result = cli("--course", path, "-q", "q1")
    assert result.returncode == 2
    assert "field questions[0].points: expected number" in result.stderr
    assert "Traceback" not in result.stderr
    path = write_course(tmp_path, questions=[{"id": "q1", "question": "q1", "depends_on": ["q0"]}])
    result = cli("--course", path)
    assert result.returncode == 2 and "questions[0].depends_on" in result.stderr


def test_course_init_writes_course_json_from_a_profile_and_keeps_one_there(tmp_path):
    from autograder.instructor import course as verb

    assert verb.init("classic-2025", root=str(tmp_path)) == 0
    with open(tmp_path / "course.json", encoding="utf-8") as handle:
        assert json.load(handle)["questions"][3]["extra_credit"] is True
    with pytest.raises(GraderError, match="already there"):
        verb.init("classic-2018", root=str(tmp_path))
    with pytest.raises(GraderError, match="classic-2025"):
        verb.init("classic-1999", root=str(tmp_path))


# -- grading by a course -----------------------------------------------------------------
def test_questions_are_renamed_reordered_and_rewired(tmp_path):
    path = write_course(
        tmp_path,
        questions=[
            {"id": "A", "question": "q6", "title": "Learning", "points": 2},
            {"id": "B", "question": "q8"},
            {"id": "C", "question": "q1", "scoring": "all_or_nothing"},
            {"id": "D", "question": "q2", "depends_on": ["A"]},
            {"id": "E", "question": "q3"},
        ],
    )
    questions = course.load(path).questions(TEST_DIR)
    assert [q.id for q in questions] == ["A", "B", "C", "D", "E"]
    a, b, c, d, e = questions
    assert (a.source, a.title, a.points) == ("q6", "Learning", 2.0)
    assert (b.title, b.points) == ("Bridge crossing revisited", 1.0)
    assert b.depends_on == ["A"]  # q8 builds on q6, which this course calls A
    assert c.scoring == "all_or_nothing" and c.origin.scoring == "per_test"
    assert d.depends_on == ["A"]  # the course's own, not q2's q1
    assert e.depends_on == ["C"]  # q3 builds on q1, which this course calls C
    (tmp_path / "early").mkdir()
    early = write_course(
        tmp_path / "early",
        questions=[{"id": "a", "question": "q2"}, {"id": "b", "question": "q1"}],
    )
    first = course.load(early).questions(TEST_DIR)[0]
    assert first.depends_on == []  # q2 builds on q1, graded after it here: no dependency
    only = course.load(path).questions(TEST_DIR, ["b", "A"])
    assert [q.id for q in only] == ["A", "B"]
    with pytest.raises(GraderError, match="the questions of this course .* are A B C D E"):
        course.load(path).questions(TEST_DIR, ["q6"])


def test_a_classic_2025_submission_gets_the_classics_points_under_its_numbers(cli, tmp_path):
    """The issue's 'done when': every output, the classic's numbers and points, the extra
    credit scored above the maximum."""
    folder = classic_2025_submission(tmp_path / "submission")
    outputs = {name: tmp_path / name for name in ("r.json", "r.xml", "r.html", "g.json")}
    result = cli(
        "--course",
        "classic-2025",
        "--student-dir",
        folder,
        "--json",
        outputs["r.json"],
        "--junit",
        outputs["r.xml"],
        "--html",
        outputs["r.html"],
        "--gradescope",
        outputs["g.json"],
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr
    expected = {number: points for number, points in CLASSIC_2025.values()}
    counted = sum(p for n, p in expected.items() if n != "q4")
    # text
    summary = result.stdout.split("\nSummary\n", 1)[1]
    for number, points in expected.items():
        assert re.search(rf"^  {number}\s+{points}/{points}\b", summary, re.M), number
    assert re.search(r"^  q4\s+1/1  \(extra credit\)$", summary, re.M)
    assert re.search(rf"^  total\s+{counted + 1}/{counted}$", summary, re.M)
    assert "Question q5: Q-Learning" in result.stdout
    # JSON
    with open(outputs["r.json"], encoding="utf-8") as handle:
        data = json.load(handle)
    assert [(q["id"], q["score"], q["max_score"]) for q in data["questions"]] == [
        (n, float(p), float(p)) for n, p in expected.items()
    ]
    assert [q["source"] for q in data["questions"]] == list(CLASSIC_2025)
    assert (data["score"], data["max_score"], data["extra_credit_score"]) == (
        counted + 1,
        counted,
        1,
    )
    # JUnit
    suites = ElementTree.parse(outputs["r.xml"]).getroot().findall("testsuite")
    assert [s.get("name") for s in suites] == list(expected)
    # Gradescope
    with open(outputs["g.json"], encoding="utf-8") as handle:
        results = json.load(handle)
    assert results["score"] == counted + 1
    by_question = {}
    for test in results["tests"]:
        number = test["name"].split(" ", 1)[0]
        by_question.setdefault(number, [0.0, 0.0])
        by_question[number][0] += test["score"]
        by_question[number][1] += test["max_score"]
    assert list(by_question) == list(expected)
    for number, points in expected.items():
        assert by_question[number][0] == pytest.approx(points, abs=1e-4)
        assert by_question[number][1] == pytest.approx(0 if number == "q4" else points, abs=1e-4)
    # HTML
    with open(outputs["r.html"], encoding="utf-8") as handle:
        page = handle.read()
    assert f"rlgrade: {counted + 1} / {counted}" in page
    assert "q5: Q-Learning (5/5)" in page and "q4: Prioritized Sweeping Value Iteration" in page


def test_list_and_about_speak_the_courses_numbers(cli):
    listing = cli("--course", "classic-2025", "--list")
    assert listing.returncode == 0
    lines = listing.stdout.splitlines()
    assert lines[3].split()[:3] == ["q4", "1", "point"] and lines[3].endswith("(extra credit)")
    assert lines[4].split()[:2] == ["q5", "5"] and "Q-Learning" in lines[4]
    about = cli("--course", "classic-2025", "--about", "q5")
    assert about.returncode == 0
    assert about.stdout.startswith("q5: Q-Learning (5 points)")
    assert "python autograder.py -q q5" in about.stdout  # our q6, renumbered
    assert "python autograder.py -q q6" not in about.stdout
    assert "(getAction is q6, but write it now" in about.stdout.replace("`", "")


def test_writeups_scale_their_stated_points_to_the_course():
    from autograder import writeup

    found = writeup.load(TEST_DIR, "q6")
    shown = writeup.to_terminal(writeup.relabel(found, "q5", "Q-Learning", 3.0, {"q6": "q5"}))
    assert "Each test is worth 0.5 points of the 3." in " ".join(shown.split())


# -- visibility --------------------------------------------------------------------------
def test_hidden_tests_carry_the_chosen_visibility_and_their_expected_values_wait(
    cli, tmp_path, vi_wrong_one_state
):
    path = write_course(
        tmp_path,
        visibility={"tests": "after_published", "hidden_tests": "after_due_date"},
        questions=[
            {
                "id": "Q1",
                "question": "q1",
                "points": 4,
                "visibility": {"hidden_tests": "hidden", "expected_after_due_date": True},
            },
            {"id": "Q2", "question": "q2"},
        ],
    )
    results_path = tmp_path / "results.json"
    json_path = tmp_path / "report.json"
    result = cli(
        "--course",
        path,
        "--student-dir",
        vi_wrong_one_state,
        "--hidden",
        "7",
        "-q",
        "Q1",
        "--gradescope",
        results_path,
        "--json",
        json_path,
        timeout=600,
    )
    assert result.returncode == 1, result.stdout[-2000:] + result.stderr
    with open(results_path, encoding="utf-8") as handle:
        tests = json.load(handle)["tests"]
    stored = [t for t in tests if "hidden-" not in t["name"]]
    hidden = [t for t in tests if "hidden-" in t["name"] and not t["number"].endswith("expected")]
    revealed = [t for t in tests if t["number"].endswith(".expected")]
    assert stored and hidden
    assert {t["visibility"] for t in stored} == {"after_published"}
    assert {t["visibility"] for t in hidden} == {"hidden"}
    failed = [t for t in hidden if t["status"] == "failed"]
    assert failed and len(revealed) == len(failed)
    for shown, full in zip(failed, revealed):
        assert "expected" not in shown["output"]  # never before the due date
        assert full["visibility"] == "after_due_date"
        assert "expected" in full["output"] and full["max_score"] == 0
    with open(json_path, encoding="utf-8") as handle:
        data = json.load(handle)
    seen = {t["id"]: t["visibility"] for t in data["questions"][0]["tests"]}
    assert {v for k, v in seen.items() if k.startswith("hidden-")} == {"hidden"}
    messages = [t["message"] for t in data["questions"][0]["tests"] if t["id"][:7] == "hidden-"]
    assert all("expected" not in message for message in messages)


# -- the leaderboard ---------------------------------------------------------------------
def test_the_crawlers_speed_is_the_graders_own_measurement():
    """An answer that claims a speed gains nothing: the measure comes from replaying the
    evaluation's actions on the grader's robot."""
    from autograder.kinds import crawler_live

    test = discovery.load_test(os.path.join(TEST_DIR, "q9", "02-live-forwards.json"))
    data = test.data
    gait = ["arm-up", "hand-down", "arm-down", "hand-up"]  # some legal moves
    actions = [gait[i % 4] for i in range(data["eval_actions"])]
    wanted, _ = crawler_live.replay_evaluation(data["environment"], actions, data["eval_actions"])

    class Session:
        hide_expected = False

        def run(self, test, payload):
            return {"actions": actions, "training_bad": [], "velocity": 99.0, "speed": 99.0}

    outcome = crawler_live.grade(test, Session())
    assert outcome.details["measures"] == {"crawler_speed": pytest.approx(wanted)}
    assert wanted != 99.0


def crawler_course(folder) -> str:
    return write_course(
        folder,
        title="Crawling",
        questions=[{"id": "crawl", "question": "q9", "points": 3}],
        leaderboard=[
            {"name": "Crawler speed", "measure": "crawler_speed"},
            {"name": "Backwards", "measure": "crawler_speed_backwards"},
        ],
    )


def test_the_leaderboard_reaches_results_json_and_the_csv(cli, tmp_path, monkeypatch):
    path = crawler_course(tmp_path)
    results_path, json_path = tmp_path / "results.json", tmp_path / "report.json"
    result = cli(
        "--course",
        path,
        "--student-dir",
        os.path.join(ROOT, "reference"),
        "--gradescope",
        results_path,
        "--json",
        json_path,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr
    with open(results_path, encoding="utf-8") as handle:
        board = json.load(handle)["leaderboard"]
    assert [entry["name"] for entry in board] == ["Crawler speed", "Backwards"]
    assert all("order" not in entry for entry in board)  # higher is better: the default
    assert board[0]["value"] > 1.0 and board[1]["value"] > 1.0
    with open(json_path, encoding="utf-8") as handle:
        assert json.load(handle)["leaderboard"] == board
    # The gradebook: a column per leaderboard entry, after the total (the grading
    # process batch starts gives the report just written).
    from autograder.instructor import batch

    with open(json_path, encoding="utf-8") as handle:
        graded = json.load(handle)
    calls = []

    def grade_folder(project, folder, extra=(), timeout=900):
        calls.append(list(extra))
        return graded

    monkeypatch.setattr(batch, "grade_folder", grade_folder)
    submissions = tmp_path / "subs"
    shutil.copytree(os.path.join(ROOT, "reference"), submissions / "ref")
    gradebook = tmp_path / "grades.csv"
    assert batch.batch(str(submissions), str(gradebook), course_file=path) == 0
    assert calls == [["--course", path]]
    with open(gradebook, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == [
        "submission",
        "crawl",
        "total",
        "Crawler speed",
        "Backwards",
        "duration_s",
        "status",
    ]
    assert float(rows[0]["Crawler speed"]) == pytest.approx(board[0]["value"], abs=1e-4)
    assert float(rows[0]["crawl"]) == 3


def test_the_gradescope_package_carries_the_course_file(cli, tmp_path):
    archive = tmp_path / "autograder.zip"
    result = cli("gradescope", archive, "--course", "classic-2025", module="autograder")
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(archive) as package:
        with package.open("course.json") as handle:
            assert json.load(handle)["questions"][4]["id"] == "q5"


def test_the_worked_example_of_the_instructors_guide_checks(tmp_path):
    """docs/instructors.md's example course file is valid against the tests present."""
    with open(os.path.join(ROOT, "docs", "instructors.md"), encoding="utf-8") as handle:
        guide = handle.read()
    example = guide.split("A worked example", 1)[1].split("```json\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "course.json"
    path.write_text(example, encoding="utf-8")
    found = course.load(str(path))
    found.check(TEST_DIR)
    assert [entry.id for entry in found.entries][:4] == ["q1", "q2", "q3", "q4"]
    assert found.known_entry("q4").extra_credit
    assert [board.measure for board in found.leaderboard] == ["crawler_speed"]
