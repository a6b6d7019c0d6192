"""The pymunk crawler: determinism, stability, rewards, legal actions, grading, runner."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from environments.crawler import (
    ACTIONS,
    CrawlerStateSpace,
    CrawlingRobot,
    CrawlingRobotEnvironment,
)

from .conftest import FIXTURES, ROOT

TRAJECTORY = """
import hashlib, random, struct, sys
sys.path.insert(0, sys.argv[1])
from environments.crawler import CrawlingRobotEnvironment
env = CrawlingRobotEnvironment()
rng = random.Random(int(sys.argv[2]))
digest = hashlib.sha256()
for _ in range(300):
    action = rng.choice(env.getPossibleActions(env.getCurrentState()))
    _, reward = env.doAction(action)
    robot = env.crawlingRobot
    digest.update(struct.pack("<4d", reward, robot.x, robot.body.position.y, robot.tilt))
print(digest.hexdigest())
"""


def trajectory_hash(seed: int) -> str:
    result = subprocess.run(
        [sys.executable, "-c", TRAJECTORY, ROOT, str(seed)],
        capture_output=True,
        text=True,
        check=True,
    )
    return result.stdout.strip()


def test_the_same_seed_gives_the_same_trajectory_in_two_processes():
    first, second = trajectory_hash(5), trajectory_hash(5)
    assert first == second
    assert trajectory_hash(6) != first


@settings(max_examples=15, deadline=None)
@given(st.lists(st.integers(0, 3), min_size=1, max_size=150))
def test_random_actions_never_flip_the_body_or_explode(choices):
    env = CrawlingRobotEnvironment()
    robot = env.crawlingRobot
    for choice in choices:
        legal = env.getPossibleActions(env.getCurrentState())
        env.doAction(legal[choice % len(legal)])
        speed, spin = robot.speeds()
        assert abs(robot.tilt) < 0.6, "the body tipped over"
        assert speed < 1000 and spin < 20, "the simulation exploded"
        assert -10 < robot.body.position.y < 80


def test_reward_is_the_forward_displacement_and_inverting_negates_it():
    forward = CrawlingRobotEnvironment()
    backward = CrawlingRobotEnvironment(invert_reward=True)
    plan = ["arm-down", "hand-up", "hand-up", "arm-up", "hand-down", "hand-down"] * 5
    for action in plan:
        before = forward.crawlingRobot.x
        _, reward = forward.doAction(action)
        assert reward == pytest.approx(forward.crawlingRobot.x - before, abs=1e-12)
        _, inverted = backward.doAction(action)
        assert inverted == -reward  # same physics, no randomness


AGENT = {"class": "QLearningAgent", "alpha": 0.8, "epsilon": 0.5, "discount": 0.9}
ENVIRONMENT = {"type": "crawler", "arm_buckets": 7, "hand_buckets": 9}


def test_a_learned_gait_moves_forwards_and_the_inverted_one_backwards():
    from autograder.kinds import crawler_live
    from autograder.sandbox.child import Context
    from environments.loading import load_agent_module

    cls = load_agent_module(os.path.join(ROOT, "reference"), "qlearningAgents").QLearningAgent
    common = {"agent": AGENT, "steps": 2500, "seed": 3, "eval_actions": 50}
    environment = ENVIRONMENT
    ahead, _, _ = crawler_live.train_and_evaluate(
        cls, {**common, "environment": environment}, Context(ROOT)
    )
    back, _, _ = crawler_live.train_and_evaluate(
        cls, {**common, "environment": {**environment, "invert_reward": True}}, Context(ROOT)
    )
    assert ahead > 1.0 and back < -1.0


def test_bucket_limits_and_legal_actions_at_the_edges():
    space = CrawlerStateSpace(7, 9)
    assert len(space.getStates()) == 63
    assert space.getPossibleActions((0, 0)) == ("arm-up", "hand-up")
    assert space.getPossibleActions((6, 8)) == ("arm-down", "hand-down")
    assert space.getPossibleActions((3, 4)) == ACTIONS
    assert space.next_state((3, 4), "hand-down") == (3, 3)
    with pytest.raises(ValueError):
        space.next_state((6, 4), "arm-up")
    env = CrawlingRobotEnvironment(CrawlingRobot(space))
    for _ in range(10):
        env.doAction("arm-up") if "arm-up" in env.getPossibleActions(env.state) else None
    assert env.getCurrentState()[0] == 6
    assert "arm-up" not in env.getPossibleActions(env.getCurrentState())


def test_crawler_questions_grade_reference_full_and_the_classic_solution_too(cli):
    # The reference's q9 (3 of 3) is checked by test_end_to_end's full grade of it.
    folder = os.path.join(FIXTURES, "classic_solution")
    result = cli("--student-dir", folder, "-q", "q9", "--json", "-")
    assert result.returncode == 0, result.stdout
    assert json.loads(result.stdout)["score"] == 3


def test_crawler_replay_needs_no_physics():
    from autograder.kinds import _common

    code = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "from autograder import discovery\n"
        "discovery.load_question(sys.argv[1] + '/test_cases/q9')\n"
        "print('pymunk' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, ROOT], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "False"
    assert _common.build_environment({"type": "crawler", "arm_buckets": 7, "hand_buckets": 9})


def test_runner_json_is_reproducible_and_the_pictures_are_written(cli, tmp_path):
    outputs = []
    for name in ("a", "b"):
        path = tmp_path / f"{name}.json"
        result = cli(
            "--agent-dir",
            os.path.join(ROOT, "reference"),
            "--steps",
            "2500",
            "--seed",
            "4",
            "--json",
            path,
            module="environments.crawler",
        )
        assert result.returncode == 0, result.stderr
        outputs.append(path.read_text())
    assert outputs[0] == outputs[1]
    data = json.loads(outputs[0])
    assert data["steps"] == 2500 and data["greedy_velocity"] > 1.0
    assert len(data["curve"]) == 50 and {"step", "velocity"} <= set(data["curve"][0])
    gif, png, back = tmp_path / "c.gif", tmp_path / "c.png", tmp_path / "back.json"
    result = cli(
        "--agent-dir",
        os.path.join(ROOT, "reference"),
        "--steps",
        "2500",
        "--seed",
        "4",
        "--invert-reward",
        "--json",
        back,
        "--gif",
        gif,
        "--gif-actions",
        "5",
        "--plot",
        png,
        module="environments.crawler",
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(back.read_text())["greedy_velocity"] < -1.0
    assert gif.read_bytes()[:6] == b"GIF89a" and png.read_bytes()[:4] == b"\x89PNG"


def test_the_fast_path_gives_the_same_numbers_as_pymunks_public_api(monkeypatch):
    import random

    import environments.crawler as crawler

    def run():
        env = crawler.CrawlingRobotEnvironment()
        rng = random.Random(2)
        out = []
        for _ in range(120):
            _, reward = env.doAction(rng.choice(env.getPossibleActions(env.getCurrentState())))
            out.append((reward, env.crawlingRobot.x, env.crawlingRobot.tilt))
        return out, env.crawlingRobot._fast is not None

    fast, used_fast = run()
    monkeypatch.setattr(crawler, "_fast_calls", lambda robot: None)
    slow, _ = run()
    assert used_fast, "this pymunk offers the C entry points"
    assert fast == slow


def test_an_agent_that_does_not_learn_fails_the_crawler_live_tests(cli, tmp_path):
    from .conftest import variant_folder

    folder = variant_folder("q_buggy", "no_learning", tmp_path / "lazy")
    tests = ("02-live-forwards.json", "03-live-backwards.json")
    for name in tests:
        result = cli(
            "-t",
            os.path.join(ROOT, "test_cases", "q9", name),
            "--student-dir",
            folder,
            "--json",
            "-",
        )
        assert result.returncode == 1
        message = json.loads(result.stdout)["questions"][0]["tests"][0]["message"]
        assert "the greedy policy moves the robot" in message


def test_the_graders_robots_live_and_go_with_no_collection_of_another_thread(monkeypatch):
    """pymunk frees with C calls that release the GIL, so the grader's replayed robots
    must never be left to a collection another thread of the grader may run: none runs
    while they live, and they are collected by the judging thread itself."""
    import gc
    import os

    import pymunk

    from autograder import discovery
    from autograder.kinds import crawler_live
    from autograder.paths import TEST_DIR

    test = discovery.load_test(os.path.join(TEST_DIR, "q9", "02-live-forwards.json"))
    gait = ["arm-up", "hand-down", "arm-down", "hand-up"]
    actions = [gait[i % 4] for i in range(test.data["eval_actions"])]
    real, seen = crawler_live.replay_evaluation, []

    def replay(*args):
        seen.append(gc.isenabled())
        return real(*args)

    class Session:
        hide_expected = False

        def run(self, test, payload):
            return {"actions": actions, "training_bad": []}

    monkeypatch.setattr(crawler_live, "replay_evaluation", replay)
    gc.collect()
    before = sum(isinstance(thing, pymunk.Space) for thing in gc.get_objects())
    crawler_live.grade(test, Session())
    assert seen == [False], "no automatic collection while the grader's robots live"
    assert gc.isenabled()
    after = sum(isinstance(thing, pymunk.Space) for thing in gc.get_objects())
    assert after == before, "the replay's spaces were collected by the judging thread"


def test_a_closed_robot_leaves_nothing_in_its_space_and_a_rebuild_closes_the_old_world():
    """pymunk's finalizers, run in whatever order a collection takes, once crashed the
    worker (SIGSEGV in Space's free): a robot done with is taken apart while all of its
    world lives, so no finalizer finds a part pointing at a freed one."""
    from environments.crawler import CrawlingRobot

    robot = CrawlingRobot()
    first = robot.space
    assert first.bodies and first.shapes and first.constraints
    robot.reset()
    assert robot.space is not first
    assert [list(first.bodies), list(first.shapes), list(first.constraints)] == [[], [], []]
    second = robot.space
    robot.close()
    robot.close()  # twice is fine
    assert not hasattr(robot, "space"), "a closed robot is not driven again"
    assert [list(second.bodies), list(second.shapes), list(second.constraints)] == [[], [], []]


def test_training_and_the_graders_replay_take_their_robots_apart(monkeypatch):
    from autograder.kinds import crawler_live
    from autograder.sandbox.child import Context
    from environments import crawler
    from environments.loading import load_agent_module

    closed = []
    real_close = crawler.CrawlingRobot.close

    def close(robot):
        closed.append(robot.__dict__.get("space") is not None)
        real_close(robot)

    monkeypatch.setattr(crawler.CrawlingRobot, "close", close)
    cls = load_agent_module(os.path.join(ROOT, "reference"), "qlearningAgents").QLearningAgent
    payload = {"agent": AGENT, "steps": 30, "seed": 3, "eval_actions": 5}
    payload["environment"] = ENVIRONMENT
    taken: list = []
    crawler_live.train_and_evaluate(cls, payload, Context(ROOT), taken=taken)
    assert closed.count(True) == 2, "the training robot and the evaluation's"
    closed.clear()
    crawler_live.replay_evaluation(payload["environment"], taken, 5)
    assert closed.count(True) == 1
