"""``python autograder.py`` from the outside: grades, messages, reports, exit codes."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from autograder import budgets

from .conftest import FIXTURES, ROOT

Q1 = os.path.join(ROOT, "test_cases", "q1")
ALL_QUESTIONS = [f"q{n}" for n in range(1, 17)]
CLASSIC = [f"q{n}" for n in range(1, 11)]  # what classic files cover
MODULE_OF = {
    "q1": "valueIterationAgents",
    "q4": "valueIterationAgents",
    "q5": "valueIterationAgents",
    "q12": "passiveAgents",
    "q13": "passiveAgents",
}


def report_of(result):
    assert result.stdout.strip(), result.stderr
    return json.loads(result.stdout)


def test_stubs_grade_to_zero_and_name_the_missing_method(cli):
    result = cli("--json", "-")
    assert result.returncode == 1, result.stderr
    report = report_of(result)
    assert report["schema"] == "rlgrade.report/1"
    assert report["score"] == 0 and report["max_score"] > 0
    for question in report["questions"]:
        for test in question["tests"]:
            assert not test["passed"]
            if question["id"] in ("q2", "q3", "q8", "q9", "q11", "q14", "q15", "q16"):
                # built on q1, q6 or q10
                assert test["message"].startswith("skipped: it builds on q")
                continue
            file = MODULE_OF.get(question["id"], "qlearningAgents") + ".py"
            assert test["message"].startswith("not implemented: ")
            assert "still calls util.raiseNotDefined()" in test["message"]
            assert f"{file}, line" in test["message"]
    q1 = report["questions"][0]["tests"][0]["message"]
    assert "ValueIterationAgent.runValueIteration" in q1


def test_reference_gets_full_marks(cli):
    result = cli("--student-dir", os.path.join(ROOT, "reference"), "--json", "-")
    assert result.returncode == 0, result.stderr
    report = report_of(result)
    assert report["score"] == report["max_score"] == 55
    assert [q["id"] for q in report["questions"]] == ALL_QUESTIONS
    tests = [t for q in report["questions"] for t in q["tests"]]
    assert all(t["passed"] and t["score"] == t["max_score"] > 0 for t in tests)
    assert {"id", "title", "score", "max_score", "tests"} <= set(report["questions"][0])
    assert {"id", "passed", "score", "max_score", "message", "duration_s"} <= set(
        report["questions"][0]["tests"][0]
    )
    # What test_crawler and test_passive would grade the reference again for:
    by_id = {q["id"]: q for q in report["questions"]}
    assert by_id["q9"]["score"] == 3  # the crawler's questions
    for qid in ("q11", "q12", "q13", "q14"):  # the passive ones
        assert by_id[qid]["score"] == by_id[qid]["max_score"] > 0


def test_classic_solved_files_get_full_marks(cli):
    result = cli(
        "--student-dir",
        os.path.join(FIXTURES, "classic_solution"),
        "--json",
        "-",
        "-q",
        ",".join(CLASSIC),
    )
    assert result.returncode == 0, result.stderr
    assert report_of(result)["score"] == 41


def test_an_agent_wrong_at_one_state_is_told_where(cli, vi_wrong_one_state):
    result = cli("--student-dir", vi_wrong_one_state, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    tests = report_of(result)["questions"][0]["tests"]
    first = tests[0]  # the column 10 / _ / S / _ / -10: (0, 0) is the -10 exit
    assert not first["passed"]
    assert first["message"].startswith("after 1 iteration: V((0, 0)): expected -10, got 0")
    # Every grid but the vertical bridge (whose (0, 0) is a wall) catches it.
    assert [t["id"] for t in tests if t["passed"]] == ["03-vertical-bridge.json"]


def test_in_place_updates_are_caught(cli, vi_in_place):
    result = cli("--student-dir", vi_in_place, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    report = report_of(result)
    assert report["score"] < report["max_score"]
    messages = [t["message"] for t in report["questions"][0]["tests"] if not t["passed"]]
    assert any("after 2 iterations" in m or "after 1 iteration:" in m for m in messages)


def test_text_report_shows_pass_fail_and_total(cli):
    result = cli("--student-dir", os.path.join(ROOT, "reference"), "-q", "q1")
    assert result.returncode == 0
    assert "Question q1: Value iteration" in result.stdout
    assert result.stdout.count("PASS") == 6
    assert "total" in result.stdout and "6/6" in result.stdout
    assert "\033[" not in result.stdout  # no colour when not on a terminal


def student_folder(tmp_path, source: str | None):
    folder = tmp_path / "submission"
    folder.mkdir()
    if source is not None:
        (folder / "valueIterationAgents.py").write_text(source)
    return folder


def test_a_syntax_error_fails_the_question_with_file_and_line(cli, tmp_path):
    folder = student_folder(tmp_path, "import util\n\nclass ValueIterationAgent(:\n    pass\n")
    result = cli("--student-dir", folder, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    for test in report_of(result)["questions"][0]["tests"]:
        assert "valueIterationAgents.py, line 3: SyntaxError" in test["message"]


def test_a_missing_class_is_named(cli, tmp_path):
    folder = student_folder(tmp_path, "import util\n\nclass SomethingElse:\n    pass\n")
    result = cli("--student-dir", folder, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    message = report_of(result)["questions"][0]["tests"][0]["message"]
    assert "defines no class ValueIterationAgent" in message


def test_a_missing_file_says_file_not_found(cli, tmp_path):
    folder = student_folder(tmp_path, None)
    result = cli("--student-dir", folder, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    message = report_of(result)["questions"][0]["tests"][0]["message"]
    assert "file not found" in message and "valueIterationAgents.py" in message


def test_questions_whose_file_is_missing_fail_and_the_others_are_graded(cli, tmp_path):
    source = open(
        os.path.join(FIXTURES, "classic_solution", "valueIterationAgents.py"), encoding="utf-8"
    ).read()
    folder = student_folder(tmp_path, source)  # no qlearningAgents.py
    result = cli("--student-dir", folder, "--json", "-")
    assert result.returncode == 1
    by_id = {q["id"]: q for q in report_of(result)["questions"]}
    for qid in ("q1", "q4", "q5"):
        assert by_id[qid]["score"] == by_id[qid]["max_score"]
    for qid, file in (
        ("q6", "qlearningAgents"),
        ("q7", "qlearningAgents"),
        ("q10", "qlearningAgents"),
        ("q2", "analysis"),
        ("q3", "analysis"),
    ):
        assert by_id[qid]["score"] == 0
        for test in by_id[qid]["tests"]:
            assert test["message"] == f"file not found: submission/{file}.py"
    for qid in ("q8", "q9", "q14"):
        assert by_id[qid]["tests"][0]["message"].startswith("skipped: it builds on q6")


def test_an_exception_in_student_code_shows_the_student_frames(cli, tmp_path):
    source = open(
        os.path.join(FIXTURES, "classic_solution", "valueIterationAgents.py"), encoding="utf-8"
    ).read()
    source = source.replace("        total = 0\n", "        total = 0\n        1 / 0\n")
    folder = student_folder(tmp_path, source)
    result = cli("--student-dir", folder, "-q", "q1", "--json", "-")
    message = report_of(result)["questions"][0]["tests"][0]["message"]
    assert message.startswith("ZeroDivisionError: division by zero")
    assert "valueIterationAgents.py, line" in message and "in computeQValueFromValues" in message
    assert "autograder" not in message  # the framework's own frames are trimmed


def test_a_missing_student_folder_is_an_error(cli, tmp_path):
    result = cli("--student-dir", tmp_path / "nowhere")
    assert result.returncode == 2
    assert "the student folder does not exist" in result.stderr
    assert "Traceback" not in result.stderr


def test_an_unknown_flag_prints_usage_and_questions(cli):
    result = cli("--frobnicate")
    assert result.returncode == 2
    assert "usage:" in result.stderr
    assert "questions: " + " ".join(ALL_QUESTIONS) in result.stderr


@pytest.mark.parametrize(
    "flag, value, says",
    [
        ("--timeout", "0", "must be a finite number of seconds above 0"),
        ("--timeout", "inf", "must be a finite number of seconds above 0"),
        ("--timeout", "soon", "'soon' is not a number of seconds"),
        ("--memory-mb", "10", "10 MB is too little for the worker to start"),
        ("--memory-mb", "1.5", "'1.5' is not a whole number of MB"),
        ("--output-chars", "-5", "cannot be negative"),
    ],
)
def test_a_limit_that_cannot_work_is_refused(cli, flag, value, says):
    result = cli(flag, value)
    assert result.returncode == 2
    assert f"argument {flag}: " in result.stderr and says in result.stderr
    assert "Traceback" not in result.stderr


def test_no_memory_limit_when_asked_for_none(cli):
    result = cli("--student-dir", "reference", "-q", "q1", "--memory-mb", "0", "--json", "-")
    assert result.returncode == 0
    assert json.loads(result.stdout)["notes"] == []


def test_an_unknown_question_lists_the_questions(cli):
    result = cli("-q", "q99")
    assert result.returncode == 2
    assert "unknown question q99" in result.stderr and "q1" in result.stderr


@pytest.mark.parametrize(
    "args, says",
    [
        (["-q", ""], "-q names no question; the questions are q1, q2"),
        (["-q", " , "], "-q names no question; the questions are q1, q2"),
        (["--about", ""], "no question ''; the questions: q1"),
        (["--student-dir", "README.md"], "README.md: --student-dir names a file"),
        (["--list", "--about", "q1"], "--list and --about: give one of them"),
    ],
)
def test_an_empty_selection_or_a_file_for_a_folder_is_refused(cli, args, says):
    result = cli(*args)
    assert result.returncode == 2, result.stdout
    assert says in result.stderr and "Grading" not in result.stdout


def test_about_takes_a_question_in_any_case(cli):
    result = cli("--about", "Q6")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("q6: Q-learning")


def test_list(cli):
    result = cli("--list")
    assert result.returncode == 0
    assert "q1" in result.stdout and "Value iteration" in result.stdout


def test_one_test_file_from_anywhere(cli, tmp_path):
    copy = tmp_path / "mine.json"
    shutil.copy(os.path.join(Q1, "05-book-grid.json"), copy)
    result = cli(
        "-t", copy, "--student-dir", os.path.join(ROOT, "reference"), "--json", "-", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    report = report_of(result)
    assert report["score"] == report["max_score"] == 1


def write_question(folder, tests: dict):
    q = folder / "qa"
    q.mkdir(parents=True)
    (q / "question.json").write_text(
        json.dumps({"schema": "rlgrade.question/1", "title": "A", "points": 1})
    )
    for name, text in tests.items():
        (q / name).write_text(text if isinstance(text, str) else json.dumps(text))
    return folder


def book_test():
    with open(os.path.join(Q1, "05-book-grid.json"), encoding="utf-8") as handle:
        return json.load(handle)


def mutated(change):
    data = book_test()
    change(data)
    return data


@pytest.mark.parametrize(
    "content, fragments",
    [
        ('{"schema": "rlgrade.test/1",\n "kind": }', ["t.json", "not valid JSON", "line 2"]),
        (mutated(lambda d: d.pop("agent")), ["t.json", "field agent", "required"]),
        (
            mutated(lambda d: d["agent"].update(discount="high")),
            ["field agent.discount", "expected number"],
        ),
        (mutated(lambda d: d.update(kind="telepathy")), ["field kind", "telepathy"]),
        (
            mutated(lambda d: d["environment"].update(grid=["S _", "_"])),
            ["field environment.grid", "ragged rows"],
        ),
        (
            mutated(lambda d: d["checkpoints"][3]["values"][0].update(state=[9, 9])),
            ["field checkpoints[3].values[0].state", "not a state"],
        ),
        (
            mutated(lambda d: d["checkpoints"][0].update(iterations=-1)),
            ["field checkpoints[0].iterations", "minimum"],
        ),
    ],
)
def test_a_malformed_test_file_names_the_file_and_the_field(cli, tmp_path, content, fragments):
    test_dir = write_question(tmp_path / "cases", {"t.json": content})
    result = cli("--test-dir", test_dir, "--student-dir", os.path.join(ROOT, "reference"))
    assert result.returncode == 2
    for fragment in fragments:
        assert fragment in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_a_malformed_question_file_is_named(cli, tmp_path):
    folder = tmp_path / "cases" / "qb"
    folder.mkdir(parents=True)
    (folder / "question.json").write_text('{"schema": "rlgrade.question/1", "title": "B"}')
    result = cli("--test-dir", tmp_path / "cases")
    assert result.returncode == 2
    assert "question.json: field points: is required but missing" in result.stderr


def test_an_endless_loop_times_out_and_grading_goes_on(cli, tmp_path):
    source = open(
        os.path.join(FIXTURES, "classic_solution", "valueIterationAgents.py"), encoding="utf-8"
    ).read()
    source = source.replace(
        "    def runValueIteration(self):\n",
        "    def runValueIteration(self):\n        while self.iterations == 3:\n            pass\n",
    )
    folder = student_folder(tmp_path, source)
    test_dir = write_question(tmp_path / "cases", {"a.json": book_test(), "b.json": book_test()})
    result = cli("--test-dir", test_dir, "--student-dir", folder, "--timeout", "1", "--json", "-")
    assert result.returncode == 1
    tests = report_of(result)["questions"][0]["tests"]
    assert [t["passed"] for t in tests] == [False, False]
    assert "time limit of 1 s" in tests[0]["message"]
    assert tests[0]["duration_s"] < budgets.wall_limit(1) + 2  # CPU time, or the clock's guard


def test_a_worker_that_exits_fails_the_test_and_grading_goes_on(cli, tmp_path):
    source = open(
        os.path.join(FIXTURES, "classic_solution", "valueIterationAgents.py"), encoding="utf-8"
    ).read()
    source = source.replace(
        "    def runValueIteration(self):\n",
        "    def runValueIteration(self):\n        import os\n"
        "        if self.iterations == 5:\n            os._exit(3)\n",
    )
    folder = student_folder(tmp_path, source)
    test_dir = write_question(tmp_path / "cases", {"a.json": book_test()})
    (test_dir / "qa" / "b.json").write_text(
        json.dumps(mutated(lambda d: d.update(checkpoints=d["checkpoints"][:2])))
    )
    result = cli("--test-dir", test_dir, "--student-dir", folder, "--json", "-")
    tests = report_of(result)["questions"][0]["tests"]
    assert not tests[0]["passed"] and "exit code 3" in tests[0]["message"]
    assert tests[1]["passed"]


def test_sys_exit_in_agent_code_is_reported(cli, tmp_path):
    source = "import sys\nsys.exit(0)\n"
    folder = student_folder(tmp_path, source)
    result = cli("--student-dir", folder, "-q", "q1", "--json", "-")
    assert result.returncode == 1
    assert "sys.exit(0)" in report_of(result)["questions"][0]["tests"][0]["message"]


def test_help_does_not_import_heavy_modules():
    import subprocess
    import sys

    code = (
        "import sys, runpy; sys.argv = ['autograder.py', '--help']\n"
        "try:\n    runpy.run_path('autograder.py', run_name='__main__')\n"
        "except SystemExit:\n    pass\n"
        "heavy = [m for m in ('numpy', 'matplotlib', 'pymunk') if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert "HEAVY []" in result.stdout
