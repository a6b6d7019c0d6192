"""The classic support modules: one trusted copy, the Counter and PriorityQueue contract."""

from __future__ import annotations

import random
import sys

import pytest

from environments.classic import util
from environments.loading import load_agent_module

from .conftest import ROOT


def test_agent_code_gets_the_same_module_objects(tmp_path):
    (tmp_path / "util.py").write_text("raise RuntimeError('the student copy must not load')\n")
    (tmp_path / "valueIterationAgents.py").write_text(
        "import mdp, util\nimport random, util, math\n"
        "from learningAgents import ValueEstimationAgent, ReinforcementAgent\n"
        "from game import *\nfrom featureExtractors import *\n"
        "SEEN = (util, mdp, ValueEstimationAgent, Agent, Directions, IdentityExtractor)\n"
    )
    module = load_agent_module(str(tmp_path), "valueIterationAgents")
    from environments.classic import featureExtractors, game, learningAgents, mdp

    seen_util, seen_mdp, vea, agent, directions, identity = module.SEEN
    assert seen_util is util and sys.modules["util"] is util
    assert seen_mdp is mdp
    assert vea is learningAgents.ValueEstimationAgent
    assert agent is game.Agent and directions is game.Directions
    assert identity is featureExtractors.IdentityExtractor


def test_a_short_name_imported_first_keeps_the_trusted_modules_own_spec():
    """``import ghostAgents`` before ``environments.classic.ghostAgents``: the module
    the finder gives is the trusted one, with its own ``__spec__`` (reload and
    ``importlib`` find it under its full name)."""
    import subprocess

    code = (
        "import importlib, sys\n"
        "from environments import classic\n"
        "classic.install()\n"
        "assert 'environments.classic.ghostAgents' not in sys.modules\n"
        "import ghostAgents\n"
        "full = sys.modules['environments.classic.ghostAgents']\n"
        "assert ghostAgents is full, 'one module object'\n"
        "assert full.__spec__.name == 'environments.classic.ghostAgents', full.__spec__\n"
        "assert full.__spec__.origin.endswith('ghostAgents.py')\n"
        "assert importlib.reload(full) is full\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr


def test_counter_defaults_to_zero_and_does_arithmetic():
    a = util.Counter()
    assert a["missing"] == 0
    a["x"] += 2
    a["y"] = 5
    b = util.Counter({"x": 3, "z": 1})
    assert a * b == 6
    assert dict(a + b) == {"x": 5, "y": 5, "missing": 0, "z": 1}
    assert dict(a - b) == {"x": -1, "y": 5, "missing": 0, "z": -1}
    assert a.argMax() == "y" and util.Counter().argMax() is None
    assert a.totalCount() == 7
    c = a.copy()
    c.normalize()
    assert c["y"] == pytest.approx(5 / 7) and a["y"] == 5
    c.divideAll(0.5)
    assert c["x"] == pytest.approx(4 / 7)
    assert util.Counter({"p": 1, "q": 3}).sortedKeys() == ["q", "p"]


def test_counter_argmax_takes_the_first_of_tied_keys():
    c = util.Counter()
    for key in ("east", "north", "west"):
        c[key] = 1.0
    assert c.argMax() == "east"


def test_priority_queue_pops_lowest_first_and_updates():
    queue = util.PriorityQueue()
    queue.push("a", 3)
    queue.push("b", 1)
    queue.update("a", 0)  # lowers a
    queue.update("b", 5)  # b already lower: no change
    queue.update("c", 2)  # absent: added
    assert [queue.pop() for _ in range(3)] == ["a", "b", "c"]
    assert queue.isEmpty()


def test_flip_coin_uses_one_draw_from_random():
    random.seed(3)
    flips = [util.flipCoin(0.25) for _ in range(1000)]
    random.seed(3)
    draws = [random.random() < 0.25 for _ in range(1000)]
    assert flips == draws
    assert 180 < sum(flips) < 320


def test_raise_not_defined_names_the_method():
    class Agent:
        def runValueIteration(self):
            util.raiseNotDefined()

    with pytest.raises(util.NotDefinedError) as error:
        Agent().runValueIteration()
    assert error.value.method == "Agent.runValueIteration"
    assert error.value.lineno > 0


def test_lookup_finds_names_and_module_members():
    namespace = {"util": util, "x": 1}
    assert util.lookup("x", namespace) == 1
    assert util.lookup("Counter", namespace) is util.Counter
    with pytest.raises(Exception, match="neither"):
        util.lookup("nothing", namespace)


def test_reinforcement_agent_switches_learning_off_after_training():
    from environments.classic.learningAgents import ReinforcementAgent

    seen = []

    class Recorder(ReinforcementAgent):
        def update(self, state, action, nextState, reward):
            seen.append((state, action, nextState, reward))

    agent = Recorder(actionFn=lambda s: ["go"], numTraining=2, epsilon=0.5, alpha=0.5, gamma=0.9)
    assert agent.getLegalActions("s") == ["go"] and agent.discount == 0.9
    for _ in range(2):
        agent.startEpisode()
        agent.observeTransition("s", "go", "t", 1.5)
        agent.stopEpisode()
    assert seen == [("s", "go", "t", 1.5)] * 2
    assert agent.accumTrainRewards == 3.0
    assert agent.epsilon == 0.0 and agent.alpha == 0.0 and agent.isInTesting()
