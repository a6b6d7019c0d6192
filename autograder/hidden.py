"""Hidden tests: fresh cases made at grading time from the reference.

For every stored test, :func:`hidden_tests` makes a sibling with new inputs drawn from
``random.Random(seed)`` (a new random grid with new parameters, newly recorded
transitions or episodes, a new seed for live learning) and computes its expectations
with the agents in ``reference/``, run in a worker like any agent code. The hidden
tests join their question (sharing its points) and their failure messages say what
was wrong, never the expected answer, so a hard-coded answer cannot pass and cannot be
learnt from the report. Analysis questions are graded by behaviour and keep their
stored criteria.
"""

from __future__ import annotations

import copy
import os
import random

from autograder import kinds
from autograder.discovery import Question, TestCase
from autograder.errors import GraderError, WorkerStartError

GRID_KINDS = ("value_iteration", "async_value_iteration", "prioritized_sweeping")
REPLAY_KINDS = ("q_learning_replay", "approximate_q_replay", "epsilon_greedy")
PASSIVE_KINDS = ("model_based", "direct_evaluation", "td_learning")
SEED_KINDS = ("q_learning_live", "crawler_live", "crawler_replay")


def random_grid(rng: random.Random) -> list[str]:
    """A random grid with a start, at least one positive exit and some open cells."""
    while True:
        width, height = rng.randint(2, 5), rng.randint(2, 4)
        cells = []
        for _ in range(height):
            row = []
            for _ in range(width):
                draw = rng.random()
                if draw < 0.12:
                    row.append("#")
                elif draw < 0.27:
                    row.append(str(rng.choice([-10, -5, -1, 1, 2, 5, 10])))
                else:
                    row.append("_")
            cells.append(row)
        x, y = rng.randrange(width), rng.randrange(height)
        cells[y][x] = "S"
        flat = [c for row in cells for c in row]
        if any(c.lstrip("-").isdigit() and not c.startswith("-") for c in flat) and (
            flat.count("_") >= 2
        ):
            return [" ".join(row) for row in cells]


def _environment(rng) -> dict:
    return {
        "type": "gridworld",
        "grid": random_grid(rng),
        "noise": rng.choice([0.0, 0.1, 0.2, 0.3]),
        "living_reward": rng.choice([0.0, 0.0, -0.1, -0.5]),
    }


def variant_spec(test: TestCase, rng: random.Random) -> dict | None:
    """New inputs for a test of the same kind, or None when the kind keeps its own."""
    data = copy.deepcopy(kinds.get(test.kind).skeleton(test.data))
    kind = test.kind
    own = getattr(kinds.get(kind), "hidden_variant", None)  # a kind that draws its own
    if own is not None:
        return own(data, rng)
    if kind in GRID_KINDS:
        data["environment"] = _environment(rng)
        data["agent"]["discount"] = rng.choice([0.5, 0.8, 0.9, 0.95])
        return data
    if kind in REPLAY_KINDS and data["environment"].get("type") == "gridworld":
        data["environment"] = _environment(rng)
        data.pop("transitions", None)
        steps = rng.randint(200, 900)
        data["record"] = {"seed": rng.randrange(10**9), "steps": steps}
        if kind != "epsilon_greedy":
            counts = sorted({cp["after"] for cp in data["checkpoints"]} | {steps})
            data["checkpoints"] = [min(c, steps) for c in counts[:10]] + ["end"]
        return data
    if kind in PASSIVE_KINDS:
        environment = _environment(rng)
        count = "after" if kind == "td_learning" else "after_episodes"
        data["record"] = {
            "environment": environment,
            "seed": rng.randrange(10**9),
            "steps": rng.randint(150, 500),
        }
        data.pop("episodes", None)
        data["checkpoints"] = (
            [1, 2, 3, "end"] if count == "after_episodes" else [0, 1, 2, 3, 50, "end"]
        )
        return data
    if kind in SEED_KINDS:
        if kind == "crawler_replay":
            data.pop("transitions", None)
            data["record"] = {"seed": rng.randrange(10**9), "steps": 600}
            data["checkpoints"] = [0, 1, 2, 3, 300, "end"]
        else:
            data["seed"] = rng.randrange(10**9)
        return data
    return None


def _limit(sibling: float | None, cpu_s: float) -> float | None:
    """A hidden test's time limit: its stored sibling's, or more when making it cost the
    reference more (a larger grid, say); None (the default limit) as for its sibling."""
    if sibling is None:
        return None
    from autograder.budgets import limit_from_cost

    return max(float(sibling), limit_from_cost(cpu_s))


def hidden_tests(
    questions: list[Question], seed: int, reference_dir: str, deadline: float | None = None
) -> int:
    """Add a hidden sibling to every test that has one, in place. None are made after
    ``deadline`` (a ``time.monotonic()``); the count of tests left without one."""
    import time

    from autograder.instructor.reference import ReferenceRunner

    if not os.path.isdir(reference_dir):
        raise GraderError(
            "hidden tests are made from the reference, and there is none", reference_dir
        )
    rng = random.Random(seed)
    runner = ReferenceRunner(reference_dir)
    left = 0
    try:
        for question in questions:
            made = []
            for number, test in enumerate(question.tests, start=1):
                if deadline is not None and time.monotonic() >= deadline:
                    left += 1
                    continue
                for _attempt in range(5):
                    spec = variant_spec(test, rng)
                    if spec is None:
                        break
                    kind = kinds.get(test.kind)
                    data = kind.skeleton(kind.from_spec(spec))
                    before = runner.cpu_s
                    try:
                        data = kind.generate(data, runner(test.kind))
                        kind.check(data, "hidden test")
                    except WorkerStartError:
                        raise  # the grader's trouble: every report says so
                    except (ValueError, GraderError):
                        continue  # this draw does not suit the kind: draw again
                    made.append(
                        TestCase(
                            id=f"hidden-{number:02d}-{test.kind}",
                            path=test.path,
                            kind=test.kind,
                            data=data,
                            points=test.points,
                            timeout_s=_limit(test.timeout_s, runner.cpu_s - before),
                            hidden=True,
                        )
                    )
                    break
            question.tests.extend(made)
    finally:
        runner.close()
    return left
