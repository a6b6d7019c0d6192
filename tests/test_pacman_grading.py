"""Grading on Pac-Man (q15, q16): full marks for correct files, 0 for the stubs, clear
messages for agents that fail in the middle of a game, and the grader's own count of
the test games' wins."""

from __future__ import annotations

import copy
import json
import os

import pytest

from autograder import discovery, grading, kinds
from autograder.errors import GraderError
from environments.pacman import layout

from .conftest import FIXTURES, ROOT, loaded_by_a_grade, run_cli
from .test_answers import Canned

QUESTIONS = "q15,q16"


def report_of(done) -> dict:
    assert done.returncode in (0, 1), done.stderr
    return json.loads(done.stdout)


def scores(report) -> dict:
    return {q["id"]: (q["score"], q["max_score"]) for q in report["questions"]}


def test_a_classic_style_solution_gets_full_marks():
    folder = os.path.join(FIXTURES, "pacman_solution")
    report = report_of(run_cli("--student-dir", folder, "-q", QUESTIONS, "--json", "-"))
    assert scores(report) == {"q15": (1, 1), "q16": (3, 3)}


def test_the_stubs_get_nothing_and_are_told_what_to_write():
    report = report_of(run_cli("-q", QUESTIONS, "--json", "-"))
    assert scores(report) == {"q15": (0, 1), "q16": (0, 3)}
    messages = [t["message"] for q in report["questions"] for t in q["tests"]]
    assert all("not implemented" in m for m in messages)


def reference_with(tmp_path, old, new):
    """A student folder: the reference's qlearningAgents.py with one change."""
    folder = tmp_path / "changed"
    folder.mkdir()
    with open(os.path.join(ROOT, "reference", "qlearningAgents.py"), encoding="utf-8") as f:
        source = f.read()
    assert old in source
    (folder / "qlearningAgents.py").write_text(source.replace(old, new), encoding="utf-8")
    return folder


GET_ACTION = "        action = QLearningAgent.getAction(self, state)\n"
FINAL = "    def final(self, state):\n        PacmanQAgent.final(self, state)\n"


def test_an_endless_loop_in_training_ends_at_the_time_limit_and_nothing_else_is_lost(tmp_path):
    loop = GET_ACTION + "        while self.episodesSoFar == 2:\n            pass\n"
    folder = reference_with(tmp_path, GET_ACTION, loop)
    args = ("--student-dir", folder, "-q", QUESTIONS, "--timeout", "2", "--json", "-")
    report = report_of(run_cli(*args, timeout=180))
    q15, q16 = report["questions"]
    (live,) = q15["tests"]
    assert not live["passed"]
    assert "time limit" in live["message"]
    assert "a training game that never ends" in live["message"]
    replays = [t for t in q16["tests"] if "replay" in t["id"]]
    assert len(replays) == 2 and all(t["passed"] for t in replays)


def test_an_approximate_agent_that_does_not_learn_fails_the_live_test(tmp_path):
    """q16's live bar (20 of 100) sits below a correct agent's worst calibrated run (37)
    and far above an agent whose weights never move (at most 5 wins)."""
    learn = "            self.weights[feature] += self.alpha * difference * value\n"
    folder = reference_with(tmp_path, learn, "            pass\n")
    test = os.path.join(ROOT, "test_cases", "q16", "03-live-mediumGrid.json")
    report = report_of(run_cli("--student-dir", folder, "-t", test, "--json", "-"))
    (result,) = report["questions"][0]["tests"]
    assert not result["passed"], result["message"]
    assert "at least 20 are needed" in result["message"]


def test_an_agent_that_raises_in_final_is_told_where(tmp_path):
    folder = reference_with(
        tmp_path, FINAL, "    def final(self, state):\n        raise RuntimeError('no end')\n"
    )
    test = os.path.join(ROOT, "test_cases", "q16", "03-live-mediumGrid.json")
    report = report_of(run_cli("--student-dir", folder, "-t", test, "--json", "-"))
    message = report["questions"][0]["tests"][0]["message"]
    assert "RuntimeError: no end (while training game 1, at its end" in message
    assert "final" in message and "Score:" in message


def test_an_update_that_breaks_its_state_and_raises_is_told_where(tmp_path):
    """The replay's note of the failing update shows the board as the file records it,
    made when the error is told: agent code that broke the GameState it was given
    (then raised) gets its own error and the update named, not a dead worker."""
    update = "    def update(self, state, action, nextState, reward):\n"
    broken = update + (
        "        if self.weights:\n"
        "            state._agents = None\n"
        "            raise ValueError('broke it')\n"
    )
    folder = reference_with(tmp_path, update, broken)
    test = os.path.join(ROOT, "test_cases", "q16", "01-replay-smallGrid.json")
    report = report_of(run_cli("--student-dir", folder, "-t", test, "--json", "-"))
    message = report["questions"][0]["tests"][0]["message"]
    assert "ValueError: broke it (while calling update(state " in message, message
    assert "(update 2); state " in message and "%" in message  # the board's walls


def stored(question, name):
    (found,) = discovery.discover(os.path.join(ROOT, "test_cases"), [question])
    return next(t for t in found.tests if t.id == name)


@pytest.fixture(scope="module")
def reference_games():
    from autograder.instructor.reference import ReferenceRunner

    runner = ReferenceRunner(os.path.join(ROOT, "reference"))
    try:
        test = stored("q16", "03-live-mediumGrid.json")
        return test, runner("pacman_live")(kinds.get("pacman_live").payload(test.data))
    finally:
        runner.close()


def test_the_wins_are_the_graders_count_not_the_workers_word(reference_games):
    test, answer = reference_games
    assert grading.judge(test, Canned(answer)).passed
    # The moves of a Pac-Man who always stands still: the ghost gets him every time.
    from environments.pacman import learning

    class Stays:
        def getAction(self, state):
            return "Stop"

    board = layout.load_layout("mediumGrid")
    played = learning.train_and_test(Stays(), board, 0, 100, 0, test.data["test_seed"])
    still = {"games": [game["actions"] for game in played["tests"]]}
    outcome = grading.judge(test, Canned(still))
    assert not outcome.passed and "won 0 of the 100 test games" in outcome.message
    # A game cut short, an illegal move, a game too few.
    for games, words in (
        ([g[:-1] if i == 5 else g for i, g in enumerate(answer["games"])], "test game 6"),
        (["3" + g for g in answer["games"]], "North is not legal there"),
        (answer["games"][:-1], "lacks test game 100 (game 150)"),
    ):
        outcome = grading.judge(test, Canned({"games": games}))
        assert outcome.graded and not outcome.passed and words in outcome.message


def test_hidden_pacman_tests_are_made_and_passed_by_the_reference():
    reference = os.path.join(ROOT, "reference")
    report = report_of(
        run_cli(
            "--student-dir", reference, "-q", QUESTIONS, "--hidden", "3", "--json", "-", timeout=300
        )
    )
    assert scores(report) == {"q15": (1, 1), "q16": (3, 3)}
    ids = [t["id"] for q in report["questions"] for t in q["tests"]]
    assert sum(i.startswith("hidden-") for i in ids) == 4


def test_a_malformed_pacman_test_file_names_the_field():
    test = stored("q16", "01-replay-smallGrid.json")
    kind = kinds.get("pacman_replay")
    bad = copy.deepcopy(test.data)
    bad["states"][3]["agents"][0] = [0, 0, "North", 0]
    with pytest.raises(GraderError) as caught:
        kind.check(bad, "f.json")
    assert caught.value.field == "states[3].agents[0]" and "open cell" in str(caught.value)
    bad = copy.deepcopy(test.data)
    bad["transitions"][0][1] = "North"
    with pytest.raises(GraderError, match="not a legal action of Pac-Man"):
        kind.check(bad, "f.json")
    bad = copy.deepcopy(test.data)
    bad["environment"]["layout"] = ["%%%%", "%P x", "%%%%"]
    with pytest.raises(GraderError) as caught:
        kind.check(bad, "f.json")
    assert caught.value.field == "environment.layout" and "line 2, column 4" in str(caught.value)
    live = stored("q15", "01-smallGrid.json")
    bad = dict(live.data, min_wins=101)
    with pytest.raises(GraderError, match="101 wins asked of 100"):
        kinds.get("pacman_live").check(bad, "f.json")


def test_test_games_that_never_end_are_lost_and_said_so():
    import copy

    live = stored("q15", "01-smallGrid.json")
    data = dict(
        live.data,
        environment={"type": "pacman", "layout": ["%%%%%%%", "%P%. G%", "%%%%%%%"]},
        training=0,
        tests=2,
        min_wins=1,
        max_moves=30,
    )
    test = copy.copy(live)
    test.data = data
    outcome = grading.judge(test, Canned({"games": ["1" * 30, "1" * 30]}))
    assert not outcome.passed and "won 0 of the 2 test games on the test's board" in outcome.message
    assert "2 test games did not end within 30 moves (counted as lost)" in outcome.message


def test_a_passing_pacman_run_imports_no_matplotlib_and_no_tkinter():
    reference = os.path.join(ROOT, "reference")
    assert loaded_by_a_grade(reference, "q16", ("matplotlib", "tkinter")) == ([], 0)
