"""Epsilon-greedy exploration (``QLearningAgent.getAction``), checked statistically.

After the stored transitions are replayed, ``getAction`` is called ``calls_per_state``
times in each listed state (each with a unique greedy action). A correct agent takes a
non-greedy action with probability ``epsilon * (k - 1) / k`` (k legal actions: a random
action is drawn from all of them, the greedy one included), so the total number of
non-greedy choices is binomial. The test passes when it lies within ``bounds``, computed
when the test was generated so that a correct agent fails with probability at most
``bounds.false_failure_probability``, and when each action, where it is not greedy, is
chosen as often as a uniform draw chooses it (:func:`uniform_failure`). A test may also
list ``ties``: states whose best actions tie (none of them ever updated); each tied
action must be chosen at least ``min_each`` times, as an agent that breaks ties at
random does but with a stated probability. The agent's ``random`` module is seeded
with ``seed`` first, so a run is reproducible.
"""

from __future__ import annotations

import random

from autograder import compare
from autograder.display import describe_output, show_state
from autograder.kinds import _common, q_learning_replay
from autograder.protocol import decode_state, encode_action, encode_state
from autograder.results import Outcome, TestFailed
from autograder.stats import binomial_bounds, tail_probability

ALPHA = 1e-6  # the false-failure probability each test is generated with


def answer_schema() -> dict:
    return {
        "anyOf": [
            {
                "type": "object",
                "properties": {
                    "greedy": _common.pairs(_common.STATE, _common.ACTION),
                    "counts": _common.pairs(
                        _common.STATE,
                        {
                            "type": "object",
                            "propertyNames": _common.TEXT,
                            "additionalProperties": {"type": "integer", "minimum": 0},
                        },
                    ),
                },
                "required": ["greedy", "counts"],
            },
            _common.READOUT,  # generation: the Q-values after the replay, to choose the states
        ]
    }


def check(data: dict, where: str) -> None:
    gridworld = _common.check_gridworld(data["environment"], where)
    q_learning_replay.check_transitions(data["transitions"], gridworld, where)
    known = set(gridworld.getStates())
    from autograder.errors import GraderError

    for name, entries in (("states", data["states"]), ("ties.states", tie_entries(data))):
        for index, entry in enumerate(entries):
            if decode_state(entry["state"]) not in known:
                field = f"{name}[{index}].state"
                raise GraderError("not a state of this environment", where, field)


def tie_entries(data: dict) -> list:
    return data.get("ties", {}).get("states", [])


def payload(data: dict, with_counts: bool = True) -> dict:
    return {
        "environment": data["environment"],
        "agent": data["agent"],
        "transitions": data["transitions"],
        "seed": data.get("seed", 0),
        "states": [entry["state"] for entry in data["states"] + tie_entries(data)]
        if with_counts
        else None,
        "calls": data.get("calls_per_state", 0),
    }


def work(payload: dict, ctx) -> dict:
    random.seed(payload["seed"])
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    mdp = _common.build_gridworld(payload["environment"])
    agent = q_learning_replay.make_agent(ctx, cls, payload["agent"], mdp.getPossibleActions)
    transitions = q_learning_replay.decoded(payload["transitions"])
    q_learning_replay.replay(ctx, agent, transitions, 0, len(transitions))
    if payload["states"] is None:  # generation: the Q-values, to choose the states
        return _common.read_agent(agent, ctx, mdp.getStates(), mdp.getPossibleActions)
    greedy = [
        [
            shown,
            encode_action(
                ctx.call(
                    f"calling getPolicy({decode_state(shown)!r})",
                    agent.getPolicy,
                    decode_state(shown),
                )
            ),
        ]
        for shown in payload["states"]
    ]
    random.seed(payload["seed"])
    counts = []
    doing = _common.Doing("calling getAction({!r})")
    for shown in payload["states"]:
        state = decode_state(shown)
        doing.args = (state,)
        tally: dict = {}
        for _ in range(payload["calls"]):
            method = agent.getAction
            ctx.doing = doing
            action = method(state)
            ctx.doing = None
            key = action if isinstance(action, str) else _not_an_action_name(action)
            tally[key] = tally.get(key, 0) + 1
        counts.append([shown, tally])
    return {"counts": counts, "greedy": greedy}


def _not_an_action_name(action) -> str:
    """A tally's key for an action that is not a string: one that no action's name can
    be, whatever the object's repr says (a repr of "north" is not the action north)."""
    encoded = encode_action(action)
    if encoded is None:
        return "None"
    return f"{encoded['repr']} (a {encoded['__type__']}, not a string)"


def answered(data: dict, result: dict, what: str) -> dict:
    """The answer's entries of ``what`` ("greedy" or "counts"), one per listed state, by
    state; TestFailed naming the first listed state the answer lacks."""
    if "greedy" not in result:
        raise TestFailed("your agent's answer lacks the greedy actions and the counts")
    table = {decode_state(shown): entry for shown, entry in result[what]}
    for entry in data["states"] + tie_entries(data):
        state = decode_state(entry["state"])
        if state not in table:
            noun = "greedy action" if what == "greedy" else "count of getAction's choices"
            raise TestFailed(f"your agent's answer lacks the {noun} at {show_state(state)}")
    return table


def grade(test, session) -> Outcome:
    data = test.data
    result = session.run(test, payload(data))
    greedy_of = {
        decode_state(e["state"]): set(e["greedy"]) for e in data["states"] + tie_entries(data)
    }
    tied = {decode_state(e["state"]) for e in tie_entries(data)}
    greedy = answered(data, result, "greedy")
    tallies = answered(data, result, "counts")
    mdp = _common.check_gridworld(data["environment"], "")
    for state in greedy_of:
        action = greedy[state]
        if isinstance(action, dict) or action not in greedy_of[state]:
            expected = " or ".join(sorted(greedy_of[state]))
            told = "" if session.hide_expected else f", not {expected}"
            return Outcome(
                False,
                f"after the replay, the greedy action at {show_state(state)} is "
                f"{describe_output(action, 'a string')}{told}: the Q-values or "
                "computeActionFromQValues are wrong (see the Q-learning question first)",
            )
    calls = data.get("calls_per_state", 0)
    non_greedy = 0
    total = 0
    for state in greedy_of:
        tally = tallies[state]
        if sum(tally.values()) != calls:
            raise TestFailed(
                f"your agent's answer counts {sum(tally.values())} calls of getAction at "
                f"{show_state(state)}, where the grader made {calls}"
            )
        legal = set(mdp.getPossibleActions(state))
        illegal = sorted(a for a in tally if a not in legal)
        if illegal:
            return Outcome(
                False,
                f"getAction({show_state(state)}) returned {describe_output(illegal[0])}, which "
                f"is not a legal action there (legal: {', '.join(sorted(legal))})",
            )
        if state in tied:
            continue  # checked by tie_failure
        non_greedy += sum(n for a, n in tally.items() if a not in greedy_of[state])
        total += calls
    bounds = data["bounds"]
    low, high = bounds["non_greedy_min"], bounds["non_greedy_max"]
    epsilon = data["agent"]["epsilon"]
    share = non_greedy / total if total else 0.0
    expected = bounds["expected_share"]
    if low <= non_greedy <= high:
        message = uniform_failure(data, tallies, mdp.getPossibleActions) or tie_failure(
            data, tallies, session.hide_expected
        )
        return Outcome(not message, message)
    k = data["states"][0]["legal_actions"]
    random_share = (k - 1) / k
    # Every call here is in one episode: a coin flipped once per episode (in startEpisode,
    # say) explores at every call or at none, as an agent that never or always explores.
    once = "the coin must be flipped at every call of getAction, not once per episode"
    if non_greedy == 0:
        diagnosis = (
            f"your agent never explored: does getAction use util.flipCoin(self.epsilon)? ({once})"
        )
    elif abs(share - random_share) < 0.03 and abs(expected - random_share) > 0.05:
        diagnosis = (
            f"your agent seems to pick a random action every time, whatever epsilon is ({once})"
        )
    elif share > expected:
        diagnosis = "your agent explores more often than epsilon says"
    else:
        diagnosis = "your agent explores less often than epsilon says"
    message = (
        f"with epsilon = {epsilon}, getAction chose a non-greedy action {non_greedy} times in "
        f"{total} calls ({share:.1%}); a correct agent does so {expected:.1%} of the time, "
        f"and {low} to {high} times with probability above "
        f"{1 - bounds['false_failure_probability']:.6f}. {diagnosis}"
    )
    return Outcome(False, message)


def uniform_failure(data: dict, tallies: dict, legal_actions) -> str:
    """The message for the first action a random draw takes too seldom or too often, or "".

    A correct agent draws its random action uniformly, so in a state of k legal actions
    each action that is not greedy there is chosen with probability epsilon / k. Pooled
    over the listed states (ties aside) where an action is neither illegal nor greedy,
    and over those of the same k, its count is binomial; each is checked at the test's
    false-failure probability, computed here from the test's own numbers. (The total
    above can be right while the draw is not: ``actions[round(random.random() * 3)]``
    takes north and east one time in six, west and south one in three.)"""
    epsilon = data["agent"]["epsilon"]
    calls = data.get("calls_per_state", 0)
    tied = {decode_state(e["state"]) for e in tie_entries(data)}
    groups: dict = {}  # (action, k) -> [calls where it is not greedy, times chosen]
    for entry in data["states"]:
        state = decode_state(entry["state"])
        if state in tied:
            continue
        k = entry["legal_actions"]
        for action in legal_actions(state):
            if action in entry["greedy"]:
                continue
            group = groups.setdefault((action, k), [0, 0])
            group[0] += calls
            group[1] += tallies[state].get(action, 0)
    for (action, k), (n, chosen) in sorted(groups.items()):
        low, high = binomial_bounds(n, epsilon / k, ALPHA)
        if not low <= chosen <= high:
            how = "seldom" if chosen < low else "often"
            return (
                f"with epsilon = {epsilon}, getAction chose {action} {chosen} times in {n} "
                f"calls in states where it is not the greedy action ({chosen / n:.1%}); an "
                f"agent that draws its random action uniformly from the {k} legal actions "
                f"does so epsilon / {k} = {epsilon / k:.1%} of the time, {low} to {high} "
                f"times with probability above {1 - ALPHA:.6f}. Your random draw takes "
                f"{action} too {how}: draw it with random.choice(actions)"
            )
    return ""


def tie_failure(data: dict, tallies: dict, hide_expected: bool = False) -> str:
    """The message for the first tied greedy action chosen too seldom, or "" (each tied
    action is chosen with probability (1 - epsilon) / m + epsilon / k by an agent that
    breaks ties at random; ``min_each`` bounds that count from below)."""
    ties = data.get("ties")
    if not ties:
        return ""
    for entry in ties["states"]:
        state = decode_state(entry["state"])
        tally = tallies[state]
        for action in entry["greedy"]:
            chosen = tally.get(action, 0)
            if chosen >= entry["min_each"]:
                continue
            if hide_expected:
                return (
                    f"in {show_state(state)}, getAction's choices among the actions that tie "
                    "for the best Q-value are too uneven for ties broken at random "
                    "(random.choice among the best actions)"
                )
            calls = sum(tally.values())
            favourite = max(tally, key=tally.get)
            names = ", ".join(repr(a) for a in entry["greedy"])
            if favourite in entry["greedy"] and tally[favourite] > calls / 2:
                diagnosis = (
                    f"your agent seems to take {favourite!r} whenever it exploits: among "
                    "actions that tie for the best Q-value, computeActionFromQValues must "
                    "choose at random (random.choice)"
                )
            else:
                diagnosis = "are ties among the best actions broken at random (random.choice)?"
            return (
                f"in {show_state(state)}, where {names} tie for the best Q-value, getAction "
                f"chose {action!r} {chosen} times in {calls} calls; an agent that breaks ties "
                f"at random chooses each of them at least {entry['min_each']} times (it fails "
                f"this check with probability {ties['false_failure_probability']:.2g}). "
                f"{diagnosis}"
            )
    return ""


# -- generation ----------------------------------------------------------------------
def from_spec(spec: dict) -> dict:
    data = q_learning_replay.from_spec({**spec, "checkpoints": []})
    data.pop("checkpoints")
    return data


def skeleton(data: dict) -> dict:
    return {k: v for k, v in data.items() if k not in ("states", "bounds", "ties")}


def generate(data: dict, run) -> dict:
    """Choose the states (open cells with a unique greedy action, and with ``max_ties``
    states whose tied greedy actions were never updated) and compute the bounds."""
    readout = run(payload(data, with_counts=False))
    tolerance = compare.tolerance_of(data)
    by_state: dict = {}
    for shown, action, q in readout["qvalues"]:
        by_state.setdefault(decode_state(shown), []).append((action, q))
    updated = {(decode_state(s), a) for s, a, _, _ in data["transitions"]}
    chosen, ties = [], []
    for state, options in by_state.items():
        if len(options) < 2:
            continue
        best = max(q for _, q in options)
        greedy = [a for a, q in options if compare.close(q, best, tolerance)]
        runner_up = max((q for a, q in options if a not in greedy), default=None)
        margin = runner_up is None or best - runner_up > 1e-3
        if len(greedy) == 1 and runner_up is not None and margin:
            chosen.append((state, greedy, len(options)))
        # A tie every correct agent sees exactly: actions never updated hold 0.0.
        elif len(greedy) > 1 and best == 0.0 and margin:
            if not any((state, a) in updated for a in greedy):
                ties.append((state, greedy, len(options)))
    limit = data.get("max_states", 8)
    chosen = chosen[:limit]
    ties = ties[: data.get("max_ties", 0)]
    legal = {k for _, _, k in chosen}
    if len(legal) != 1:
        raise ValueError("the chosen states must all have the same number of legal actions")
    k = legal.pop()
    epsilon = data["agent"]["epsilon"]
    p = epsilon * (k - 1) / k
    calls = data["calls_per_state"]
    n = calls * len(chosen)
    # With ties, half the false-failure budget goes to them, shared by every tied action.
    budget = ALPHA / 2 if ties else ALPHA
    low, high = binomial_bounds(n, p, budget)
    data["states"] = [
        {"state": encode_state(s), "greedy": g, "legal_actions": k} for s, g, k in chosen
    ]
    data["bounds"] = {
        "expected_share": p,
        "non_greedy_min": low,
        "non_greedy_max": high,
        # Rounded: the last digits of lgamma and exp differ between Python versions.
        "false_failure_probability": float(f"{tail_probability(n, p, low, high):.4g}"),
    }
    if ties:
        each = budget / sum(len(g) for _, g, _ in ties)
        entries, tails = [], 0.0
        for state, greedy, legal_count in ties:
            share = (1 - epsilon) / len(greedy) + epsilon / legal_count
            # binomial_bounds puts half its alpha in each tail: the lower one gets ``each``.
            least, _ = binomial_bounds(calls, share, 2 * each)
            tails += len(greedy) * tail_probability(calls, share, least, calls)
            entries.append(
                {
                    "state": encode_state(state),
                    "greedy": greedy,
                    "legal_actions": legal_count,
                    "choice_share": share,
                    "min_each": least,
                }
            )
        data["ties"] = {
            "states": entries,
            "false_failure_probability": float(f"{tails:.4g}"),
        }
    return data
