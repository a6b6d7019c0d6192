"""Approximate Q-learning on Pac-Man, replayed: transitions recorded from Pac-Man games
fed to the student's ``ApproximateQAgent`` (with ``SimpleExtractor``); the weights are
compared at checkpoints. Exact and fast, with no win-rate noise.

The file holds every state in full (``states``: each agent's position, direction and
scared timer, the food, the capsules, the score, and ``result`` for a won or lost state;
the board is ``environment.layout``), and the transitions as ``[state index, action,
next state index, reward]``, so a state shared by two transitions is written once. One
agent is fed the transitions in order through ``update``; each checkpoint reads
``getWeights()`` after that many updates. A spec's ``record`` plays games with a
built-in Pac-Man agent (``environments.pacman.learning.record_transitions``).

A failing checkpoint is compared, in the grader, with the weights of updates that make
the known mistakes, computed with the trusted ``SimpleExtractor``; a match gives a hint.
"""

from __future__ import annotations

import json
import random

from autograder import compare
from autograder.errors import GraderError
from autograder.kinds import _common, _pacman
from environments.pacman import engine  # loaded before a worker gives up root

CHECKPOINT = {
    "type": "object",
    "properties": {"weights": _common.pairs(_common.FEATURE, _common.NUMBER)},
    "required": ["weights"],
}


def answer_schema() -> dict:
    return _common.checkpoints_answer(CHECKPOINT)


def decoded_states(data: dict, where: str = "") -> list:
    """The GameStates of the file, or a GraderError naming the state and its field."""
    board = _pacman.board_of(data["environment"], where)
    ghosts = _pacman.num_ghosts(data["environment"])
    states = []
    for index, record in enumerate(data["states"]):
        try:
            states.append(engine.state_from_record(record, board, ghosts))
        except engine.RecordError as error:
            raise GraderError(
                str(error).split(": ", 1)[-1], where, f"states[{index}].{error.field}"
            ) from None
    return states


def check(data: dict, where: str) -> None:
    states = decoded_states(data, where)
    for index, (first, action, second, _reward) in enumerate(data["transitions"]):
        field = f"transitions[{index}]"
        for position in (first, second):
            if not 0 <= position < len(states):
                raise GraderError(f"no state {position} (there are {len(states)})", where, field)
        legal = states[first].getLegalActions(0)
        if action not in legal:
            raise GraderError(
                f"{action!r} is not a legal action of Pac-Man in state {first} "
                f"(legal: {', '.join(legal) or 'none'})",
                where,
                field,
            )
    _common.check_update_counts(data, where)


def payload(data: dict) -> dict:
    return {**_common.replay_payload(data), "states": data["states"]}


class _BoardText:
    """The board of the file's state ``index``, as the payload records it, when an
    error's message reads it: never the GameState agent code was given (it may have
    changed that object, or broken it)."""

    __slots__ = ("payload", "index")

    def __init__(self, payload: dict):
        self.payload = payload
        self.index = 0

    def __str__(self) -> str:
        environment = self.payload["environment"]
        state = engine.state_from_record(
            self.payload["states"][self.index],
            _pacman.board_of(environment),
            _pacman.num_ghosts(environment),
        )
        return str(state)


def work(payload: dict, ctx) -> dict:
    random.seed(payload["seed"])
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    states = decoded_states(payload)
    transitions = payload["transitions"]

    def fresh():
        return _pacman.make_agent(ctx, cls, payload["agent"], 0)

    agent, done, outputs = fresh(), 0, []
    # The call's note (with the board's text) is made only when an error reads it.
    doing = _common.Doing(
        "calling update(state {0}, {1!r}, state {2}, {3!r}) (update {4}); state {0}:\n{5}\n"
    )
    board = _BoardText(payload)
    for after in payload["after"]:
        if after < done:  # checkpoints out of order: start a fresh agent
            agent, done = fresh(), 0
        for index in range(done, after):
            first, action, second, reward = transitions[index]
            update = agent.update
            board.index = first
            doing.args = (first, action, second, reward, index + 1, board)
            ctx.doing = doing
            update(states[first], action, states[second], reward)
            ctx.doing = None
        done = after
        weights = ctx.call("calling getWeights()", agent.getWeights)
        outputs.append({"weights": _common.read_weights(weights)})
    return {"checkpoints": outputs}


label = _common.after_updates  # a checkpoint's name in messages


grade = _common.checkpoint_grader(
    payload, label, ("weights",), lambda data, _at, outputs, _diff: mistake_hint(data, outputs)
)


# -- generation ----------------------------------------------------------------------
def skeleton(data: dict) -> dict:
    return _common.checkpoint_inputs(data)


def from_spec(spec: dict) -> dict:
    """``record``: ``{"seed", "games", "pacman" (RandomAgent by default), "limit"}``;
    checkpoints may be update counts or ``"end"``."""
    from environments.pacman import engine, learning

    data = dict(spec)
    record = data.pop("record", None)
    if record is not None:
        board = _pacman.board_of(data["environment"], "spec")
        recorded = learning.record_transitions(
            board,
            record["games"],
            record["seed"],
            pacman=record.get("pacman", "RandomAgent"),
            ghost=_pacman.ghost_type(data["environment"]),
            num_ghosts=_pacman.num_ghosts(data["environment"]),
            limit=record.get("limit", 400),
        )
        index: dict = {}
        states: list = []
        transitions: list = []
        for before, action, after, reward in recorded:
            positions = []
            for state in (before, after):
                record_of = engine.state_to_record(state)
                key = json.dumps(record_of, sort_keys=True)
                if key not in index:
                    index[key] = len(states)
                    states.append(record_of)
                positions.append(index[key])
            transitions.append([positions[0], action, positions[1], reward])
        data["states"], data["transitions"] = states, transitions
    count = len(data["transitions"])
    data["checkpoints"] = [
        {"after": count if cp == "end" else cp} if not isinstance(cp, dict) else cp
        for cp in data["checkpoints"]
    ]
    return data


def generate(data: dict, run) -> dict:
    outputs = run(payload(data))["checkpoints"]
    for checkpoint, output in zip(data["checkpoints"], outputs):
        weights = [[feature, value] for feature, value in output["weights"]]
        for _, value in weights:
            if not isinstance(value, float):
                raise ValueError(f"the reference returned a weight that is not a number: {value}")
        checkpoint["weights"] = [{"feature": f, "value": w} for f, w in weights]
    return data


def hidden_variant(data: dict, rng) -> dict:
    """A hidden sibling: transitions recorded from other games on the same board."""
    spec = skeleton(data)
    spec.pop("states", None)
    spec.pop("transitions", None)
    count = len(data["transitions"])
    spec["record"] = {
        "seed": rng.randrange(10**9),
        "games": rng.randint(2, 5),
        "pacman": rng.choice(["RandomAgent", "GreedyAgent"]),
        "limit": max(20, count),
    }
    spec["checkpoints"] = [1, 2, 3, max(4, count // 3), "end"]
    return spec


# -- hints for common mistakes ---------------------------------------------------------
def exception_hint(error: dict) -> str:
    return _common.lookup_hint(error, "a feature")


MISTAKES = {
    "per_feature": "your weights match an update that computes the difference again for each "
    "feature, after moving the weights before it: compute it once, with the weights as they "
    "were before this update",
    "no_feature_value": "your weights match an update that leaves out the feature's value: "
    "w[f] += alpha * difference * f(state, action) (SimpleExtractor divides every feature by "
    "10, so a step without it is ten times too long)",
    "end_counted": "your weights match an update that counts a value for the state that ends "
    "the game (a win or a loss): there nextState has no legal actions, and its value is 0",
    "no_discount": "your weights match an update that leaves out the discount",
}


def simulate(data: dict, variant: str | None, shared: dict | None = None) -> list:
    """The weights at every checkpoint of an approximate Q-learner with a known mistake
    (or none, for ``variant`` None), computed with the trusted SimpleExtractor.
    ``shared``: a dict the simulations of one test share (its states, their features)."""
    from environments.classic.featureExtractors import SimpleExtractor

    shared = {} if shared is None else shared
    if "states" not in shared:
        shared["states"], shared["features"] = decoded_states(data), {}
    extractor = SimpleExtractor()
    states = shared["states"]
    alpha, gamma = data["agent"]["alpha"], data["agent"]["discount"]
    if variant == "no_discount":
        gamma = 1.0
    memo: dict = shared["features"]  # (state's index, action) -> its features

    def features(state_index, action):
        key = (state_index, action)
        if key not in memo:
            memo[key] = dict(extractor.getFeatures(states[state_index], action))
        return memo[key]

    def q_value(weights, state_index, action):
        return sum(weights.get(f, 0.0) * v for f, v in features(state_index, action).items())

    def update(weights, first, action, second, reward):
        actions = states[second].getLegalActions(0)
        if not actions and variant == "end_counted":
            actions = states[first].getLegalActions(0)

        def difference():
            future = max((q_value(weights, second, a) for a in actions), default=0.0)
            return reward + gamma * future - q_value(weights, first, action)

        once = difference()
        for feature, value in features(first, action).items():
            # per_feature: everything again, with the weights moved so far
            step = difference() if variant == "per_feature" else once
            if variant != "no_feature_value":
                step *= value
            weights[feature] = weights.get(feature, 0.0) + alpha * step

    results: list = []
    weights: dict = {}
    done = 0
    transitions = data["transitions"]
    for checkpoint in data["checkpoints"]:
        after = checkpoint["after"]
        if after < done:
            weights, done = {}, 0
        for first, action, second, reward in transitions[done:after]:
            update(weights, first, action, second, reward)
        done = after
        results.append(dict(weights))
    return results


def mistake_hint(data: dict, outputs: list) -> str:
    """The known mistake whose weights the answer has at every checkpoint, or ""."""
    if data["agent"].get("extractor") != "SimpleExtractor":
        return ""
    actual = [compare.index_outputs(output)["weights"] for output in outputs]
    if not all(isinstance(v, float) for table in actual for v in table.values()):
        return ""
    tolerance = compare.tolerance_of(data)
    matches: list = []
    shared: dict = {}  # what the simulations share
    for variant, hint in MISTAKES.items():
        simulated = simulate(data, variant, shared)
        if all(
            compare.close(table.get(f, 0.0), w, tolerance)
            for table, expected in zip(actual, simulated)
            for f, w in expected.items()
        ) and any(simulated):
            matches.append(hint)
    if len(matches) > 1:
        return "your weights match more than one known mistake: " + "; or ".join(
            m.removeprefix("your weights match ") for m in matches
        )
    return matches[0] if matches else ""
