"""Pieces shared by the test kinds."""

from __future__ import annotations

from autograder import compare
from autograder.errors import GraderError
from autograder.protocol import decode_state, encode_action, encode_number, encode_state
from autograder.results import Outcome, TestFailed

# -- answer schemas: the shapes of what ``work`` returns (see autograder.schema) ----------
TEXT = {"type": "string", "maxLength": 200}
ENCODED = {  # what protocol.encode_number / encode_action make of something else
    "anyOf": [
        {
            "type": "object",
            "properties": {"__type__": TEXT, "repr": TEXT},
            "required": ["__type__", "repr"],
            "additionalProperties": False,
        },
        {
            "type": "object",
            "properties": {"__nonfinite__": TEXT},
            "required": ["__nonfinite__"],
            "additionalProperties": False,
        },
    ]
}
NUMBER = {"anyOf": [{"type": "number"}, ENCODED]}
ACTION = {"anyOf": [TEXT, {"type": "null"}, ENCODED]}
STATE = {
    "anyOf": [
        {
            "type": "array",
            "prefixItems": [{"type": "integer"}, {"type": "integer"}],
            "minItems": 2,
            "maxItems": 2,
        },
        TEXT,
    ]
}
FEATURE = {"anyOf": [STATE, TEXT, {"type": "array", "maxItems": 8}]}


def pairs(*items) -> dict:
    """A list of fixed-length entries: ``[state, value]``, ``[state, action, q]``..."""
    return {
        "type": "array",
        "items": {
            "type": "array",
            "prefixItems": list(items),
            "minItems": len(items),
            "maxItems": len(items),
        },
    }


READOUT = {  # what read_agent returns, and the weights of approximate agents
    "type": "object",
    "properties": {
        "values": pairs(STATE, NUMBER),
        "qvalues": pairs(STATE, TEXT, NUMBER),
        "policy": pairs(STATE, ACTION),
        "weights": pairs(FEATURE, NUMBER),
    },
    "required": ["values", "qvalues", "policy"],
}


def checkpoints_answer(readout: dict) -> dict:
    """The answer of a kind that reads the agent at each checkpoint."""
    return {
        "type": "object",
        "properties": {"checkpoints": {"type": "array", "items": readout}},
        "required": ["checkpoints"],
    }


# Which agent file defines each class the kinds build.
CLASS_MODULES = {
    "ValueIterationAgent": "valueIterationAgents",
    "AsynchronousValueIterationAgent": "valueIterationAgents",
    "PrioritizedSweepingValueIterationAgent": "valueIterationAgents",
    "QLearningAgent": "qlearningAgents",
    "ApproximateQAgent": "qlearningAgents",
    "PacmanQAgent": "qlearningAgents",
    "ExplorationQAgent": "passiveAgents",
    "ModelBasedLearner": "passiveAgents",
    "DirectEvaluationAgent": "passiveAgents",
    "TDAgent": "passiveAgents",
}


def load_agent_class(ctx, class_name: str):
    """In the worker: the class, from the agent file that defines it (the one way kinds
    load agent classes)."""
    return ctx.load_class(CLASS_MODULES[class_name], class_name)


def progress(ctx, done: int, total: int, unit: str) -> None:
    """In the worker: tell the grader how far a long test has come (the progress line on
    a terminal); a stand-in context without ``progress`` is fine."""
    report = getattr(ctx, "progress", None)
    if report is not None:
        report(done, total, unit)


def check_gridworld(environment: dict, where: str):
    """The Gridworld of a test file's environment, or an error naming the field."""
    from environments.gridworld import GridError, Gridworld

    try:
        return Gridworld(
            list(environment["grid"]),
            noise=environment.get("noise", 0.2),
            living_reward=environment.get("living_reward", 0.0),
            source="grid",
        )
    except GridError as error:
        raise GraderError(str(error), where, "environment.grid") from None


def check_environment(environment: dict, where: str):
    """The state space a replay runs in: a gridworld, or the crawler's buckets."""
    if environment.get("type") == "crawler":
        from environments.crawler import CrawlerStateSpace

        return CrawlerStateSpace(environment["arm_buckets"], environment["hand_buckets"])
    return check_gridworld(environment, where)


def build_environment(environment: dict):
    """In the worker: what a replay needs of its environment (states, legal actions)."""
    if environment.get("type") == "crawler":
        return check_environment(environment, "")
    return build_gridworld(environment)


def check_states(
    data: dict, known: set, where: str, lists=("values", "qvalues", "policy"), legal=None
):
    """Every state a checkpoint names must be a state of the environment; given
    ``legal`` (a state's legal actions), every action it names must be legal there (a
    policy's None only where none is), or a right answer would fail the test."""
    for index, checkpoint in enumerate(data.get("checkpoints", [])):
        for name in lists:
            for position, entry in enumerate(checkpoint.get(name, [])):
                field = f"checkpoints[{index}].{name}[{position}]"
                state = decode_state(entry["state"])
                if state not in known:
                    raise GraderError(
                        f"{entry['state']!r} is not a state of this environment",
                        where,
                        f"{field}.state",
                    )
                if legal is None or name == "values":
                    continue
                allowed = set(legal(state))
                named = entry.get("actions", []) if name == "policy" else [entry.get("action")]
                for action in named:
                    if action in allowed or (action is None and not allowed):
                        continue
                    there = ", ".join(sorted(allowed)) or "none: the policy there is null"
                    raise GraderError(
                        f"{action!r} is not a legal action in {entry['state']!r} (legal: {there})",
                        where,
                        f"{field}.{'actions' if name == 'policy' else 'action'}",
                    )


def build_gridworld(environment: dict):
    """In the worker: the MDP a test describes."""
    from environments.gridworld import Gridworld

    return Gridworld(
        list(environment["grid"]),
        noise=environment.get("noise", 0.2),
        living_reward=environment.get("living_reward", 0.0),
    )


class Doing:
    """In the worker: a ``ctx.doing`` for the calls of a loop, whose text
    (``template.format(*args)``) is made only when an error's message reads it, not at
    every call: set ``args``, then ``ctx.doing``, look up nothing more, call."""

    __slots__ = ("template", "args")

    def __init__(self, template: str):
        self.template = template
        self.args: tuple = ()

    def __str__(self) -> str:
        return self.template.format(*self.args)


def read_agent(agent, ctx, states, actions_of, with_values=True, with_policy=True):
    """In the worker: the agent's values, Q-values and greedy actions for ``states``.
    Each method is looked up before ``ctx.doing`` names its call (as ``ctx.call`` does)."""
    values, qvalues, policy = [], [], []
    value_of = Doing("calling getValue({!r})")
    q_of = Doing("calling getQValue({!r}, {!r})")
    policy_of = Doing("calling getPolicy({!r})")
    for state in states:
        shown = encode_state(state)
        if with_values:
            method = agent.getValue
            value_of.args = (state,)
            ctx.doing = value_of
            value = method(state)
            ctx.doing = None
            values.append([shown, encode_number(value)])
        for action in actions_of(state):
            method = agent.getQValue
            q_of.args = (state, action)
            ctx.doing = q_of
            q = method(state, action)
            ctx.doing = None
            qvalues.append([shown, action, encode_number(q)])
        if with_policy:
            method = agent.getPolicy
            policy_of.args = (state,)
            ctx.doing = policy_of
            best = method(state)
            ctx.doing = None
            policy.append([shown, encode_action(best)])
    return {"values": values, "qvalues": qvalues, "policy": policy}


def read_weights(weights) -> list:
    """In the worker: a weights table (feature -> number) as JSON pairs, in key order."""
    items = []
    for feature, value in dict(weights).items():
        items.append([encode_state(feature), encode_number(value)])
    items.sort(key=lambda item: repr(item[0]))
    return items


def require_items(expected: list, answered: list, what: str, name_of) -> None:
    """Every expected item (a checkpoint, a rollout, a state) must be in the answer, one
    answer per item: TestFailed naming the first one missing (never its expected value).
    ``name_of(position)`` names the item at ``position``."""
    if len(answered) < len(expected):
        missing = len(answered)
        raise TestFailed(f"your agent's answer lacks {what} {missing + 1} ({name_of(missing)})")
    if len(answered) > len(expected):
        raise TestFailed(
            f"your agent's answer has {len(answered)} {what}s where the test asks for "
            f"{len(expected)}"
        )


def first_failing(
    checkpoints, outputs, tolerance, label_of, hide_expected=False, order=compare.ORDER
):
    """The summary of the first checkpoint that differs, or None when all agree. Every
    checkpoint must be answered (TestFailed otherwise)."""
    require_items(checkpoints, outputs, "checkpoint", lambda i: label_of(i, checkpoints[i]))
    for position, (checkpoint, output) in enumerate(zip(checkpoints, outputs)):
        mismatches = compare.compare_checkpoint(
            checkpoint, compare.index_outputs(output), tolerance, order
        )
        if mismatches:
            label = label_of(position, checkpoint)
            return compare.summarize(mismatches, label, hide_expected), position, mismatches
    return None


def expectations(output: dict, tolerance, values=True, qvalues=True, policy=True) -> dict:
    """Checkpoint expectations from the reference's outputs.

    The acceptable greedy actions of a state are every action whose Q-value is within the
    tolerance of the best (ties are common: at iteration 0 every move ties); a state with
    no legal action accepts only None.
    """
    for _, number in output["values"]:
        if not isinstance(number, float):
            raise ValueError(f"the reference returned a value that is not a number: {number}")
    by_state: dict = {}
    for state, action, q in output["qvalues"]:
        if not isinstance(q, float):
            raise ValueError(f"the reference returned a Q-value that is not a number: {q}")
        by_state.setdefault(decode_state(state), []).append((action, q))
    result = {}
    if values:
        result["values"] = [{"state": s, "value": v} for s, v in output["values"]]
    if qvalues:
        result["qvalues"] = [{"state": s, "action": a, "value": q} for s, a, q in output["qvalues"]]
    if policy:
        entries = []
        for state, _ in output["policy"]:
            options = by_state.get(decode_state(state), [])
            if not options:
                entries.append({"state": state, "actions": [None]})
                continue
            best = max(q for _, q in options)
            accepted = [a for a, q in options if compare.close(q, best, tolerance)]
            entries.append({"state": state, "actions": accepted})
        result["policy"] = entries
    return result


def checkpoint_inputs(data: dict, count_name: str = "after") -> dict:
    """A checkpoint kind's skeleton: the test's data, each checkpoint cut to its count
    (``count_name``), without the expectations ``generate`` computes."""
    copy = {key: value for key, value in data.items() if key != "checkpoints"}
    copy["checkpoints"] = [{count_name: cp[count_name]} for cp in data["checkpoints"]]
    return copy


def lookup_hint(error: dict, key: str) -> str:
    """The hint for the two usual exceptions of a learner's update: a plain dict asked
    for a ``key`` it has never seen, a method that returns None where a number is due."""
    message = error.get("message") or ""
    if message.startswith("KeyError"):
        return f"a plain dict raises KeyError for {key} it has never seen; util.Counter() gives 0"
    if message.startswith("TypeError") and "NoneType" in message:
        return "some method returns None where a number is due: is a return missing?"
    return ""


def check_update_counts(data: dict, where: str) -> None:
    """A replay's checkpoints ask for no more updates than it has transitions."""
    count = len(data["transitions"])
    for index, checkpoint in enumerate(data["checkpoints"]):
        if checkpoint["after"] > count:
            raise GraderError(
                f"{checkpoint['after']} updates asked for, but there are only {count} transitions",
                where,
                f"checkpoints[{index}].after",
            )


def replay_payload(data: dict) -> dict:
    """What a replay kind's worker is given: the environment, the agent, the transitions,
    the update counts of the checkpoints, the seed."""
    return {
        "environment": data["environment"],
        "agent": data["agent"],
        "transitions": data["transitions"],
        "after": [checkpoint["after"] for checkpoint in data["checkpoints"]],
        "seed": data.get("seed", 0),
        **({"act": True} if data.get("act") else {}),
        **({"in_episodes": True} if data.get("in_episodes") else {}),
    }


def after_updates(position: int, checkpoint: dict) -> str:
    """The name of a checkpoint ``{"after": n}`` in messages: "after n updates"."""
    after = checkpoint["after"]
    return f"after {after} update{'s' if after != 1 else ''}"


def checkpoint_grader(payload_of, label_of, order=compare.ORDER, hint=None, details=("actual",)):
    """A checkpoint kind's ``grade``: ``grade_checkpoints`` with the payload
    ``payload_of(data)`` and the hint ``hint(data, position, outputs, mismatches)``."""

    def grade(test, session) -> Outcome:
        data = test.data

        def bound(position, outputs, mismatches):
            return hint(data, position, outputs, mismatches)

        return grade_checkpoints(
            test, session, payload_of(data), label_of, order, bound if hint else None, details
        )

    return grade


def grade_checkpoints(
    test, session, payload, label_of, order=compare.ORDER, hint=None, details=("actual",)
) -> Outcome:
    """The usual ``grade``: run ``payload``, compare every checkpoint of the answer with
    the test's (``order``: which items first), and pass, or fail naming the first that
    differs, with ``hint(position, outputs, mismatches)``'s text when it has one.
    A failure's details hold ``checkpoint`` (its position) and those of ``details``
    ("actual": the answer there, "mismatches": what differs), as each kind has shown
    them."""
    data = test.data
    outputs = session.run(test, payload)["checkpoints"]
    failing = first_failing(
        data["checkpoints"],
        outputs,
        compare.tolerance_of(data),
        label_of,
        session.hide_expected,
        order=order,
    )
    if failing is None:
        return Outcome(True)
    message, position, mismatches = failing
    text = hint(position, outputs, mismatches) if hint else ""
    if text:
        message += f"\nhint: {text}"
    shown = {"actual": outputs[position], "mismatches": mismatches}
    return Outcome(
        False, message, details={"checkpoint": position, **{k: shown[k] for k in details}}
    )
