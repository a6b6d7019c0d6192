"""Calibrate the crawler's live tests: over many seeds and correct agents, the greedy
velocity after the test's number of training actions, forwards and with the reward
inverted, under exactly the grader's protocol (``crawler_live.train_and_evaluate``).

    python bench/crawler_calibration.py [SEEDS] [TEST_FILE ...]
        [--steps N] [--wrong] [--only IMPLEMENTATION] [--out FILE] [--report]

The implementations: the reference (ties broken at random) and the classic's solution
(``tests/fixtures/classic_solution``); ``--wrong`` runs an agent that does not learn
instead (the reference whose ``update`` does nothing), which must fail every seed.
``--steps`` calibrates another number of training actions than the file's. Each run is
appended to a JSON-lines file (``--out``, default in ``/tmp``, one per test, steps and
setup), so an interrupted calibration goes on where it stopped; ``--report`` prints the
summary of what is there without running anything; ``--only`` runs one implementation,
so that two processes (one each) can share the file. Run it niced: a run is about a
tenth of a second per thousand actions on a quiet machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

from _timing import ROOT

from autograder.kinds import crawler_live
from autograder.sandbox.child import Context
from environments.loading import load_agent_module

IMPLEMENTATIONS = {
    "reference": os.path.join(ROOT, "reference"),
    "classic_solution": os.path.join(ROOT, "tests", "fixtures", "classic_solution"),
}


def agent_classes(wrong: bool, only=None) -> dict:
    classes = {}
    for name, agent_dir in IMPLEMENTATIONS.items():
        if only and name != only:
            continue
        cls = load_agent_module(agent_dir, "qlearningAgents").QLearningAgent
        if wrong:
            if name != "reference":
                continue

            class NoLearning(cls):
                def update(self, state, action, nextState, reward):
                    pass

            classes["no learning"] = (NoLearning, agent_dir)
        else:
            classes[name] = (cls, agent_dir)
    return classes


def result_path(args, data, test_file) -> str:
    name = os.path.splitext(os.path.basename(test_file))[0]
    suffix = "-wrong" if args.wrong else ""
    return args.out or f"/tmp/crawler_calibration_{name}_{data['steps']}{suffix}.jsonl"


def calibrate(data, seeds, path, wrong, only=None) -> None:
    done = set()
    if os.path.exists(path):
        with open(path, encoding="utf-8") as handle:
            done = {(row["implementation"], row["seed"]) for row in map(json.loads, handle)}
    backwards = data["environment"].get("invert_reward", False)
    classes = agent_classes(wrong, only)
    with open(path, "a", encoding="utf-8") as handle:
        for seed in range(seeds):
            for name, (cls, agent_dir) in classes.items():
                if (name, seed) in done:
                    continue
                payload = crawler_live.payload({**data, "seed": seed})
                started = time.process_time()
                velocity, _, _ = crawler_live.train_and_evaluate(cls, payload, Context(agent_dir))
                row = {
                    "implementation": name,
                    "seed": seed,
                    "steps": data["steps"],
                    "speed": -velocity if backwards else velocity,
                    "cpu_s": round(time.process_time() - started, 3),
                }
                handle.write(json.dumps(row) + "\n")
                handle.flush()
            if seed % 100 == 99:
                print(f"{os.path.basename(path)}: {seed + 1} seeds", flush=True)


def report(data, path) -> None:
    if not os.path.exists(path):
        print(f"  no results yet ({path})")
        return
    with open(path, encoding="utf-8") as handle:
        rows = [json.loads(line) for line in handle]
    for name in sorted({row["implementation"] for row in rows}):
        speeds = sorted(r["speed"] for r in rows if r["implementation"] == name)
        cpu = sorted(r["cpu_s"] for r in rows if r["implementation"] == name)
        count = len(speeds)
        passed = sum(s >= data["min_velocity"] for s in speeds)
        print(
            f"  {name:<18} passed {passed}/{count}   speed min {speeds[0]:.2f}, "
            f"0.1st percentile {speeds[int(0.001 * (count - 1))]:.2f}, "
            f"1st percentile {speeds[int(0.01 * (count - 1))]:.2f}, median "
            f"{statistics.median(speeds):.2f}, max {speeds[-1]:.2f}   "
            f"cpu median {cpu[count // 2]:.2f} s   five slowest "
            + ", ".join(f"{s:.2f}" for s in speeds[:5])
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arguments", nargs="*", metavar="[SEEDS] [TEST_FILE ...]")
    parser.add_argument("--steps", type=int, help="training actions (default: the file's)")
    parser.add_argument("--wrong", action="store_true", help="an agent that does not learn")
    parser.add_argument("--out", help="the JSON-lines file of the runs")
    parser.add_argument("--report", action="store_true", help="only summarise the file")
    parser.add_argument(
        "--only", choices=sorted(IMPLEMENTATIONS), help="one implementation (to run two at once)"
    )
    args = parser.parse_intermixed_args()
    given = list(args.arguments)
    args.seeds = int(given.pop(0)) if given and given[0].isdigit() else 200
    args.files = given
    folder = os.path.join(ROOT, "test_cases", "q9")
    files = args.files or sorted(
        os.path.join(folder, name) for name in os.listdir(folder) if "live" in name
    )
    for test_file in files:
        with open(test_file, encoding="utf-8") as handle:
            data = json.load(handle)
        if args.steps:
            data["steps"] = args.steps
        path = result_path(args, data, test_file)
        print(
            f"{os.path.basename(test_file)}: {data['steps']} actions, threshold "
            f"{data['min_velocity']}, {args.seeds} seeds ({path})",
            flush=True,
        )
        if not args.report:
            calibrate(data, args.seeds, path, args.wrong, args.only)
        report(data, path)


if __name__ == "__main__":
    main()
