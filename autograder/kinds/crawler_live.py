"""Q-learning on the live crawler: the student's agent learns by acting on the
simulated robot, then its greedy policy is run from a fresh reset in a separate
environment.

The agent's ``random`` module is seeded with ``seed``; the physics has no randomness.
Training takes ``steps`` actions with epsilon-greedy ``getAction`` and
``observeTransition``; the evaluation takes ``eval_actions`` greedy actions
(``getPolicy``) and measures the average velocity (displacement per action). With
``invert_reward`` the agent is rewarded for moving backwards. The test passes when the
velocity in the rewarded direction reaches ``min_velocity``. The worker answers the
actions of the evaluation; the grader replays them on its own robot (the physics is
deterministic) and measures the velocity itself.
"""

from __future__ import annotations

import gc
import random

from autograder.display import describe_output
from autograder.errors import GraderError
from autograder.kinds import _common, q_learning_replay
from autograder.protocol import encode_action
from autograder.results import Outcome, TestFailed

PROGRESS_EVERY = 64  # training steps between progress reports (each a few ms)


def answer_schema() -> dict:
    return {
        "type": "object",
        "properties": {
            "actions": {"type": "array", "items": _common.ACTION},
            # [the illegal action getAction chose while training], or []
            "training_bad": {"type": "array", "items": _common.ACTION, "maxItems": 1},
        },
        "required": ["actions", "training_bad"],
    }


def check(data: dict, where: str) -> None:
    if data["min_velocity"] <= 0:
        raise GraderError(
            "must be positive (the speed in the rewarded direction)", where, "min_velocity"
        )


def payload(data: dict) -> dict:
    keys = ("environment", "agent", "steps", "seed", "eval_actions")
    return {key: data[key] for key in keys}


def train_and_evaluate(cls, payload: dict, ctx, curve_every: int = 0, taken=None):
    """Train on one robot, evaluate greedily on another; (velocity, curve, bad action).
    The evaluation's actions go to the list ``taken``. Both robots are taken apart at
    the end (:meth:`CrawlingRobot.close`), whatever agent code still holds of them."""
    robots: list = []  # every robot made, taken apart however the run ends
    try:
        return _train_and_evaluate(cls, payload, ctx, curve_every, taken, robots)
    finally:
        for robot in robots:
            robot.close()


def _train_and_evaluate(cls, payload: dict, ctx, curve_every, taken, robots: list):
    from environments.crawler import CrawlerStateSpace, CrawlingRobot, CrawlingRobotEnvironment

    environment = payload["environment"]
    space = CrawlerStateSpace(environment["arm_buckets"], environment["hand_buckets"])
    invert = environment.get("invert_reward", False)
    random.seed(payload["seed"])
    robots.append(CrawlingRobot(space))
    env = CrawlingRobotEnvironment(robots[-1], invert_reward=invert)
    spec = dict(payload["agent"])
    spec.setdefault("numTraining", 10**9)  # the crawler has no episodes to count
    agent = q_learning_replay.make_agent(ctx, cls, spec, env.getPossibleActions)
    curve: list = []
    window = 0.0
    steps = payload["steps"]
    legal_actions = env.getPossibleActions
    # What the worker is doing, for a report of an error or a time-out: the texts of the
    # 63 states and their transitions, made once each instead of at every step.
    calling_get: dict = {}
    calling_observe: dict = {}
    for step in range(1, steps + 1):
        state = env.getCurrentState()
        doing = calling_get.get(state)
        if doing is None:
            doing = calling_get[state] = f"calling getAction({state!r})"
        action = ctx.call(doing, agent.getAction, state)
        if action not in legal_actions(state):
            return None, curve, encode_action(action)
        next_state, reward = env.doAction(action)
        if type(action) is str:
            doing = calling_observe.get((state, action))
            if doing is None:
                doing = calling_observe[(state, action)] = (
                    f"calling observeTransition({state!r}, {action!r}, {next_state!r}, ...)"
                )
        else:  # equal to a legal action, but agent code's object: its own repr
            doing = f"calling observeTransition({state!r}, {action!r}, {next_state!r}, ...)"
        ctx.call(doing, agent.observeTransition, state, action, next_state, reward)
        window += reward
        if step % PROGRESS_EVERY == 0 or step == steps:
            _common.progress(ctx, step, steps, "step")
        if curve_every and step % curve_every == 0:
            curve.append({"step": step, "velocity": window / curve_every})
            window = 0.0
    robots.append(CrawlingRobot(space))
    evaluation = CrawlingRobotEnvironment(robots[-1])
    start = evaluation.crawlingRobot.x
    for _ in range(payload["eval_actions"]):
        state = evaluation.getCurrentState()
        action = ctx.call(f"calling getPolicy({state!r})", agent.getPolicy, state)
        if taken is not None:
            taken.append(encode_action(action))
        if action not in evaluation.getPossibleActions(state):
            return None, curve, encode_action(action)
        evaluation.doAction(action)
    velocity = (evaluation.crawlingRobot.x - start) / payload["eval_actions"]
    return velocity, curve, None


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    taken: list = []
    velocity, _, bad = train_and_evaluate(cls, payload, ctx, taken=taken)
    training_bad = [bad] if velocity is None and not taken else []
    return {"actions": taken, "training_bad": training_bad}


def replay_evaluation(environment: dict, actions: list, count: int):
    """In the grader: the evaluation's ``actions`` replayed on a fresh robot: the average
    velocity, or ``(None, the illegal action)``. TestFailed when the actions are not
    what an evaluation of ``count`` actions takes."""
    from environments.crawler import CrawlerStateSpace, CrawlingRobot, CrawlingRobotEnvironment

    space = CrawlerStateSpace(environment["arm_buckets"], environment["hand_buckets"])
    robot = CrawlingRobotEnvironment(CrawlingRobot(space))
    try:
        return _replay(robot, actions, count)
    finally:
        robot.crawlingRobot.close()


def _replay(robot, actions: list, count: int):
    start = robot.crawlingRobot.x
    for step, action in enumerate(actions if len(actions) <= count else ()):
        state = robot.getCurrentState()
        if isinstance(action, dict) or action not in robot.getPossibleActions(state):
            if step == len(actions) - 1:
                return None, action
            break
        robot.doAction(action)
    else:
        if len(actions) == count:
            return (robot.crawlingRobot.x - start) / count, None
    raise TestFailed(
        f"your agent's answer lists {len(actions)} greedy actions where the evaluation takes "
        f"{count}"
    )


# The grader steps the physics itself to judge (replay_evaluation): no request goes to
# the worker meanwhile (design note 88), since a thread of the grader that runs while
# Chipmunk steps, without the GIL, may collect an earlier robot and abort the grader.
JUDGED_ALONE = True


def grade(test, session) -> Outcome:
    data = test.data
    result = session.run(test, payload(data))
    backwards = data["environment"].get("invert_reward", False)
    direction = "backwards" if backwards else "forwards"
    if result["training_bad"]:
        velocity, bad = None, result["training_bad"][0]
    else:
        # pymunk frees an object with C calls that release the GIL, so a robot left to
        # the collector could be freed by another thread of the grader (the reader of the
        # worker's messages) while this one steps or frees the same space: Chipmunk then
        # aborts the grader. No collection runs while the grader's robots live, and they
        # are collected here, by this thread, before any other may collect.
        collecting = gc.isenabled()
        gc.disable()
        try:
            velocity, bad = replay_evaluation(
                data["environment"], result["actions"], data["eval_actions"]
            )
        finally:
            gc.collect()
            if collecting:
                gc.enable()
    if velocity is None:
        return Outcome(
            False,
            f"the agent chose {describe_output(bad, 'a string')}, which is not a legal action "
            "of the crawler",
        )
    speed = -velocity if backwards else velocity
    # The grader's own measurement, for a course's leaderboard (autograder.course).
    details = {"measures": {"crawler_speed_backwards" if backwards else "crawler_speed": speed}}
    if speed >= data["min_velocity"]:
        return Outcome(True, details=details)
    wanted = "" if session.hide_expected else f" (at least {data['min_velocity']:g} is needed)"
    return Outcome(
        False,
        f"after {data['steps']} actions of learning, the greedy policy moves the robot "
        f"{velocity:+.2f} units per action, rewarded for crawling {direction}{wanted}",
        details=details,
    )
