"""Temporal-difference value learning (``TDAgent``): at each checkpoint (after that many
transitions) a fresh agent, built with ``alpha``, ``discount`` and the ``initial_values``,
is fed that many transitions of the episodes in order through ``update``; then the
values of every state of the episodes are read."""

from __future__ import annotations

from autograder.kinds import _common, _passive
from autograder.protocol import decode_state

COUNT = "after"


def initial(agent_spec: dict) -> dict:
    return {decode_state(e["state"]): e["value"] for e in agent_spec.get("initial_values", [])}


def work(payload: dict, ctx) -> dict:
    spec = payload["agent"]
    cls = _common.load_agent_class(ctx, spec["class"])
    values = initial(spec)
    states = _passive.states_of(payload["episodes"])
    transitions = _passive.flat({"episodes": payload["episodes"]})
    outputs = []
    for count in payload["counts"]:  # a fresh agent each: reading may change one
        agent = ctx.call(
            f"constructing {cls.__name__}(alpha={spec['alpha']}, discount={spec['discount']}, "
            f"values={values!r})",
            cls,
            spec["alpha"],
            spec["discount"],
            dict(values),
        )
        for transition in transitions[:count]:
            _passive.observe(ctx, agent, transition, "update")
        outputs.append({"values": _passive.read_values(agent, ctx, states)})
    return {"checkpoints": outputs}


def simulate(data: dict, count: int, variant: str = "") -> dict:
    """The values after ``count`` transitions of a TD learner with a known mistake
    (``variant``, a key of HINTS) or none (any other name)."""
    spec = data["agent"]
    alpha, gamma = spec["alpha"], spec["discount"]
    if variant == "swapped":
        alpha = 1 - alpha
    if variant == "no_discount":
        gamma = 1.0
    values = initial(spec)
    for transition in _passive.flat(data)[:count]:
        s, _, t, reward = _passive.decoded(transition)
        target = t if variant == "reached" else s
        sample = reward + gamma * values.get(t, 0.0)
        values[target] = (1 - alpha) * values.get(target, 0.0) + alpha * sample
    return values


HINTS = {
    "reached": "your update changes the value of the state reached; update the state left",
    "no_discount": "your values match an update that leaves out the discount: the sample "
    "is reward + discount * V(nextState)",
    "swapped": "your values match an update with alpha and (1 - alpha) swapped: "
    "(1 - alpha) weighs the old value, alpha the sample",
}


KIND = _passive.simulated(COUNT, work, simulate, HINTS)
