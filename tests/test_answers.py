"""The worker's answer is the agent's word: every kind checks it item by item, one place
checks its shape, and no answer of any shape makes the grader raise. A failure of the
grader's own code is a test not graded (exit code 2), with every report written."""

from __future__ import annotations

import contextlib
import functools
import json
import os
import pickle

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autograder import discovery, grading, kinds
from autograder.results import Outcome

from .conftest import ROOT

TEST_DIR = os.path.join(ROOT, "test_cases")


def copied(document):
    """A deep copy of a JSON document (lists, dicts, numbers, strings), made by pickle:
    the same as ``copy.deepcopy`` for these types and many times faster on the large
    answers (a crawler recording's has some 15,000 leaves)."""
    return pickle.loads(pickle.dumps(document, pickle.HIGHEST_PROTOCOL))


class Canned(grading.Session):
    """A session whose worker answers ``answer`` (no process is started): a copy of it,
    unless ``copy`` is false (the caller then checks that grading left it as it was)."""

    def __init__(self, answer, response=None, copy=True):
        self.options = grading.Options(agent_dir=ROOT)
        self.current = None
        self.output = ""
        self.response = response if response is not None else {"ok": True, "result": answer}
        self.copy = copy

    def run(self, test, payload):
        self.current = test
        return self.accept(test, copied(self.response) if self.copy else self.response)


@functools.lru_cache(maxsize=1)
def one_test_per_kind():
    chosen = {}
    for folder in discovery.question_folders(TEST_DIR):
        for test in discovery.load_question(folder).tests:
            chosen.setdefault(test.kind, test)
    assert set(chosen) == set(kinds.KINDS)
    return chosen


@pytest.fixture(scope="module")
def reference_answers():
    """The reference's answer to one stored test of every kind."""
    from autograder.instructor.reference import ReferenceRunner

    runner = ReferenceRunner(os.path.join(ROOT, "reference"))
    try:
        return {
            kind: (test, runner(kind)(kinds.get(kind).payload(test.data)))
            for kind, test in one_test_per_kind().items()
        }
    finally:
        runner.close()


def judged(test, answer=None, response=None, copy=True) -> Outcome:
    outcome = grading.judge(test, Canned(answer, response, copy))
    assert outcome.graded, f"{test.kind}: the grader failed on an answer: {outcome.message}"
    return outcome


def list_paths(value, path=()):
    """The paths of every list in ``value`` (a JSON document)."""
    if isinstance(value, list):
        yield path
        items = enumerate(value)
    elif isinstance(value, dict):
        items = value.items()
    else:
        return
    for key, item in items:
        yield from list_paths(item, (*path, key))


def leaf_paths(value, path=()):
    if isinstance(value, list):
        items = enumerate(value)
    elif isinstance(value, dict):
        items = value.items()
    else:
        yield path
        return
    for key, item in items:
        yield from leaf_paths(item, (*path, key))


def at(document, path):
    for key in path:
        document = document[key]
    return document


@contextlib.contextmanager
def replaced(document, path, value):
    """``document`` with the item at ``path`` (not the top) replaced by ``value``, put back
    afterwards (a copy of a large answer costs more than judging it)."""
    parent = at(document, path[:-1])
    kept = parent[path[-1]]
    parent[path[-1]] = value
    try:
        yield document
    finally:
        parent[path[-1]] = kept


@contextlib.contextmanager
def without(items: list, position: int):
    """``items`` without its item at ``position`` (0 or -1), put back afterwards."""
    kept = items.pop(position)
    try:
        yield
    finally:
        items.insert(position if position >= 0 else len(items), kept)


def test_the_reference_answers_pass(reference_answers):
    for kind, (test, answer) in reference_answers.items():
        assert judged(test, answer).passed, kind


@pytest.mark.long
def test_an_answer_without_an_expected_item_fails_naming_it(reference_answers):
    """Drop the first or the last item of any list of the answer: the test fails (a
    missing weight reads as 0, which may be right), and the grader never raises."""
    checked = 0
    for kind, (test, answer) in reference_answers.items():
        before = pickle.dumps(answer)
        paths = list(list_paths(answer))
        for path in paths[:: max(1, len(paths) // 40)]:
            for position in (0, -1):
                items = at(answer, path)
                if not items:
                    continue
                with without(items, position):
                    outcome = judged(test, answer, copy=False)
                if "weights" not in path:
                    assert not outcome.passed, (kind, path, position)
                    checked += 1
        assert pickle.dumps(answer) == before, f"{kind}: grading or the test changed the answer"
    assert checked > 100


def test_missing_items_are_named_never_their_expected_values(reference_answers):
    test, answer = reference_answers["value_iteration"]
    fewer = {"checkpoints": answer["checkpoints"][:-1]}
    last = len(answer["checkpoints"])
    message = judged(test, fewer).message
    assert message.startswith(f"your agent's answer lacks checkpoint {last} (after ")
    one_less = copied(answer)
    values = one_less["checkpoints"][-1]["values"]
    position = next(i for i, (_, v) in enumerate(values) if v > 0.1)
    state, value = values.pop(position)
    message = judged(test, one_less).message
    assert message.endswith(f"V({tuple(state)}) is missing from your agent's answer")
    assert f"{value:.4}" not in message
    test, answer = reference_answers["epsilon_greedy"]
    message = judged(test, {**answer, "counts": answer["counts"][1:]}).message
    assert message.startswith("your agent's answer lacks the count of getAction's choices at")
    test, answer = reference_answers["q_learning_live"]
    message = judged(test, {"rollouts": answer["rollouts"][:2]}).message
    assert message == "your agent's answer lacks rollout 3 (greedy walk 3)"


BAD_LEAVES = (None, "x", [], {}, float("nan"), float("inf"), True, 10**30, -1, [[0, 0]])


@pytest.mark.long
def test_any_value_anywhere_in_an_answer_never_makes_the_grader_raise(reference_answers):
    for test, answer in reference_answers.values():
        before = pickle.dumps(answer)
        leaves = list(leaf_paths(answer))
        for index, path in enumerate(leaves[:: max(1, len(leaves) // 25)]):
            for bad in BAD_LEAVES[index % 3 :: 3]:
                if path:
                    with replaced(answer, path, bad):
                        judged(test, answer, copy=False)
                else:
                    judged(test, bad)
        assert pickle.dumps(answer) == before, f"{test.kind}: grading or the test changed it"


def test_extra_items_never_make_the_grader_raise_nor_pass_a_wrong_answer(reference_answers):
    for test, answer in reference_answers.values():
        for path in list(list_paths(answer))[:30]:
            mutated = copied(answer)
            items = at(mutated, path)
            items.extend(copied(items[:3]) + [None, "junk", {"__type__": "x"}])
            judged(test, mutated)
    test, answer = reference_answers["value_iteration"]
    longer = {"checkpoints": answer["checkpoints"] + answer["checkpoints"][:1]}
    assert "checkpoints where the test asks for" in judged(test, longer).message


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=True)
    | st.text(max_size=5)
    | st.sampled_from(["north", "exit", "TERMINAL_STATE", "NOT POSSIBLE"]),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(
            st.sampled_from(["checkpoints", "values", "qvalues", "policy", "greedy", "counts"])
            | st.sampled_from(["rollouts", "actions", "training_bad", "answer", "shape", "model"])
            | st.text(max_size=3),
            inner,
            max_size=4,
        )
    ),
    max_leaves=12,
)


@given(answer=json_values, response_extra=st.dictionaries(st.text(max_size=6), json_values))
def test_no_answer_of_any_shape_makes_the_grader_raise(answer, response_extra):
    tests = one_test_per_kind()
    for test in tests.values():
        outcome = judged(test, answer)
        assert not outcome.passed or answer == {"answer": "NOT POSSIBLE"}
        judged(test, response={"ok": True, "result": answer, **response_extra})
        judged(test, response={"ok": False, "error": answer, "output": response_extra})
        judged(test, response=answer)


def test_an_agent_error_is_a_failure_with_a_bounded_message():
    test = one_test_per_kind()["value_iteration"]
    error = {"class": "exception", "message": "Boom: " + "x" * 100_000, "traceback": "  f" * 9}
    outcome = judged(test, response={"ok": False, "error": error, "output": "y" * 10**6})
    assert not outcome.passed and outcome.message.startswith("Boom: xxx")
    assert len(outcome.message) < 5000 and len(outcome.output) < 10_000
    test = one_test_per_kind()["q_learning_replay"]
    error = {"class": "exception", "message": "KeyError: ((0, 0), 'north')"}
    assert "util.Counter() gives 0" in judged(test, response={"ok": False, "error": error}).message


def test_a_failure_of_the_graders_own_code_is_not_graded(monkeypatch):
    from autograder.kinds import value_iteration

    def broken(test, session):
        raise KeyError("the grader's own bug")

    monkeypatch.setattr(value_iteration, "grade", broken)
    test = one_test_per_kind()["value_iteration"]
    outcome = grading.judge(test, Canned({"checkpoints": []}))
    assert not outcome.graded and not outcome.passed
    assert outcome.message.startswith("not graded: the grader failed while judging this test")
    assert "KeyError" in outcome.message and "test_answers.py" in outcome.message
    worker_says = {"ok": False, "error": {"class": "framework", "message": "no kind x"}}
    outcome = grading.judge(one_test_per_kind()["td_learning"], Canned(None, worker_says))
    assert not outcome.graded and "no kind x" in outcome.message


def test_not_graded_is_exit_2_and_every_report_says_so(monkeypatch, tmp_path, capsys):
    """A grader error in one test: the other tests are graded, every report is written
    and marks that test not graded, and the exit code is 2."""
    from autograder import cli
    from autograder.kinds import value_iteration

    real = value_iteration.grade

    def broken_on_the_second(test, session):
        if test.id.startswith("02-"):
            raise ZeroDivisionError("the grader's own bug")
        return real(test, session)

    monkeypatch.setattr(value_iteration, "grade", broken_on_the_second)
    out = {name: tmp_path / name for name in ("r.json", "j.xml", "g.json", "p.html")}
    code = cli.main(
        [
            "--student-dir",
            os.path.join(ROOT, "reference"),
            "-q",
            "q1",
            "--no-pictures",
            "--no-color",
            "--json",
            str(out["r.json"]),
            "--junit",
            str(out["j.xml"]),
            "--gradescope",
            str(out["g.json"]),
            "--html",
            str(out["p.html"]),
        ]
    )
    text = capsys.readouterr()
    assert code == 2
    assert "NOT GRADED  02-tiny-column-noisy.json" in text.out
    assert "1 test was not graded because the grader itself failed (q1/02-" in text.err
    report = json.loads(out["r.json"].read_text())
    tests = report["questions"][0]["tests"]
    assert [t["status"] for t in tests] == ["passed", "not_graded"] + ["passed"] * 4
    assert report["score"] == 5 and any("not graded" in note for note in report["notes"])
    junit = out["j.xml"].read_text()
    assert 'errors="1"' in junit and '<error message="not graded: the grader failed' in junit
    gradescope = json.loads(out["g.json"].read_text())
    assert "not graded" in gradescope["output"]
    assert gradescope["tests"][1]["output"].startswith("not graded:")
    assert "NOT GRADED" in out["p.html"].read_text()


def test_the_analysis_answer_is_only_numbers_and_the_grader_plans_itself():
    test = next(t for t in one_test_per_kind().values() if t.kind == "analysis_policy")
    assert kinds.get("analysis_policy").payload(test.data) == {
        "function": test.data["function"],
        "fields": test.data["fields"],
    }
    nan = {"answer": [float("nan")] * len(test.data["fields"])}
    assert "answer from your agent's process is malformed" in judged(test, nan).message


def test_a_gradebook_row_with_a_test_not_graded_says_so(monkeypatch, tmp_path):
    from autograder.instructor import batch

    report = {
        "score": 5.0,
        "max_score": 6.0,
        "questions": [
            {
                "id": "q1",
                "score": 5.0,
                "tests": [
                    {"passed": True, "status": "passed", "message": ""},
                    {"passed": False, "status": "not_graded", "message": "not graded: ..."},
                ],
            }
        ],
    }
    monkeypatch.setattr(batch, "grade_folder", lambda *args, **kwargs: report)
    (tmp_path / "valueIterationAgents.py").write_text("")
    row = batch.grade_submission("alice", str(tmp_path), None, 60)
    assert row["total"] == 5.0
    assert row["status"] == "error: 1 test not graded (a grader error, not the submission's)"
