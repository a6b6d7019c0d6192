"""Direct evaluation (``DirectEvaluationAgent``): each state's value is the average of
the returns observed after its visits. At each checkpoint (after that many episodes)
a fresh agent is fed that many episodes in order (``startEpisode``, ``observeTransition``
per step, ``stopEpisode``); then the values of every state of the episodes are read."""

from __future__ import annotations

from autograder.kinds import _common, _passive

COUNT = "after_episodes"


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    discount = payload["agent"]["discount"]
    states = _passive.states_of(payload["episodes"])
    outputs = []
    for count in payload["counts"]:  # a fresh agent each: reading may change one
        agent = ctx.call(f"constructing {cls.__name__}(discount={discount})", cls, discount)
        for episode in payload["episodes"][:count]:
            ctx.call("calling startEpisode()", agent.startEpisode)
            for transition in episode:
                _passive.observe(ctx, agent, transition)
            ctx.call("calling stopEpisode()", agent.stopEpisode)
        outputs.append({"values": _passive.read_values(agent, ctx, states)})
    return {"checkpoints": outputs}


def simulate(data: dict, count: int, variant: str = "") -> dict:
    """The values after ``count`` episodes of direct evaluation with a known mistake
    (``variant``, a key of HINTS) or none (any other name)."""
    discount = 1.0 if variant == "undiscounted" else data["agent"]["discount"]
    sums: dict = {}
    visits: dict = {}
    for episode in data["episodes"][:count]:
        future, returns = 0.0, []
        for transition in reversed(episode):
            s, _, _, reward = _passive.decoded(transition)
            future = reward + discount * future
            returns.append((s, reward if variant == "rewards" else future))
        if variant == "first_visit":  # the return of the earliest visit of each state
            returns = list(dict(returns).items())
        for s, value in returns:
            sums[s] = sums.get(s, 0.0) + value
            visits[s] = visits.get(s, 0) + 1
    return {s: sums[s] / visits[s] for s in sums}


HINTS = {
    "rewards": "your values are averages of the rewards; average the returns (the "
    "discounted sum of the rewards from the visit to the end of the episode)",
    "undiscounted": "your values match returns without the discount: a reward k steps "
    "after the visit counts discount ** k times",
    "first_visit": "your values match averages over the first visit of each state in an "
    "episode only; every visit counts, each with the return from that visit",
}


KIND = _passive.simulated(COUNT, work, simulate, HINTS)
