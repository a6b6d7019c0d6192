"""Validity: the stored tests tell known mistakes from right answers.

Every wrong variant of the reference (tests/fixtures/*_buggy/make.py) must lose points in
each question its EXPECT table names, and its hint there must name its mistake or say
nothing; every correct but unusual variant (tests/fixtures/*_correct/make.py) must get
full marks on every question that grades its file, on every run. The variants are graded
in this process (tests/validity.py): about a hundred of them, no worker start each.
"""

from __future__ import annotations

import pytest

from . import validity

WRONG = ("vi_buggy", "analysis_buggy", "q_buggy", "passive_buggy")
CORRECT = ("vi_correct", "analysis_correct", "q_correct", "passive_correct")


# Variants that today's kinds cannot yet tell from right answers, and why.
PENDING = {}


def cases(families):
    return [
        pytest.param(
            family,
            name,
            id=f"{family}-{name}",
            marks=[pytest.mark.xfail(strict=True, reason=PENDING[(family, name)])]
            if (family, name) in PENDING
            else [],
        )
        for family in families
        for name in validity.expectations(family)[1]
    ]


CAUGHT: dict = {}  # kind -> wrong variants that failed a test of that kind


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return tmp_path_factory.mktemp("variants")


@pytest.mark.parametrize("family, name", cases(WRONG))
def test_a_wrong_variant_loses_points_and_its_hint_names_its_mistake(base, family, name):
    _, expect = validity.expectations(family)
    wanted = expect[name]
    results = validity.grade(validity.folder(family, name, base), list(wanted))
    for qid, fragment in wanted.items():
        result = results[qid]
        kinds_of = {test.id: test.kind for test in validity.question(qid).tests}
        for test in result.tests:
            if not test.passed:
                CAUGHT.setdefault(kinds_of[test.id], set()).add(f"{family}/{name}")
        assert result.score < result.max_score, f"{family}/{name} gets full marks on {qid}"
        hints = validity.hints(result)
        if fragment is None:
            assert not hints, f"{family}/{name} on {qid}: a hint for another mistake: {hints}"
            continue
        failing = [test.message for test in result.tests if not test.passed]
        assert any(fragment in message for message in failing), (qid, failing)
        wrong = [hint for hint in hints if fragment not in hint]
        assert not wrong, f"{family}/{name} on {qid}: a hint for another mistake: {wrong}"


@pytest.mark.parametrize("family, name", cases(CORRECT))
def test_a_correct_unusual_variant_gets_full_marks(base, family, name):
    file, _ = validity.expectations(family)
    results = validity.grade(validity.folder(family, name, base), validity.QUESTIONS_OF[file])
    lost = {
        qid: [f"{test.id}: {test.message}" for test in result.tests if not test.passed]
        for qid, result in results.items()
        if result.score < result.max_score
    }
    assert not lost
    shown = {qid: validity.hints(result) for qid, result in results.items()}
    assert not {qid: found for qid, found in shown.items() if found}


def test_value_iteration_breaking_ties_at_random_gets_full_marks_on_every_run(base):
    # The policy's path in an analysis question follows getPolicy, unseeded; elsewhere
    # a policy is compared with the set of every best action.
    folder = validity.folder("vi_correct", "random_ties", base)
    for seed in range(10):
        (result,) = validity.grade(folder, ["q2"], seed).values()
        assert result.score == result.max_score, seed


def test_analysis_with_random_ties_gets_full_marks_on_every_run(base):
    folder = validity.folder("vi_correct", "random_ties", base)
    for seed in range(10):
        (result,) = validity.grade(folder, ["q3"], seed).values()
        assert result.score == result.max_score, seed


def test_a_q_learner_drawing_from_numpy_gets_full_marks_on_every_run(base):
    # The worker seeds Python's random, not numpy's: exploration, random actions and
    # ties drawn from numpy differ from run to run (23 seeds measured without a loss).
    folder = validity.folder("q_correct", "numpy_draws", base)
    for seed in range(1, 4):
        results = validity.grade(folder, ["q7", "q14"], seed)
        assert all(r.score == r.max_score for r in results.values()), seed


def test_every_question_is_graded_by_some_wrong_variant():
    tables = [validity.expectations(family)[1] for family in WRONG]
    caught = {qid for table in tables for wanted in table.values() for qid in wanted}
    questions = {qid for qids in validity.QUESTIONS_OF.values() for qid in qids}
    assert questions - caught == set()


def test_every_kind_has_a_wrong_variant_it_catches():
    from autograder import kinds

    if len({name for names in CAUGHT.values() for name in names}) < len(cases(WRONG)) - 5:
        pytest.skip("the wrong variants did not all run (a selection)")
    assert set(kinds.KINDS) - set(CAUGHT) == set()


def expected_fragments() -> list[str]:
    return [
        fragment
        for family in WRONG
        for wanted in validity.expectations(family)[1].values()
        for fragment in wanted.values()
        if fragment
    ]


def test_every_hint_is_the_expected_hint_of_some_wrong_variant():
    """A hint no variant is expected to get is a hint nobody has seen work."""
    from autograder.kinds import direct_evaluation, model_based, q_learning_replay, td_learning

    texts = [
        *q_learning_replay.MISTAKES.values(),
        *q_learning_replay.WEIGHT_MISTAKES.values(),
        *q_learning_replay.READINGS.values(),
        *model_based.HINTS.values(),
        *direct_evaluation.HINTS.values(),
        *td_learning.HINTS.values(),
        q_learning_replay.exception_hint({"message": "KeyError: ((0, 0), 'north')"}),
        q_learning_replay.exception_hint({"message": "TypeError: 'NoneType' object"}),
    ]
    fragments = expected_fragments()
    unexercised = [text for text in texts if not any(f in text for f in fragments)]
    assert not unexercised


def test_the_tie_bounds_hold_the_stated_probability():
    import json
    import os

    from autograder.paths import TEST_DIR
    from autograder.stats import tail_probability

    with open(os.path.join(TEST_DIR, "q7", "05-explore-ties.json"), encoding="utf-8") as handle:
        data = json.load(handle)
    calls, epsilon = data["calls_per_state"], data["agent"]["epsilon"]
    ties = data["ties"]
    total = 0.0
    for entry in ties["states"]:
        m, k = len(entry["greedy"]), entry["legal_actions"]
        share = (1 - epsilon) / m + epsilon / k
        assert entry["choice_share"] == share
        least = entry["min_each"]
        total += m * tail_probability(calls, share, least, calls)
        # ... and the bound is tight: one more would break the test's share of alpha.
        assert m * tail_probability(calls, share, least + 1, calls) > 1e-9
    assert total <= ties["false_failure_probability"] * 1.001
    assert ties["false_failure_probability"] + data["bounds"]["false_failure_probability"] <= 1e-6


def test_a_tie_failure_of_a_hidden_test_names_no_expected_action(base):
    folder = validity.folder("q_buggy", "first_best_ties", base)
    (result,) = validity.grade(folder, ["q7"], hide_expected=True).values()
    (failed,) = [test for test in result.tests if not test.passed]
    assert "tie for the best Q-value are too uneven" in failed.message
    assert not any(action in failed.message for action in ("'north'", "'west'", "'east'"))


# The kinds that name known mistakes, and the questions whose tests are of those kinds.
HINTED = {
    "value_iteration": ("q1",),
    "q_learning_replay": ("q6", "q14"),
    "crawler_replay": ("q9",),
    "approximate_q_replay": ("q10",),
    "model_based": ("q11",),
    "direct_evaluation": ("q12",),
    "td_learning": ("q13",),
}


def test_no_hint_names_a_mistake_in_the_right_answer(base):
    """A hint is computed only for a failed test, from the answer alone: given the
    reference's own answer as if each checkpoint in turn had failed, no hint fires."""
    import shutil
    import types

    from autograder import kinds
    from autograder.kinds import q_learning_replay, value_iteration

    from .fixtures.variants import REFERENCE

    folder = shutil.copytree(REFERENCE, base / "reference-for-hints")
    session = validity.LocalSession(str(folder))
    failing = [types.SimpleNamespace(what="qvalue")]
    checked = 0
    for kind_name, questions in HINTED.items():
        kind = kinds.get(kind_name)
        for qid in questions:
            for test in validity.question(qid).tests:
                if test.kind != kind_name:
                    continue
                answer = session.respond(test, kind.payload(test.data))
                outputs = answer["result"]["checkpoints"]
                for position in range(len(outputs)):
                    if kind.source in (q_learning_replay, value_iteration):
                        hint = kind.source.mistake_hint(test.data, position, outputs, failing)
                    else:
                        hint = kind.hint(test.data, position, outputs[position])
                    assert hint == "", (qid, test.id, position, hint)
                    checked += 1
    assert checked > 50


def test_every_known_mistake_is_told_apart_by_its_questions_tests():
    """What ``verify`` reports: a mistake no test of a question tells from the right
    answer would score full marks there, and never get its hint."""
    from autograder.instructor import verify

    missed = {
        (qid, name)
        for qids in HINTED.values()
        for qid in qids
        for name, caught in verify.mistakes_caught(validity.question(qid)).items()
        if not caught
    }
    # The crawler has no terminal state, and no value of its replay falls below 0.
    assert missed == {("q9", "terminal_counted"), ("q9", "value_from_zero")}
    assert verify.mistakes_report([validity.question("q9")])[1:] == [
        "  not told apart: terminal_counted",
        "  not told apart: value_from_zero",
    ]
