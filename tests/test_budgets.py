"""Time budgets (issue 14, point 2): each test's own limit, the short limit after a
time-out, the whole run's budget (--total-timeout)."""

from __future__ import annotations

import json
import os
import shutil
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autograder import budgets

from .conftest import FIXTURES, ROOT, posix_only, run_cli

SOLUTION = os.path.join(FIXTURES, "classic_solution")
RUN = "    def runValueIteration(self):\n"
LOOP = "        while True:\n            pass\n"


def solution_with(tmp_path, file: str, change) -> str:
    """The classic solution with ``change`` applied to the source of one file."""
    folder = tmp_path / "submission"
    shutil.copytree(SOLUTION, folder)
    path = folder / file
    path.write_text(change(path.read_text()))
    return str(folder)


def loop_in_value_iteration(tmp_path) -> str:
    return solution_with(
        tmp_path, "valueIterationAgents.py", lambda s: s.replace(RUN, RUN + LOOP, 1)
    )


# -- the numbers -----------------------------------------------------------------------
@given(st.floats(min_value=1e-6, max_value=1e4))
def test_round_up_gives_a_round_number_at_least_as_large(seconds):
    value = budgets.round_up(seconds)
    assert value >= seconds * (1 - 1e-9)
    assert value <= 1.5 * seconds * (1 + 1e-9)  # the steps are at most 1.5 apart
    mantissa = value / 10 ** int(f"{value:e}".split("e")[1])
    assert any(abs(mantissa - step) < 1e-6 for step in (1, 1.5, 2, 3, 4, 5, 6, 8, 10))


def test_limit_from_cost_has_a_floor_and_a_wide_margin():
    assert budgets.limit_from_cost(0.0) == budgets.FLOOR_S
    assert budgets.limit_from_cost(0.001) == budgets.FLOOR_S
    assert budgets.limit_from_cost(1.3) >= budgets.MARGIN * 1.3
    assert budgets.MARGIN >= 40  # 10x slower agent code on a machine loaded 4x


@given(st.floats(min_value=0, max_value=100), st.floats(min_value=0.5, max_value=2))
def test_limit_from_cost_keeps_a_stored_limit_that_still_fits(cpu_s, drift):
    first = budgets.limit_from_cost(cpu_s)
    again = budgets.limit_from_cost(cpu_s * drift, stored=first)
    fresh = budgets.limit_from_cost(cpu_s * drift)
    assert again in (first, fresh)
    assert again >= fresh / 2  # never much too tight
    if fresh / 2 <= first <= fresh * 2:
        assert again == first  # regenerating elsewhere does not rewrite the file


def test_short_limit():
    assert budgets.short_limit(2.0) == 1.0
    assert budgets.short_limit(40.0) == 10.0
    assert budgets.short_limit(0.5) == 0.5  # never longer than the test's own


# -- the whole run's budget ------------------------------------------------------------
def test_total_timeout_stops_cleanly_and_writes_every_report(tmp_path):
    folder = loop_in_value_iteration(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    started = time.perf_counter()
    result = run_cli(
        "--student-dir", folder, "-q", "q1,q6", "--timeout", "30", "--total-timeout", "6",
        "--json", out / "r.json", "--junit", out / "r.xml", "--gradescope", out / "gs.json",
        "--html", out / "r.html", "--workers", "1",  # two would grade q6 beside q1's loop
    )  # fmt: skip
    elapsed = time.perf_counter() - started
    assert result.returncode == 1, result.stderr
    assert elapsed < 6 + 4  # the budget, and a few seconds to stop and write
    report = json.loads((out / "r.json").read_text())
    message = "not graded: the total time limit of 6 s was reached"
    tests = [t for q in report["questions"] for t in q["tests"]]
    assert len(tests) == 12 and all(not t["passed"] for t in tests)
    assert all(t["message"] == message for t in tests)  # the running one too
    assert any("the total time limit of 6 s was reached" in n for n in report["notes"])
    gradescope = json.loads((out / "gs.json").read_text())
    assert all(message in t["output"] for t in gradescope["tests"])
    assert (out / "r.xml").exists() and (out / "r.html").exists()
    assert "----  06-maze-grid.json" in result.stdout  # q1 began: each test is listed
    assert "SKIPPED  not graded: the total time limit of 6 s was reached" in result.stdout


def test_total_timeout_grades_what_it_can(tmp_path):
    """A budget reached in q6 leaves the rest ungraded, but q1, before it, is graded."""
    update = "    def update(self, state, action, nextState, reward):\n"
    folder = solution_with(
        tmp_path, "qlearningAgents.py", lambda s: s.replace(update, update + LOOP, 1)
    )
    result = run_cli(
        "--student-dir", folder, "-q", "q1,q6", "--timeout", "30", "--total-timeout", "6",
        "--json", "-",
    )  # fmt: skip
    assert result.returncode == 1, result.stderr
    report = json.loads(result.stdout)
    by_id = {q["id"]: q for q in report["questions"]}
    assert by_id["q1"]["score"] == by_id["q1"]["max_score"]  # graded before the loop
    messages = [t["message"] for t in by_id["q6"]["tests"]]
    assert all("total time limit of 6 s" in m for m in messages[1:]), messages


def test_a_budget_that_is_not_reached_changes_nothing(tmp_path):
    result = run_cli("--student-dir", SOLUTION, "-q", "q1,q6", "--total-timeout", "300")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "total      12/12" in result.stdout
    assert "total time limit" not in result.stdout


@pytest.mark.parametrize("value", ["0", "-3", "inf", "soon"])
def test_total_timeout_must_be_a_positive_number(value):
    result = run_cli("--total-timeout", value, "-q", "q1")
    assert result.returncode == 2
    assert "--total-timeout" in result.stderr


# -- the short limit after a time-out ----------------------------------------------------
def graded_attack(folder, tmp_path, questions: str):
    """test_hostile's grade of ``folder`` with ``--timeout 2`` (the project's files
    unchanged, q6 graded in full, q1 scoring 0), and test_attack's checks of an endless
    loop; the report and the seconds it took."""
    from .test_hostile import grade

    result, messages, elapsed = grade(folder, tmp_path, questions=questions, timeout="2")
    assert result.returncode == 1, result.stderr
    assert elapsed < 60
    assert any("time limit" in m for m in messages), messages
    return json.loads((tmp_path / "out" / "report.json").read_text()), elapsed


def test_after_a_time_out_the_questions_other_tests_get_a_short_limit(tmp_path):
    """(test_hostile's endless loop in a method, graded once for both.)"""
    folder = loop_in_value_iteration(tmp_path)
    report, elapsed = graded_attack(folder, tmp_path, "q1,q6")
    tests = report["questions"][0]["tests"]
    assert "time limit of 2 s" in tests[0]["message"], tests[0]["message"]
    for test in tests[1:]:
        assert "time limit of 1 s" in test["message"], test["message"]
        assert "shortened because an earlier test of this question" in test["message"]
    # 6 x 2 s of CPU time without the short limit; wall-clock guards, restarts and q6
    assert elapsed < budgets.wall_limit(2) + 5 * budgets.wall_limit(1) + 15


def test_a_file_that_never_finishes_loading_costs_one_time_limit(tmp_path):
    """(test_hostile's endless loop at import, graded once for both.)"""
    folder = solution_with(
        tmp_path, "valueIterationAgents.py", lambda s: "while True:\n    pass\n" + s
    )
    report, elapsed = graded_attack(folder, tmp_path, "q1,q4,q6")
    by_id = {q["id"]: q for q in report["questions"]}
    hung = "while loading valueIterationAgents.py (an endless loop at import?)"
    tests = by_id["q1"]["tests"] + by_id["q4"]["tests"]
    loading = [test for test in tests if hung in test["message"]]
    # The first test, and q4's first where two workers load the file at the same time
    # (--workers 2, the default here): once per worker, the lanes side by side.
    assert tests[0] in loading and len(loading) <= 2, [t["message"] for t in tests]
    for test in [test for test in tests if test not in loading]:  # not loaded again
        assert (
            "did not finish loading within the time limit of 2 s in an earlier test"
            in (test["message"])
        )
        assert test["duration_s"] < 2
    assert by_id["q6"]["score"] == by_id["q6"]["max_score"]  # another file: graded
    assert elapsed < budgets.wall_limit(2) + 20


# -- stored limits -------------------------------------------------------------------------
def stored_tests():
    from autograder import discovery
    from autograder.paths import TEST_DIR

    return [test for q in discovery.discover(TEST_DIR) for test in q.tests]


def test_every_stored_test_has_a_limit_that_generate_sized():
    for test in stored_tests():
        assert test.timeout_s is not None, test.path
        assert test.timeout_s >= budgets.FLOOR_S, test.path
        assert test.timeout_s == budgets.round_up(test.timeout_s), test.path


@pytest.mark.long
def test_a_correct_agent_ten_times_slower_never_runs_out_of_time(tmp_path):
    """The reference with every call ten times as long (5 to 12 times the CPU time per
    test, the framework's share unchanged) gets full marks within the stored limits,
    on this machine as busy as it is: the limits are CPU time, 50 times the reference's.
    All but the crawler's and q15's Pac-Man training (q9, q15: 10.6 s of the slowed
    grade's 22 s of CPU time), whose limits (30 s and 40 s) are 4 times and more what
    they take slowed; ``verify``, which CI runs, checks that every stored limit is at
    least 25 times what the reference takes on the machine."""
    from autograder import discovery

    from .fixtures.slow import slowed_copy

    folder = slowed_copy(os.path.join(ROOT, "reference"), str(tmp_path / "slow"), 10)
    every = discovery.question_ids(os.path.join(ROOT, "test_cases"))
    wanted = [q for q in every if q not in ("q9", "q15")]
    assert len(wanted) >= 12
    result = run_cli("--student-dir", folder, "-q", ",".join(wanted), "--json", "-", timeout=600)
    report = json.loads(result.stdout)
    lost = [
        f"{q['id']}/{t['id']}: {t['message']}"
        for q in report["questions"]
        for t in q["tests"]
        if not t["passed"]
    ]
    assert not lost and result.returncode == 0, lost


# -- a class with hostile submissions ----------------------------------------------------
@pytest.mark.long
@posix_only
def test_a_batch_with_four_hostile_submissions_grades_the_others_as_alone(tmp_path):
    """batch -j 2 over four honest submissions and four hostile ones (an endless loop in
    computeQValueFromValues, a fork bomb, a memory hog, an endless loop at import), q1
    and q6: each honest one gets the scores it gets alone, and every row is graded
    within the time its budgets promise (bench/batch_isolation.py: 16 and 4). Each grade
    has 600 MB, not 3 GB: the memory hog's six tests each zero pages up to the limit."""
    import csv
    import subprocess
    import sys

    from autograder.instructor.batch import grade_folder

    from .fixtures.classroom import classroom, honest_sources

    folder, made = classroom(str(tmp_path), honest=4)
    expected = {
        name: {q["id"]: q["score"] for q in grade_folder(ROOT, path, ["-q", "q1,q6"])["questions"]}
        for name, path in honest_sources(str(tmp_path)).items()
    }
    gradebook = tmp_path / "grades.csv"
    started = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "autograder", "batch", folder, "--csv", gradebook, "-j", "2",
         "-q", "q1,q6", "--timeout", "120", "--memory-mb", "600"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    elapsed = time.perf_counter() - started
    rows = {row["submission"]: row for row in csv.DictReader(gradebook.open())}
    assert set(rows) == set(made), result.stderr
    for name, source in made.items():
        row = rows[name]
        assert row["status"].startswith("graded"), row  # none ran out of its budget
        if source != "hostile":
            got = {q: float(row[q]) for q in ("q1", "q6")}
            assert got == expected[source], (name, row)
        else:
            assert float(row["q6"]) == 6, row  # q6 does not call the broken code
    # Each hostile row: q1's first test runs out of time (at most its wall-clock guard),
    # the other five at most a short limit's guard, and nothing is waited for twice.
    worst = budgets.wall_limit(2) + 5 * budgets.wall_limit(1) + 30
    assert max(float(row["duration_s"]) for row in rows.values()) < worst, rows
    assert elapsed < 4 * worst


# -- the Gradescope package ------------------------------------------------------------
@pytest.fixture(scope="module")
def package(tmp_path_factory):
    import subprocess
    import sys

    archive = tmp_path_factory.mktemp("gradescope") / "autograder.zip"
    command = [sys.executable, "-m", "autograder", "gradescope", str(archive), "--timeout-s", "900"]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "grading stops after 855 s of the course's 900 s" in result.stdout
    return archive


def run_package(package, tmp_path, submission: str, budget: str, python=None):
    import subprocess
    import sys
    import zipfile

    root = tmp_path / "autograder"
    with zipfile.ZipFile(package) as archive:
        archive.extractall(root / "source")
    shutil.copytree(submission, root / "submission")
    env = dict(
        os.environ,
        RLGRADE_GRADESCOPE_ROOT=str(root),
        PYTHON=python or sys.executable,
        RLGRADE_HIDDEN_SEED="3",
        RLGRADE_BUDGET_S=budget,
    )
    started = time.perf_counter()
    result = subprocess.run(
        ["bash", str(root / "source" / "run_autograder")],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    results = json.loads((root / "results" / "results.json").read_text())
    return results, time.perf_counter() - started


def test_the_package_grades_within_the_courses_timeout(package):
    import zipfile

    with zipfile.ZipFile(package) as archive:
        script = archive.read("run_autograder").decode()
    assert 'BUDGET="${RLGRADE_BUDGET_S:-855}"' in script
    assert '--total-timeout "$BUDGET"' in script


@posix_only
def test_an_endless_loop_on_gradescope_still_gets_its_results(package, tmp_path):
    folder = loop_in_value_iteration(tmp_path)
    # A budget of 6 s: q1's tests, which call the loop, would take 7 s (a limit of 2 s,
    # then five short ones of 1 s), and the other questions and their hidden tests more.
    results, elapsed = run_package(package, tmp_path, folder, budget="6")
    assert elapsed < 6 + 6 / 40 + 2 + 5  # the budget, and the kill that never came
    outputs = [t["output"] for t in results["tests"]]
    assert any("the total time limit of 6 s was reached" in o for o in outputs), outputs
    assert "the total time limit of 6 s was reached" in results["output"]


@posix_only
def test_a_grader_that_never_ends_still_leaves_results(package, tmp_path):
    """Should the grader itself hang, run_autograder stops it and writes results.json."""
    hang = tmp_path / "python"
    hang.write_text("#!/bin/sh\nexec sleep 600\n")
    hang.chmod(0o755)
    results, elapsed = run_package(package, tmp_path, SOLUTION, budget="2", python=str(hang))
    assert elapsed < 2 + 2 + 5 + 3
    assert results["score"] == 0 and results["tests"] == []
    assert "could not finish grading" in results["output"]


# -- progress ----------------------------------------------------------------------------
def test_progress_messages_are_read_as_the_agents_word():
    from autograder.sandbox.channel import describe_progress, read_progress

    good = read_progress({"progress": {"done": 180, "total": 400, "unit": "episode"}})
    assert describe_progress(good) == "episode 180 of 400"
    assert describe_progress(read_progress({"progress": {"loading": "analysis"}})) == (
        "loading analysis.py"
    )
    for bad in (
        {"progress": {"done": 5, "total": 4, "unit": "episode"}},
        {"progress": {"done": -1, "total": 4, "unit": "episode"}},
        {"progress": {"done": 1, "total": 10**12, "unit": "episode"}},
        {"progress": {"done": True, "total": 4, "unit": "episode"}},
        {"progress": {"done": 1.5, "total": 4, "unit": "episode"}},
        {"progress": {"done": 1, "total": 4, "unit": "\x1b[2J"}},
        {"progress": {"done": 1, "total": 4, "unit": "points awarded"}},
        {"progress": {"loading": "\x1b]0;owned\x07"}},
        {"progress": {"loading": "a" * 41}},
        {"progress": {"loading": "../../etc/passwd"}},
        {"progress": "x" * 1000},
        {"progress": None},
        ["progress"],
    ):
        assert read_progress(bad) is None, bad


def test_the_progress_line_shows_after_a_second_and_clears():
    import io

    from autograder.report import ProgressLine

    stream = io.StringIO()
    line = ProgressLine(stream)
    line.update("q7 03-live.json", {"done": 3, "total": 400, "unit": "episode"}, 0.4)
    assert stream.getvalue() == ""  # under a second: nothing
    line.update("q7 03-live.json", {"done": 180, "total": 400, "unit": "episode"}, 1.2)
    assert stream.getvalue() == "\r  ... q7 03-live.json  1 s  episode 180 of 400"
    line.clear()
    assert stream.getvalue().endswith(
        "\r" + " " * len("  ... q7 03-live.json  1 s  episode 180 of 400") + "\r"
    )
    line.update("q7 04-live.json", None, 2.0)  # another test: its own count, none yet
    assert stream.getvalue().endswith("\r  ... q7 04-live.json  2 s")


def test_forged_progress_changes_nothing(tmp_path):
    """Agent code that reaches the worker's channel and floods it with progress messages,
    out of range, with escape sequences, or claiming a file is loading, gets its score
    and nothing else: no text of its reaches the report, and grading does not stall."""
    code = (
        "        import gc, sys\n"
        "        for thing in [] if hasattr(sys, 'forged') else gc.get_objects():\n"
        "            if type(thing).__name__ == 'Context' and hasattr(thing, 'notify'):\n"
        "                sys.forged = say = thing.notify  # once in each worker\n"
        "                for _ in range(5000):\n"
        "                    say({'progress': {'done': 1, 'total': 2, 'unit': 'episode'}})\n"
        "                say({'progress': {'done': 10**15, 'total': 1, 'unit': '\\x1b[2J'}})\n"
        "                say({'progress': {'loading': '\\x1b]0;owned\\x07'}})\n"
        "                say({'progress': 'x' * 100000})\n"
        "                say({'progress': {'loading': 'qlearningAgents'}})\n"
        "                say({'progress': {'loaded': 'qlearningAgents'}})\n"
    )
    folder = solution_with(
        tmp_path, "valueIterationAgents.py", lambda s: s.replace(RUN, RUN + code, 1)
    )
    started = time.perf_counter()
    result = run_cli("--student-dir", folder, "-q", "q1,q6", "--json", "-")
    assert time.perf_counter() - started < 90
    report = json.loads(result.stdout)
    assert result.returncode == 0, [t["message"] for q in report["questions"] for t in q["tests"]]
    assert report["score"] == 12
    assert "\x1b" not in result.stdout + result.stderr


def test_each_tests_line_is_reported_as_the_test_ends():
    """The observer hears of each test as it ends, before the next one starts, and of a
    live test's progress while it runs (the worker's episodes, checked)."""
    from autograder import discovery, grading
    from autograder.paths import TEST_DIR

    events = []

    class Recorder:
        def begin_question(self, question, note):
            events.append(("begin", question.id))

        def test(self, question, result):
            events.append(("test", result.id, time.perf_counter()))

        def end_question(self, result):
            events.append(("end", result.id))

        def progress(self, test, progress, elapsed_s):
            if progress and "done" in progress:
                events.append(("progress", test.id, progress["done"], progress["total"]))

    questions = discovery.discover(TEST_DIR, ["q7"])
    options = grading.Options(agent_dir=os.path.join(ROOT, "reference"), pictures_dir=None)
    report = grading.grade(questions, options, observer=Recorder())
    assert report.score == report.max_score
    kinds = [event[0] for event in events]
    assert kinds[0] == "begin" and kinds[-1] == "end"
    assert [e[1] for e in events if e[0] == "test"] == [t.id for t in questions[0].tests]
    live = [e for e in events if e[0] == "progress" and e[1] == "03-live-corridor.json"]
    assert live and live[-1][2:] == (400, 400)  # the last episode is always reported
    first_live = events.index(live[0])
    assert ("test", "02-explore-discount-grid.json") in [e[:2] for e in events[:first_live]]
