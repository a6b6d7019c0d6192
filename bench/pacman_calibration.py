"""Calibration of the live Pac-Man tests: test wins per training seed, for two correct
implementations, under exactly the protocol the grader uses
(``environments.pacman.learning``: training on Python's global stream seeded with the
seed, test games with ghosts drawing from ``random.Random(TEST_SEED_OFFSET + seed)``,
wins counted by replaying the recorded moves).

The implementations: the reference (``computeActionFromQValues`` breaks ties at
random) and the reference taking the first best action in the order of the legal
actions. Each run is appended to a JSON-lines file, so an interrupted calibration goes
on where it stopped. Run it niced; it is long (about a second a run on a quiet machine
for the tabular test):

    nice -n 10 .venv/bin/python bench/pacman_calibration.py tabular 1000
    nice -n 10 .venv/bin/python bench/pacman_calibration.py approximate 1000
    nice -n 10 .venv/bin/python bench/pacman_calibration.py tabular-wrong 200
    .venv/bin/python bench/pacman_calibration.py report    # the summary of every file

``SETUP-wrong`` runs a known-wrong implementation instead: the reference whose
``update`` does nothing (an agent that does not learn), which must fail on every seed.
"""

import json
import math
import os
import sys
import time

from _timing import ROOT

from environments.loading import load_agent_module
from environments.pacman import layout, learning

TEST_SEED_OFFSET = 10_000
SETUPS = {
    # name: (layout, class, agent arguments, training games, test games, stored test whose
    # min_wins is the bar)
    "tabular": ("smallGrid", "PacmanQAgent", {}, 2000, 100, "q15/01-smallGrid.json"),
    "approximate": (
        "mediumGrid",
        "ApproximateQAgent",
        {"extractor": "SimpleExtractor"},
        50,
        100,
        "q16/03-live-mediumGrid.json",
    ),
}


def implementations(wrong: bool = False):
    module = load_agent_module(os.path.join(ROOT, "reference"), "qlearningAgents")

    def first_best(cls):
        class FirstBest(cls):
            def computeActionFromQValues(self, state):
                actions = self.getLegalActions(state)
                if not actions:
                    return None
                return max(actions, key=lambda a: self.getQValue(state, a))

        FirstBest.__name__ = f"{cls.__name__}FirstBest"
        return FirstBest

    def no_learning(cls):
        class NoLearning(cls):
            def update(self, state, action, nextState, reward):
                pass

        NoLearning.__name__ = f"{cls.__name__}NoLearning"
        return NoLearning

    classes = ("PacmanQAgent", "ApproximateQAgent")
    if wrong:
        return {"no learning": {name: no_learning(getattr(module, name)) for name in classes}}
    return {
        "ties at random": {
            name: getattr(module, name) for name in ("PacmanQAgent", "ApproximateQAgent")
        },
        "first best": {
            name: first_best(getattr(module, name))
            for name in ("PacmanQAgent", "ApproximateQAgent")
        },
    }


def run_one(setup: str, implementation, seed: int) -> dict:
    board_name, class_name, arguments, training, tests, _ = SETUPS[setup]
    board = layout.load_layout(board_name)
    cls = implementation[class_name]
    agent = cls(numTraining=training, **arguments)
    test_seed = TEST_SEED_OFFSET + seed
    started = time.process_time()
    outcome = learning.train_and_test(agent, board, training, tests, seed, test_seed)
    games = learning.replay_test_games(board, [g["actions"] for g in outcome["tests"]], test_seed)
    return {
        "wins": sum(g["win"] for g in games),
        "stopped": sum(g["stopped"] for g in games),
        "cpu_s": round(time.process_time() - started, 3),
    }


def calibrate(setup: str, seeds: int, path: str, wrong: bool = False) -> None:
    done = set()
    if os.path.exists(path):
        with open(path, encoding="utf-8") as handle:
            for line in handle:
                row = json.loads(line)
                done.add((row["implementation"], row["seed"]))
    impls = implementations(wrong)
    with open(path, "a", encoding="utf-8") as handle:
        for seed in range(seeds):
            for name, implementation in impls.items():
                if (name, seed) in done:
                    continue
                row = {"setup": setup, "implementation": name, "seed": seed}
                row.update(run_one(setup, implementation, seed))
                handle.write(json.dumps(row) + "\n")
                handle.flush()
            if seed % 50 == 49:
                print(f"{setup}: {seed + 1} seeds", flush=True)


def report(path: str, setup: str) -> None:
    if not os.path.exists(path):
        print(f"{setup}: no results yet ({path})")
        return
    with open(path, encoding="utf-8") as handle:
        rows = [json.loads(line) for line in handle]
    with open(os.path.join(ROOT, "test_cases", SETUPS[setup][5]), encoding="utf-8") as f:
        threshold = json.load(f)["min_wins"]
    print(
        f"{setup} ({SETUPS[setup][0]}, {SETUPS[setup][3]} training + {SETUPS[setup][4]} test games)"
    )
    for name in sorted({r["implementation"] for r in rows}):
        wins = sorted(r["wins"] for r in rows if r["implementation"] == name)
        cpu = sorted(r["cpu_s"] for r in rows if r["implementation"] == name)
        count = len(wins)
        mean = sum(wins) / count
        sd = math.sqrt(sum((w - mean) ** 2 for w in wins) / max(1, count - 1))
        low = [wins[int(q * (count - 1))] for q in (0.001, 0.01, 0.05, 0.5)]
        line = (
            f"  {name:<15} seeds {count:5d}  smallest {wins[0]:3d}  "
            f"0.1%/1%/5%/50% {low[0]}/{low[1]}/{low[2]}/{low[3]}  mean {mean:.1f}  sd {sd:.2f}  "
            f"cpu median {cpu[count // 2]:.2f} s"
        )
        if threshold is not None:
            line += f"  below {threshold}: {sum(w < threshold for w in wins)}"
        line += f"  largest {wins[-1]}"
        print(line)
        histogram = {}
        for w in wins:
            histogram[w] = histogram.get(w, 0) + 1
        print("    wins:count " + " ".join(f"{w}:{c}" for w, c in sorted(histogram.items())[:12]))


def result_path(setup: str) -> str:
    return os.environ.get("PACMAN_CALIBRATION_DIR", "/tmp") + f"/pacman_calibration_{setup}.jsonl"


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "report"
    names = [f"{name}{suffix}" for name in SETUPS for suffix in ("", "-wrong")]
    if what == "report":
        for name in names:
            report(result_path(name), name.removesuffix("-wrong"))
    elif what in names:
        setup = what.removesuffix("-wrong")
        seeds = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
        calibrate(setup, seeds, result_path(what), wrong=what.endswith("-wrong"))
        report(result_path(what), setup)
    else:
        raise SystemExit(f"usage: pacman_calibration.py [report | {' | '.join(names)}] [SEEDS]")
