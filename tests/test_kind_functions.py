"""In-process tests of the kinds' pure functions (issue 13, item 8): the simulations that
name a student's mistake, and a spec's expansion. The CLI tests reach them only through a
whole grade; here a wrong simulation fails at once, on the lecture's own numbers."""

from __future__ import annotations

import json
import os

import pytest

from autograder import compare
from autograder.kinds import _passive, model_based, q_learning_replay, td_learning

from .conftest import ROOT

CASES = os.path.join(ROOT, "test_cases")


def load(path: str) -> dict:
    with open(os.path.join(CASES, path), encoding="utf-8") as handle:
        return json.load(handle)


# -- TD learning ---------------------------------------------------------------------------
def test_td_simulation_gives_the_lectures_numbers():
    """alpha 1/2, V(D) = 8: B east C (-2) makes V(B) = -1, then C east D (-2), V(C) = 3."""
    data = load("q13/01-lecture-example.json")
    right = td_learning.simulate(data, 2)
    assert right == {"D": 8.0, "B": -1.0, "C": 3.0}
    # the known mistake, updating the state reached: V(C) = -1, then V(D) = 7
    assert td_learning.simulate(data, 2, "reached") == {"D": 7.0, "C": -1.0}
    assert td_learning.simulate(data, 0) == {"D": 8.0}


# -- model-based learning ------------------------------------------------------------------
def test_model_based_simulation_gives_the_lectures_model():
    data = load("q11/01-lecture-example.json")
    count = len(data["episodes"])
    t_hat = model_based.simulate(data, count, "pair")
    assert t_hat[("C", "east", "D")] == pytest.approx(0.75)
    assert t_hat[("C", "east", "A")] == pytest.approx(0.25)
    pairs: dict = {}
    for (s, a, _t), p in t_hat.items():
        pairs[(s, a)] = pairs.get((s, a), 0.0) + p
    assert all(total == pytest.approx(1.0) for total in pairs.values())
    everything = model_based.simulate(data, count, "all")
    assert sum(everything.values()) == pytest.approx(1.0)
    assert everything != t_hat  # the mistake the hint names gives other numbers
    r_hat = model_based.simulate_rewards(data, count, "outcome")
    assert r_hat[("D", "exit", "x")] == 10.0


def test_model_based_rewards_average_per_outcome_not_per_pair():
    data = {"episodes": [[["s", "go", "a", 1.0], ["s", "go", "b", 9.0], ["s", "go", "a", 5.0]]]}
    right = model_based.simulate_rewards(data, 1, "outcome")
    assert right == {("s", "go", "a"): 3.0, ("s", "go", "b"): 9.0}
    assert model_based.simulate_rewards(data, 1, "pair") == {
        ("s", "go", "a"): 5.0,
        ("s", "go", "b"): 5.0,
    }
    assert model_based.simulate_rewards(data, 1, "last") == {
        ("s", "go", "a"): 5.0,
        ("s", "go", "b"): 9.0,
    }
    assert model_based.simulate(data, 1, "pair") == {
        ("s", "go", "a"): pytest.approx(2 / 3),
        ("s", "go", "b"): pytest.approx(1 / 3),
    }


# -- passive specs -------------------------------------------------------------------------
def test_a_passive_spec_expands_end_to_the_last_count():
    spec = {"episodes": [[["A", "exit", "x", 1.0]], [["A", "exit", "x", 2.0]]]}
    spec["checkpoints"] = [0, 1, "end"]
    data = _passive.from_spec(spec, "after_episodes")
    assert data["checkpoints"] == [
        {"after_episodes": 0},
        {"after_episodes": 1},
        {"after_episodes": 2},
    ]
    assert "record" not in data and spec["checkpoints"] == [0, 1, "end"]  # spec untouched


# -- Q-learning's hints --------------------------------------------------------------------
def outputs_of(tables: dict, data: dict) -> list:
    """The worker's answer for Q-tables ``{after: {(state, action): q}}``."""

    def shown(state):
        return list(state) if isinstance(state, tuple) else state

    return [
        {"qvalues": [[shown(s), a, q] for (s, a), q in tables[cp["after"]].items()]}
        for cp in data["checkpoints"]
    ]


def test_the_right_simulation_is_the_stored_expectation():
    data = load("q6/01-lecture-corridor.json")
    tables = q_learning_replay.simulate(data, "right")
    for checkpoint in data["checkpoints"]:
        for entry in checkpoint.get("qvalues", []):
            state = entry["state"]
            key = (tuple(state) if isinstance(state, list) else state, entry["action"])
            assert tables[checkpoint["after"]].get(key, 0.0) == pytest.approx(entry["value"]), key


@pytest.mark.parametrize("variant", sorted(q_learning_replay.MISTAKES))
def test_each_known_mistake_is_named_by_its_hint(variant):
    # alpha 0.3: with alpha 1/2 the swapped weights are the right ones, and no hint can
    # tell them apart (q6 has tests with 0.3, 0.4 and 0.6 for that)
    data = load("q6/03-tiny-column-noisy.json")
    outputs = outputs_of(q_learning_replay.simulate(data, variant), data)
    wrong = [compare.Mismatch("qvalue", (0, 0), "north", 0.0, 1.0)]
    hint = q_learning_replay.mistake_hint(data, 0, outputs, wrong)
    words = q_learning_replay.MISTAKES[variant].removeprefix("your Q-values match ")
    assert words in hint, (variant, hint)
    right = outputs_of(q_learning_replay.simulate(data, "right"), data)
    assert q_learning_replay.mistake_hint(data, 0, right, wrong) == ""
