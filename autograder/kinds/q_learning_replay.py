"""Q-learning graded by replaying recorded transitions (``QLearningAgent``), and through
the registry's aliases of this module:

- ``approximate_q_replay``: ``ApproximateQAgent`` with a feature extractor, comparing
  the weights at each checkpoint as well;
- ``crawler_replay``: transitions recorded from a seeded run of the simulated crawler
  (``{"type": "crawler", "arm_buckets": 7, "hand_buckets": 9}``). Grading needs no
  physics engine: the recorded rewards are data, so the result is the same on every
  platform and with every version of pymunk.

Each checkpoint (after that many updates) gets a fresh agent, fed the first updates of
the stored ``(state, action, nextState, reward)`` sequence through ``update``; then the
grader reads every Q-value of every state with legal actions, every value and the greedy
actions. A fresh agent each time, because reading can change an agent (a
``util.Counter`` stores a 0 for every pair it is asked about), and an agent the grader
changed could score a mistake as right. The agent's ``random`` module is seeded
(``seed``, 0 by default) before each, so that ties are broken the same way on every run.
With ``act``, ``getAction(state)`` is called before each update, its answer unused: an
agent whose choosing changes what it learns (an exploration agent counting N(s, a) when
it acts, not only when it updates) then differs. With ``in_episodes``, ``startEpisode``
and ``stopEpisode`` are called around each episode (an update that reaches a state
without legal actions ends one): an agent that changes alpha from episode to episode
then differs (the test's ``numTraining`` keeps the classic's training wheels on).
"""

from __future__ import annotations

import random

from autograder import compare
from autograder.errors import GraderError
from autograder.kinds import _common
from autograder.protocol import decode_state


def answer_schema() -> dict:
    return _common.checkpoints_answer(_common.READOUT)


def check(data: dict, where: str) -> None:
    gridworld = _common.check_environment(data["environment"], where)
    _common.check_states(
        data, set(gridworld.getStates()), where, legal=gridworld.getPossibleActions
    )
    check_transitions(data["transitions"], gridworld, where)
    _common.check_update_counts(data, where)


def check_transitions(transitions, mdp, where: str) -> None:
    states = set(mdp.getStates())
    for index, (state, action, next_state, _reward) in enumerate(transitions):
        field = f"transitions[{index}]"
        state, next_state = decode_state(state), decode_state(next_state)
        if state not in states or next_state not in states:
            bad = state if state not in states else next_state
            raise GraderError(f"{bad!r} is not a state of this environment", where, field)
        if action not in mdp.getPossibleActions(state):
            raise GraderError(f"{action!r} is not a legal action in {state!r}", where, field)


def make_agent(ctx, cls, agent_spec: dict, action_fn):
    arguments = {
        "actionFn": action_fn,
        "alpha": agent_spec["alpha"],
        "epsilon": agent_spec.get("epsilon", 0.0),
        "gamma": agent_spec["discount"],
    }
    if "numTraining" in agent_spec:
        arguments["numTraining"] = agent_spec["numTraining"]
    for name in ("extractor", "explorationBonus"):
        if name in agent_spec:
            arguments[name] = agent_spec[name]
    shown = ", ".join(f"{k}={v}" for k, v in arguments.items() if k != "actionFn")
    return ctx.call(f"constructing {cls.__name__}({shown})", lambda: cls(**arguments))


def decoded(transitions) -> list:
    """The recorded transitions with their states as agent code sees them (tuples),
    decoded once per test, not at every checkpoint's replay."""
    return [(decode_state(s), a, decode_state(s2), r) for s, a, s2, r in transitions]


def replay(
    ctx, agent, transitions, start: int, stop: int, act: bool = False, episodes=None
) -> None:
    """Feed ``agent`` the :func:`decoded` ``transitions[start:stop]`` through ``update``;
    with ``act``, ``getAction(state)`` is called before each, as when the agent acts;
    with ``episodes`` (a function telling whether a state ends an episode: it has no
    legal action), ``startEpisode()`` and ``stopEpisode()`` around each episode, as the
    environment loop calls them."""
    doing = _common.Doing("calling update({!r}, {!r}, {!r}, {!r}) (update {})")
    acting = _common.Doing("calling getAction({!r}) (before update {})")
    starting = True
    for index in range(start, stop):
        state, action, next_state, reward = transitions[index]
        if episodes is not None and starting:
            ctx.call(f"calling startEpisode() (before update {index + 1})", agent.startEpisode)
            starting = False
        if act:
            get_action = agent.getAction
            acting.args = (state, index + 1)
            ctx.doing = acting
            get_action(state)
            ctx.doing = None
        update = agent.update
        doing.args = (state, action, next_state, reward, index + 1)
        ctx.doing = doing
        update(state, action, next_state, reward)
        ctx.doing = None
        if episodes is not None and episodes(next_state):
            ctx.call(f"calling stopEpisode() (after update {index + 1})", agent.stopEpisode)
            starting = True


payload = _common.replay_payload


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    mdp = _common.build_environment(payload["environment"])
    transitions = decoded(payload["transitions"])
    outputs = []
    for after in payload["after"]:
        # A fresh agent per checkpoint, fed from the start and read once: reading can
        # change an agent (a util.Counter stores a 0 for every pair read), so an agent
        # that has been read is never fed again.
        random.seed(payload["seed"])
        agent = make_agent(ctx, cls, payload["agent"], mdp.getPossibleActions)
        ends = None
        if payload.get("in_episodes"):
            ends = lambda state: not mdp.getPossibleActions(state)  # noqa: E731
        replay(ctx, agent, transitions, 0, after, payload.get("act", False), ends)
        output = _common.read_agent(agent, ctx, mdp.getStates(), mdp.getPossibleActions)
        if "extractor" in payload["agent"]:
            weights = ctx.call("calling getWeights()", agent.getWeights)
            output["weights"] = _common.read_weights(weights)
        outputs.append(output)
    return {"checkpoints": outputs}


label = _common.after_updates  # a checkpoint's name in messages


grade = _common.checkpoint_grader(
    payload,
    label,
    ("qvalues", "values", "policy", "weights"),
    lambda *failure: mistake_hint(*failure),  # (data, position, outputs, mismatches)
    ("actual", "mismatches"),
)


# -- generation ----------------------------------------------------------------------
def skeleton(data: dict) -> dict:
    return _common.checkpoint_inputs(data)


def expectations(output: dict, tolerance) -> dict:
    expected = _common.expectations(output, tolerance)
    if "weights" in output:
        expected["weights"] = [{"feature": f, "value": w} for f, w in output["weights"]]
    return expected


def generate(data: dict, run) -> dict:
    outputs = run(payload(data))["checkpoints"]
    tolerance = compare.tolerance_of(data)
    for checkpoint, output in zip(data["checkpoints"], outputs):
        checkpoint.update(expectations(output, tolerance))
    return data


# -- hints for common mistakes ---------------------------------------------------------
def exception_hint(error: dict) -> str:
    return _common.lookup_hint(error, "a (state, action) pair")


MISTAKES = {
    "no_future": "your Q-values match an update without the future term: the sample is "
    "reward + discount * V(nextState), not the reward alone",
    "taken": "your Q-values match an update that uses Q(nextState, action), the Q-value of "
    "the action just taken, instead of the best Q-value over nextState's legal actions",
    "current": "your Q-values match an update that uses the value of the current state "
    "instead of the next state's",
    "terminal_counted": "your Q-values match an update that gives TERMINAL_STATE a value "
    "(the value of the state left): a state without legal actions is worth 0",
    "no_discount": "your Q-values match an update that leaves out the discount",
    "alpha_outside": "your Q-values match an update in which alpha weighs the reward "
    "alone: it weighs the whole sample, reward + discount * V(nextState)",
    "swapped": "your Q-values match an update with alpha and (1 - alpha) swapped: "
    "(1 - alpha) weighs the old value, alpha the sample",
    "old_new_swapped": "your Q-values match an update with the old value and the sample "
    "swapped: Q += alpha * (sample - Q), not alpha * (Q - sample)",
    "no_old": "your Q-values match an update whose old value is always 0 (is getQValue "
    "called with (state, action), in that order?): the new value is "
    "(1 - alpha) * Q(state, action) + alpha * sample",
    "value_from_zero": "your Q-values match an update whose V(nextState) is never below "
    "0: in computeValueFromQValues, start the max from the first Q-value, not from 0",
    "reached": "your Q-values match an update that changes Q(nextState, action): update "
    "the pair (state, action) the agent acted from",
    "old_kept_whole": "your Q-values match an update that keeps the whole old value: "
    "Q <- (1 - alpha) * Q + alpha * sample, not Q + alpha * sample",
}


READINGS = {
    "values": "the Q-values are right but the values are not: check computeValueFromQValues",
    "policy": "the Q-values are right but the greedy action is not: check computeActionFromQValues",
    "unchanged": "every Q-value getQValue reads is still 0 after the updates: update must "
    "change the table getQValue reads (an agent that extends QLearningAgent keeps its "
    "Q-values there, not in a second table)",
}


def replayed(data: dict, shared: dict | None) -> tuple:
    """``(the test's MDP, its transitions decoded, a dict for features)``, made once for
    the simulations that share the dict ``shared`` (the known mistakes of one test)."""
    shared = {} if shared is None else shared
    if "mdp" not in shared:
        shared["mdp"] = _common.check_environment(data["environment"], "")
        shared["transitions"] = [
            (decode_state(s), a, decode_state(s2), r) for s, a, s2, r in data["transitions"]
        ]
        shared["features"] = {}
    return shared["mdp"], shared["transitions"], shared["features"]


def simulate(data: dict, variant: str, shared: dict | None = None) -> dict:
    """``{after: Q-values}`` at each checkpoint of a Q-learner with a known mistake
    (``variant``, a key of MISTAKES) or none (any other name); ``shared``: see
    :func:`replayed`."""
    mdp, transitions, _ = replayed(data, shared)
    alpha, gamma = data["agent"]["alpha"], data["agent"]["discount"]
    q: dict = {}

    def value(state):
        actions = mdp.getPossibleActions(state)
        return max((q.get((state, a), 0.0) for a in actions), default=0.0)

    tables, done = {}, 0
    for after in sorted({checkpoint["after"] for checkpoint in data["checkpoints"]}):
        for state, action, next_state, reward in transitions[done:after]:
            future = value(next_state)
            if variant == "taken":
                future = q.get((next_state, action), 0.0)
            elif variant == "current" or (
                variant == "terminal_counted" and not mdp.getPossibleActions(next_state)
            ):
                future = value(state)
            elif variant == "value_from_zero":
                future = max(future, 0.0)
            sample = reward + (1.0 if variant == "no_discount" else gamma) * future
            if variant == "no_future":
                sample = reward
            old = 0.0 if variant == "no_old" else q.get((state, action), 0.0)
            if variant == "swapped":
                new = alpha * old + (1 - alpha) * sample
            elif variant == "old_new_swapped":
                new = old + alpha * (old - sample)
            elif variant == "alpha_outside":
                new = (1 - alpha) * old + alpha * reward + gamma * future
            elif variant == "old_kept_whole":
                new = old + alpha * sample
            else:
                new = (1 - alpha) * old + alpha * sample
            q[(next_state, action) if variant == "reached" else (state, action)] = new
        done = after
        tables[after] = dict(q)
    return tables


def mistake_hint(data: dict, position: int, outputs: list, mismatches) -> str:
    """A hint for the first failing checkpoint (``position``) of ``outputs``: a reading
    that is wrong while the Q-values are right, or the known mistakes whose Q-values the
    agent's match at every checkpoint where they are all numbers, that one included."""
    if any(m.what == "value" for m in mismatches) and not any(
        m.what == "qvalue" for m in mismatches
    ):
        return READINGS["values"]
    if mismatches and all(m.what == "policy" for m in mismatches):
        return READINGS["policy"]
    what = "weights" if data["agent"]["class"] == "ApproximateQAgent" else "qvalues"
    readings, expected = [], []
    for position_, (checkpoint, output) in enumerate(zip(data["checkpoints"], outputs)):
        actual = compare.index_outputs(output)[what]
        if all(isinstance(v, float) for v in actual.values()):
            readings.append((checkpoint["after"], actual))
            expected += [entry["value"] for entry in checkpoint.get(what, [])]
        elif position_ == position:
            return ""
    tolerance = compare.tolerance_of(data)
    # Nothing learnt where something is expected: named only when no known mistake's
    # simulation learns nothing there too (one of them would be as good an explanation).
    learnt = any(not compare.close(0.0, value, tolerance) for value in expected)
    unchanged = learnt and not any(v for _, actual in readings for v in actual.values())
    if data["agent"]["class"] == "ApproximateQAgent":
        known, simulation = WEIGHT_MISTAKES, simulate_weights
    elif data["agent"]["class"] == "QLearningAgent":
        known, simulation = MISTAKES, simulate
    else:  # no simulation with an exploration function
        return READINGS["unchanged"] if unchanged else ""

    shared: dict = {}

    def agrees(variant):
        tables = simulation(data, variant, shared)
        return all(
            compare.close(value, tables[after].get(key, 0.0), tolerance)
            for after, actual in readings
            for key, value in actual.items()
        )

    if agrees("right"):
        return ""  # right where they are numbers: no known mistake explains the failure
    if all(value == 0.0 for _, actual in readings for value in actual.values()):
        if unchanged and what == "qvalues" and not any(agrees(variant) for variant in known):
            return READINGS["unchanged"]
        return ""  # a mistake that learns nothing here is no explanation
    matches = [hint for variant, hint in known.items() if agrees(variant)]
    prefix = f"your {'weights' if what == 'weights' else 'Q-values'} match "
    if len(matches) > 1:
        return f"{prefix}more than one known mistake: " + "; or ".join(
            m.removeprefix(prefix) for m in matches
        )
    return matches[0] if matches else ""


WEIGHT_MISTAKES = {
    "no_value": "your weights match an update that leaves out the feature's value: "
    "w[f] += alpha * difference * f(state, action)",
    "value_squared": "your weights match an update that multiplies by the feature's value "
    "twice: w[f] += alpha * difference * f(state, action), once",
    "assign": "your weights match an update that replaces each weight by the step: "
    "w[f] += alpha * difference * f(state, action) moves it from where it was",
    "no_future": "your weights match an update without the future term: the difference "
    "is reward + discount * V(nextState) - Q(state, action)",
    "no_discount": "your weights match an update that leaves out the discount",
    "moving_difference": "your weights match an update that computes the difference again "
    "after each weight moves: compute it once, before the loop over the features",
}


def simulate_weights(data: dict, variant: str, shared: dict | None = None) -> dict:
    """``{after: weights}`` at each checkpoint of approximate Q-learning with a known
    mistake (a key of WEIGHT_MISTAKES) or none, with the test's feature extractor;
    ``shared``: see :func:`replayed` (the features of a state and action are kept there)."""
    from environments.classic import featureExtractors

    mdp, transitions, memo = replayed(data, shared)
    extractor = getattr(featureExtractors, data["agent"]["extractor"])()
    alpha, gamma = data["agent"]["alpha"], data["agent"]["discount"]
    if variant == "no_discount":
        gamma = 1.0
    weights: dict = {}

    def features_of(state, action):
        key = (state, action)
        if key not in memo:
            memo[key] = extractor.getFeatures(state, action)
        return memo[key]

    def q_value(state, action):
        return sum(weights.get(f, 0.0) * v for f, v in features_of(state, action).items())

    tables, done = {}, 0
    for after in sorted({checkpoint["after"] for checkpoint in data["checkpoints"]}):
        for state, action, next_state, reward in transitions[done:after]:
            future = max(
                (q_value(next_state, a) for a in mdp.getPossibleActions(next_state)), default=0.0
            )
            target = reward + (0.0 if variant == "no_future" else gamma * future)
            difference = target - q_value(state, action)
            for feature, value in features_of(state, action).items():
                if variant == "moving_difference":
                    difference = target - q_value(state, action)
                step = {"no_value": 1.0, "value_squared": value * value}.get(variant, value)
                kept = 0.0 if variant == "assign" else weights.get(feature, 0.0)
                weights[feature] = kept + alpha * difference * step
        done = after
        tables[after] = dict(weights)
    return tables


def mistakes_caught(data: dict) -> dict:
    """``{mistake: caught}`` for the known mistakes of the test's agent: caught when at some
    checkpoint a Q-value (or weight) the test stores differs, beyond the tolerance,
    between the mistake's simulation and the right one."""
    if data["agent"]["class"] == "ApproximateQAgent":
        known, simulation, field = WEIGHT_MISTAKES, simulate_weights, "weights"
    elif data["agent"]["class"] == "QLearningAgent":
        known, simulation, field = MISTAKES, simulate, "qvalues"
    else:
        return {}
    tolerance = compare.tolerance_of(data)
    stored = {
        checkpoint["after"]: [
            decode_state(entry["feature"])
            if field == "weights"
            else (decode_state(entry["state"]), entry["action"])
            for entry in checkpoint.get(field, [])
        ]
        for checkpoint in data["checkpoints"]
    }
    shared: dict = {}
    right = simulation(data, "right", shared)

    def caught(tables):
        return any(
            not compare.close(tables[after].get(key, 0.0), right[after].get(key, 0.0), tolerance)
            for after, keys in stored.items()
            for key in keys
        )

    return {name: caught(simulation(data, name, shared)) for name in known}


def from_spec(spec: dict) -> dict:
    """A test's inputs from a generator spec: ``record`` explores the gridworld
    (``{"seed": S, "steps": N}``) unless ``transitions`` are given; checkpoints may be
    update counts or ``"end"``."""
    from autograder.instructor.recording import record_gridworld

    data = dict(spec)
    record = data.pop("record", None)
    if record is not None and data["environment"].get("type") == "crawler":
        from autograder.instructor.recording import record_crawler
        from environments.crawler import physics_version

        data["transitions"] = record_crawler(data["environment"], record["seed"], record["steps"])
        data["recorded_with"] = physics_version()
    elif record is not None:
        mdp = _common.check_gridworld(data["environment"], "spec")
        data["transitions"] = record_gridworld(mdp, record["seed"], record["steps"])
    count = len(data["transitions"])
    data["checkpoints"] = [
        {"after": count if cp == "end" else cp} if not isinstance(cp, dict) else cp
        for cp in data["checkpoints"]
    ]
    return data
