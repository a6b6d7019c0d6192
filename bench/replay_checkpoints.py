"""What a fresh agent per checkpoint costs the replay kinds (issue #23 item 1): the
reference's `work` on every stored q_learning_replay, crawler_replay and
approximate_q_replay test, against one agent fed in order and read at each checkpoint
(the way before, reproduced here), in the same run."""

import glob
import json
import os
import random

from _timing import ROOT, report, time_function

from autograder import kinds
from autograder.kinds import _common, q_learning_replay

REPLAYS = ("q_learning_replay", "crawler_replay", "approximate_q_replay")


class Context:
    def __init__(self, agent_dir):
        self.agent_dir = agent_dir
        self.doing = None

    def load_class(self, module_name, class_name):
        from environments.loading import load_agent_module

        return getattr(load_agent_module(self.agent_dir, module_name), class_name)

    def call(self, doing, function, *args):
        return function(*args)


def one_agent_in_order(payload, ctx):
    random.seed(payload["seed"])
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    mdp = _common.build_environment(payload["environment"])
    agent = q_learning_replay.make_agent(ctx, cls, payload["agent"], mdp.getPossibleActions)
    done = 0
    for after in payload["after"]:
        q_learning_replay.replay(ctx, agent, payload["transitions"], done, after)
        done = after
        _common.read_agent(agent, ctx, mdp.getStates(), mdp.getPossibleActions)


def tests():
    for path in sorted(glob.glob(os.path.join(ROOT, "test_cases", "q*", "*.json"))):
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
        if data.get("kind") in REPLAYS:
            yield data


if __name__ == "__main__":
    ctx = Context(os.path.join(ROOT, "reference"))
    payloads = [q_learning_replay.payload(data) for data in tests()]
    fresh = time_function(lambda: [kinds.get("q_learning_replay").work(p, ctx) for p in payloads])
    before = time_function(lambda: [one_agent_in_order(p, ctx) for p in payloads])
    report(f"{len(payloads)} replay tests, a fresh agent per checkpoint", *fresh)
    report(f"{len(payloads)} replay tests, one agent in order (before)", *before)
    print(f"ratio: {fresh[0] / before[0]:.2f}")
