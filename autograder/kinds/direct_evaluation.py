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


def simulate(data: dict, count: int, use_returns: bool) -> dict:
    discount = data["agent"]["discount"]
    sums: dict = {}
    visits: dict = {}
    for episode in data["episodes"][:count]:
        future = 0.0
        for transition in reversed(episode):
            s, _, _, reward = _passive.decoded(transition)
            future = reward + discount * future
            sums[s] = sums.get(s, 0.0) + (future if use_returns else reward)
            visits[s] = visits.get(s, 0) + 1
    return {s: sums[s] / visits[s] for s in sums}


HINT = (
    "your values are averages of the rewards; average the returns (the discounted sum of "
    "the rewards from the visit to the end of the episode)"
)


def hint(data, position, output) -> str:
    from autograder import compare

    count = data["checkpoints"][position][COUNT]
    if _passive.matches(output, simulate(data, count, False), compare.tolerance_of(data)):
        return HINT
    return ""


KIND = _passive.Passive(COUNT, work, hint)
