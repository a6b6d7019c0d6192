"""Pieces shared by the passive-learning kinds (model_based, direct_evaluation,
td_learning): recorded episodes in, values (and a model) out.

Each of those modules writes only what is its own (``work``, and a ``hint`` for known
mistakes) and exposes ``KIND = Passive(count_name, work, hint, extra)``, which provides
the rest of the kind's functions; a kind whose known mistakes are simulations of its own
values builds it with ``simulated(count_name, work, simulate, hints)``."""

from __future__ import annotations

from autograder import compare
from autograder.errors import GraderError
from autograder.kinds import _common
from autograder.protocol import decode_state, encode_number
from autograder.results import Outcome


def answer_schema() -> dict:
    return _common.checkpoints_answer(
        {
            "type": "object",
            "properties": {
                "values": _common.pairs(_common.STATE, _common.NUMBER),
                "model": _common.pairs(
                    _common.STATE, _common.TEXT, _common.STATE, _common.NUMBER, _common.NUMBER
                ),
                "qvalues": _common.pairs(_common.STATE, _common.TEXT, _common.NUMBER),
                "policy": _common.pairs(_common.STATE, _common.ACTION),
            },
            "required": ["values"],
        }
    )


class Passive:
    """A passive-learning kind: ``count_name`` is ``after_episodes`` (checkpoints count
    episodes) or ``after`` (they count transitions); ``work`` is the module's own;
    ``hint(data, position, output)`` names a known mistake or returns ""; ``extra`` are
    the expectations a checkpoint stores, in file order; ``caught(data)`` says which
    known mistakes the test tells from the right answer (``{mistake: caught}``)."""

    answer_schema = staticmethod(answer_schema)

    def __init__(self, count_name: str, work, hint=None, extra=("values",), caught=None):
        self.count_name = count_name
        self.caught = caught
        self.work = work
        self.hint = hint
        self.extra = extra
        self.label = labeller(count_name)

    def check(self, data: dict, where: str) -> None:
        check(data, where, self.count_name)

    def payload(self, data: dict) -> dict:
        return payload_of(data, self.count_name)

    def grade(self, test, session) -> Outcome:
        data = test.data

        def hint(position, outputs, _mismatches):
            return self.hint(data, position, outputs[position]) if self.hint else ""

        return _common.grade_checkpoints(
            test,
            session,
            self.payload(data),
            self.label,
            ("model", "values", "qvalues", "policy"),
            hint,
            (),
        )

    def from_spec(self, spec: dict) -> dict:
        return from_spec(spec, self.count_name)

    def skeleton(self, data: dict) -> dict:
        return skeleton(data, self.count_name)

    def generate(self, data: dict, run) -> dict:
        return generate(data, run, self.count_name, self.extra)

    def mistakes_caught(self, data: dict) -> dict:
        return self.caught(data) if self.caught else {}


def check(data: dict, where: str, count_name: str) -> None:
    """``count_name`` is ``after_episodes`` (checkpoints count episodes) or ``after``
    (they count transitions)."""
    for e, episode in enumerate(data["episodes"]):
        if not episode:
            raise GraderError("an episode needs at least one transition", where, f"episodes[{e}]")
    limit = _limit(data, count_name)
    for index, checkpoint in enumerate(data["checkpoints"]):
        if checkpoint.get(count_name, 0) > limit:
            raise GraderError(
                f"there are only {limit}", where, f"checkpoints[{index}].{count_name}"
            )


def _limit(data: dict, count_name: str) -> int:
    return len(data["episodes"]) if count_name == "after_episodes" else len(flat(data))


def labeller(count_name: str):
    """How a checkpoint is named in messages: "after 3 episodes", "after 1 update"."""
    unit = "episode" if count_name == "after_episodes" else "update"

    def label(position, checkpoint):
        n = checkpoint[count_name]
        return f"after {n} {unit}{'s' if n != 1 else ''}"

    return label


def flat(data: dict) -> list:
    return [transition for episode in data["episodes"] for transition in episode]


def decoded(transition):
    state, action, next_state, reward = transition
    return decode_state(state), action, decode_state(next_state), reward


def states_of(episodes) -> list:
    """Every state of the episodes, in the order first seen (as JSON)."""
    seen = []
    for episode in episodes:
        for state, _, next_state, _ in episode:
            for s in (state, next_state):
                if s not in seen:
                    seen.append(s)
    return seen


def read_values(agent, ctx, states) -> list:
    values = []
    for shown in states:
        state = decode_state(shown)
        value = ctx.call(f"calling getValue({state!r})", agent.getValue, state)
        values.append([shown, encode_number(value)])
    return values


def observe(ctx, agent, transition, method="observeTransition"):
    state, action, next_state, reward = decoded(transition)
    ctx.call(
        f"calling {method}({state!r}, {action!r}, {next_state!r}, {reward!r})",
        getattr(agent, method),
        state,
        action,
        next_state,
        reward,
    )


def simulated(count_name: str, work, simulate, hints: dict) -> Passive:
    """A passive kind whose known mistakes (``hints``: ``{variant: hint}``) are told by
    simulating them (``simulate(data, count, variant)``): its ``hint`` and ``caught``."""

    def hint(data, position, output) -> str:
        return known_mistake(data, position, output, count_name, simulate, hints)

    def caught(data) -> dict:
        return values_caught(data, count_name, simulate, hints)

    return Passive(count_name, work, hint, caught=caught)


def known_mistake(data, position, output, count_name, simulate, hints) -> str:
    """The hints of the known mistakes (``{variant: hint}``) whose simulated values
    (``simulate(data, count, variant)``) the agent's match at the failing checkpoint,
    several named together; none when the values are right there (``simulate(data,
    count)``: the mistake is elsewhere)."""
    count = data["checkpoints"][position][count_name]
    tolerance = compare.tolerance_of(data)
    if matches(output, simulate(data, count), tolerance):
        return ""  # the values are right: the mistake is elsewhere
    found = [
        text
        for variant, text in hints.items()
        if matches(output, simulate(data, count, variant), tolerance)
    ]
    return "; or ".join(found)


def values_caught(data, count_name, simulate, hints) -> dict:
    """``{mistake: caught}``: a known mistake (a key of ``hints``) is caught when at some
    checkpoint a value the test stores differs, beyond the tolerance, between its
    simulation and the right one."""
    tolerance = compare.tolerance_of(data)
    found = dict.fromkeys(hints, False)
    for checkpoint in data["checkpoints"]:
        count = checkpoint[count_name]
        keys = [decode_state(entry["state"]) for entry in checkpoint.get("values", [])]
        right = simulate(data, count)
        for variant in hints:
            wrong = simulate(data, count, variant)
            found[variant] = found[variant] or any(
                not compare.close(wrong.get(key, 0.0), right.get(key, 0.0), tolerance)
                for key in keys
            )
    return found


def matches(output: dict, simulated_values: dict, tolerance) -> bool:
    actual = compare.index_outputs(output)["values"]
    return bool(actual) and all(
        compare.close(value, simulated_values.get(key, 0.0), tolerance)
        for key, value in actual.items()
    )


def skeleton(data: dict, count_name: str) -> dict:
    return _common.checkpoint_inputs(data, count_name)


def from_spec(spec: dict, count_name: str) -> dict:
    data = dict(spec)
    record = data.pop("record", None)
    if record is not None:
        from autograder.instructor.recording import record_gridworld

        mdp = _common.check_gridworld(record["environment"], "spec")
        transitions = record_gridworld(mdp, record["seed"], record["steps"])
        episodes, current = [], []
        for transition in transitions:
            current.append(transition)
            if transition[2] == "TERMINAL_STATE":
                episodes.append(current)
                current = []
        data["episodes"] = episodes
    total = _limit(data, count_name)
    data["checkpoints"] = [
        cp if isinstance(cp, dict) else {count_name: total if cp == "end" else cp}
        for cp in data["checkpoints"]
    ]
    return data


def generate(data: dict, run, count_name: str, extra=("values",)) -> dict:
    outputs = run(payload_of(data, count_name))["checkpoints"]
    tolerance = compare.tolerance_of(data)
    for checkpoint, output in zip(data["checkpoints"], outputs):
        if "qvalues" in output:  # the Q-values and the greedy actions, ties accepted
            read = _common.expectations(output | {"values": []}, tolerance, values=False)
        for name in extra:  # in this order in the file
            if name in ("qvalues", "policy"):
                if name in output:
                    checkpoint[name] = read[name]
            elif name == "values":
                checkpoint["values"] = [{"state": s, "value": v} for s, v in output["values"]]
            elif name == "model":
                checkpoint["model"] = [
                    {"state": s, "action": a, "next": t, "probability": p, "reward": r}
                    for s, a, t, p, r in output["model"]
                ]
    return data


def payload_of(data: dict, count_name: str) -> dict:
    payload = {key: data[key] for key in ("agent", "episodes", "iterations") if key in data}
    payload["counts"] = [cp[count_name] for cp in data["checkpoints"]]
    return payload
