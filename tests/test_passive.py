"""The lecture's algorithms: model-based learning, direct evaluation, TD learning and
the exploration function, with the lecture's worked examples as tests."""

from __future__ import annotations

import json
import os

import pytest

from .conftest import ROOT, variant_folder

CASES = os.path.join(ROOT, "test_cases")


def last_values(question, name, position=-1):
    with open(os.path.join(CASES, question, name), encoding="utf-8") as handle:
        data = json.load(handle)
    checkpoint = data["checkpoints"][position]
    return {e["state"]: e["value"] for e in checkpoint.get("values", [])}, checkpoint


def test_the_lecture_examples_are_the_test_cases():
    _, checkpoint = last_values("q11", "01-lecture-example.json")
    model = {
        (e["state"], e["action"], e["next"]): (e["probability"], e["reward"])
        for e in checkpoint["model"]
    }
    assert model[("B", "east", "C")] == (1.0, -1.0)
    assert model[("C", "east", "D")] == (0.75, -1.0)
    assert model[("C", "east", "A")] == (0.25, -1.0)
    assert model[("D", "exit", "x")] == (1.0, 10.0)
    values, _ = last_values("q12", "01-lecture-example.json")
    assert values == {"A": -10.0, "B": 8.0, "C": 4.0, "D": 10.0, "E": -2.0, "x": 0.0}
    after_one, _ = last_values("q13", "01-lecture-example.json", 1)
    after_two, _ = last_values("q13", "01-lecture-example.json", 2)
    assert after_one["B"] == -1.0 and after_two["C"] == 3.0


def submission(tmp_path, variant):
    return variant_folder(
        "passive_buggy",
        variant,
        tmp_path / variant,
        ("valueIterationAgents.py", "qlearningAgents.py"),
    )


@pytest.mark.parametrize(
    "variant, question, test, fragments",
    [
        (
            "global",
            "q11",
            "01-lecture-example.json",
            ["after 1 episode: T^(B, 'east', C): expected 1, got 0.333", "divides by the number"],
        ),
        (
            "per_state",
            "q11",
            "02-book-grid.json",
            ["T^((0, 0), 'west', (0, 1))", "normalizes the counts over every action"],
        ),
        (
            "rewards",
            "q12",
            "01-lecture-example.json",
            ["after 1 episode: V(B): expected 8, got -1", "average the returns"],
        ),
        (
            "reached",
            "q13",
            "01-lecture-example.json",
            ["after 1 update: V(B): expected -1, got 0", "update the state left"],
        ),
        (
            "no_bonus",
            "q14",
            "03-live-discount-grid.json",
            ["goes to the +1 exit at (2, 2) instead of the +10 exit"],
        ),
    ],
)
def test_typical_mistakes_fail_with_clear_messages(
    cli, tmp_path, variant, question, test, fragments
):
    folder = submission(tmp_path, variant)
    result = cli("--student-dir", folder, "-q", question, "--json", "-")
    assert result.returncode == 1
    tests = {t["id"]: t for t in json.loads(result.stdout)["questions"][0]["tests"]}
    assert not tests[test]["passed"]
    for fragment in fragments:
        assert fragment in tests[test]["message"]


def test_the_reference_passes_and_the_per_state_mistake_passes_the_lecture_example(cli, tmp_path):
    # The lecture's states each take one action, so normalizing per state cannot be told
    # from normalizing per (state, action) there: the recorded grid test catches it.
    folder = submission(tmp_path, "per_state")
    result = cli("--student-dir", folder, "-q", "q11", "--json", "-")
    tests = {t["id"]: t for t in json.loads(result.stdout)["questions"][0]["tests"]}
    assert tests["01-lecture-example.json"]["passed"]
    assert not tests["02-book-grid.json"]["passed"]
    # The reference passing q11 to q14: test_end_to_end's full grade of it checks that.
