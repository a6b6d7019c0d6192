"""Live Q-learning on a gridworld: the agent acts, explores and learns on its own.

The agent is trained for ``episodes`` episodes with epsilon-greedy ``getAction`` on the
noisy gridworld (each episode capped at ``max_steps`` steps), its ``random`` module
seeded with ``seed`` and the environment drawing from its own ``random.Random(seed + 1)``.
Then its greedy policy (``getPolicy``) is followed from the start ``rollouts`` times on
the same grid without noise; the test passes when every rollout ends at the ``goal``
exit. The episode count was chosen by ``bench/live_calibration.py`` so that correct
agents pass for every seed tried, with a wide margin. The worker answers only the
actions each rollout took; the grader walks them on its own grid, so where a rollout
ends is the grader's finding, not the worker's word.
"""

from __future__ import annotations

import random

from autograder.display import describe_output, show_state
from autograder.errors import GraderError
from autograder.kinds import _common, q_learning_replay
from autograder.protocol import decode_state, encode_action
from autograder.results import Outcome, TestFailed


def answer_schema() -> dict:
    return {
        "type": "object",
        "properties": {
            "rollouts": {"type": "array", "items": {"type": "array", "items": _common.ACTION}},
        },
        "required": ["rollouts"],
    }


def check(data: dict, where: str) -> None:
    gridworld = _common.check_gridworld(data["environment"], where)
    goal = decode_state(data["goal"])
    if not gridworld.is_exit(goal):
        raise GraderError(f"{goal!r} is not an exit of this grid", where, "goal")


def payload(data: dict) -> dict:
    keys = ("environment", "agent", "episodes", "max_steps", "seed", "rollouts")
    return {key: data[key] for key in keys if key in data}


def greedy_path(agent, ctx, mdp, start, limit, actions=None):
    """The states the greedy policy visits from ``start`` on ``mdp`` (noise-free), and
    the illegal action it chose (or None); the actions it took go to ``actions``."""
    path = [start]
    state = start
    for _ in range(limit):
        action = ctx.call(f"calling getPolicy({state!r})", agent.getPolicy, state)
        if actions is not None:
            actions.append(encode_action(action))
        if action not in mdp.getPossibleActions(state):
            return path, encode_action(action)
        (state, _), *_ = mdp.getTransitionStatesAndProbs(state, action)
        if mdp.isTerminal(state):
            return path, None
        path.append(state)
    return path, None


def train(agent, ctx, environment, episodes, max_steps, after_episode=None):
    for episode in range(episodes):
        ctx.call("calling startEpisode()", agent.startEpisode)
        environment.reset()
        for _ in range(max_steps):
            state = environment.getCurrentState()
            if not environment.getPossibleActions(state):
                break
            action = ctx.call(f"calling getAction({state!r})", agent.getAction, state)
            if action not in environment.getPossibleActions(state):
                raise _common_error(
                    f"getAction({state!r}) returned "
                    f"{describe_output(encode_action(action), 'a string')}, which is not a legal "
                    "action there"
                )
            next_state, reward = environment.doAction(action)
            ctx.call(
                f"calling observeTransition({state!r}, {action!r}, {next_state!r}, {reward!r})",
                agent.observeTransition,
                state,
                action,
                next_state,
                reward,
            )
        ctx.call("calling stopEpisode()", agent.stopEpisode)
        _common.progress(ctx, episode + 1, episodes, "episode")
        if after_episode is not None:
            after_episode(episode + 1)


def _common_error(message):
    from autograder.errors import StudentError

    return StudentError("wrong_action", message)


def run_live(cls, payload: dict, ctx, after_episode=None, taken=None):
    """Train and roll out: ``(path, bad)`` per rollout; the actions of each go to
    ``taken`` (a list of lists). ``after_episode(n, rollouts)`` is for calibration only."""
    from environments.gridworld import GridworldEnvironment

    random.seed(payload["seed"])
    mdp = _common.build_gridworld(payload["environment"])
    plain = _common.build_gridworld({**payload["environment"], "noise": 0.0})
    environment = GridworldEnvironment(mdp, rng=random.Random(payload["seed"] + 1))
    spec = dict(payload["agent"])
    spec.setdefault("numTraining", payload["episodes"])
    agent = q_learning_replay.make_agent(ctx, cls, spec, environment.getPossibleActions)
    limit = 2 * len(mdp.getStates())

    def rollouts(record=None):
        walks = []
        for _ in range(payload.get("rollouts", 5)):
            actions = [] if record is not None else None
            walks.append(greedy_path(agent, ctx, plain, mdp.getStartState(), limit, actions))
            if record is not None:
                record.append(actions)
        return walks

    hook = None
    if after_episode is not None:

        def hook(n):
            after_episode(n, rollouts())

    train(agent, ctx, environment, payload["episodes"], payload.get("max_steps", 200), hook)
    return rollouts(taken)


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    taken: list = []
    run_live(cls, payload, ctx, taken=taken)
    return {"rollouts": taken}


def walk(mdp, start, actions: list):
    """Follow ``actions`` (a rollout as the worker answered it) from ``start`` on the
    noise-free ``mdp``: ``(path, bad)`` as :func:`greedy_path` finds them, or TestFailed
    when the actions are not what a greedy walk takes (too many, or stopping early)."""
    limit = 2 * len(mdp.getStates())
    path, state = [start], start
    for step, action in enumerate(actions):
        last = step == len(actions) - 1
        if isinstance(action, dict) or action not in mdp.getPossibleActions(state):
            if not last:
                break
            return path, action
        (state, _), *_ = mdp.getTransitionStatesAndProbs(state, action)
        if mdp.isTerminal(state):
            if not last:
                break
            return path, None
        path.append(state)
    else:
        if len(actions) == limit:
            return path, None
    raise TestFailed(
        f"your agent's answer lists a rollout of {len(actions)} actions that no greedy walk "
        f"takes (a walk stops at an exit, at an illegal action or after {limit} steps)"
    )


def describe_exit(mdp, state) -> str:
    reward = mdp.cell(*state)
    shown = f"{reward:+g}"
    return f"the {shown} exit at {show_state(state)}"


def reached(path, mdp):
    last = path[-1]
    return last if mdp.is_exit(last) else None


def walks(data: dict, result: dict):
    """The ``(path, bad)`` of every rollout the test asks for, walked by the grader."""
    environment = data["environment"]
    plain = _common.check_gridworld({**environment, "noise": 0.0}, "")
    asked = [None] * data.get("rollouts", 5)
    rollouts = result["rollouts"]
    _common.require_items(asked, rollouts, "rollout", lambda i: f"greedy walk {i + 1}")
    return [walk(plain, plain.getStartState(), actions) for actions in rollouts]


def grade(test, session) -> Outcome:
    data = test.data
    result = session.run(test, payload(data))
    mdp = _common.check_gridworld(data["environment"], "")
    goal = decode_state(data["goal"])
    start = show_state(mdp.getStartState())
    for path, bad in walks(data, result):
        end = reached(path, mdp)
        if end == goal and bad is None:
            continue
        trail = " -> ".join(show_state(s) for s in path[:12])
        if len(path) > 12:
            trail += " -> ..."
        prefix = f"after {data['episodes']} episodes of learning, the greedy policy from {start}"
        if bad is not None:
            shown = describe_output(bad, "a string")
            what = f"chooses {shown}, not a legal action, at {show_state(path[-1])}"
        elif end is None:
            what = "never reaches an exit (it walks in circles)"
        else:
            what = f"goes to {describe_exit(mdp, end)}"
        told = "" if session.hide_expected else f" instead of {describe_exit(mdp, goal)}"
        return Outcome(False, f"{prefix} {what}{told}; its path: {trail}")
    return Outcome(True)
