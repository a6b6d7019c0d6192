"""Model-based learning (``ModelBasedLearner``): the empirical model T^ and R^ learned
from recorded episodes, and the values of value iteration (the student's own
``ValueIterationAgent``, ``iterations`` rounds) on the learned MDP.

At each checkpoint (after that many episodes, fed to one learner in order) the grader
reads T^ and R^ for every transition that occurs anywhere in the episodes (0 for those
not seen yet) and the values of every state seen so far.
"""

from __future__ import annotations

from autograder import compare
from autograder.kinds import _common, _passive
from autograder.protocol import decode_state, encode_number

COUNT = "after_episodes"


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    discount = payload["agent"]["discount"]
    learner = ctx.call(f"constructing {cls.__name__}(discount={discount})", cls, discount)
    episodes = payload["episodes"]
    triples = []
    for transition in _passive.flat({"episodes": episodes}):
        key = (transition[0], transition[1], transition[2])
        if key not in triples:
            triples.append(key)
    outputs, done = [], 0
    for count in payload["counts"]:
        for episode in episodes[done:count]:
            for transition in episode:
                _passive.observe(ctx, learner, transition)
        done = count
        model = []
        for shown_s, action, shown_t in triples:
            s, t = decode_state(shown_s), decode_state(shown_t)
            p = ctx.call(
                f"calling getTransitionProbability({s!r}, {action!r}, {t!r})",
                learner.getTransitionProbability,
                s,
                action,
                t,
            )
            r = ctx.call(
                f"calling getAverageReward({s!r}, {action!r}, {t!r})",
                learner.getAverageReward,
                s,
                action,
                t,
            )
            model.append([shown_s, action, shown_t, encode_number(p), encode_number(r)])
        values = []
        if "iterations" in payload:
            vi = _common.load_agent_class(ctx, "ValueIterationAgent")
            learned = ctx.call("calling getLearnedMDP()", learner.getLearnedMDP)
            agent = ctx.call(
                "running your ValueIterationAgent on the learned MDP",
                vi,
                learned,
                discount,
                payload["iterations"],
            )
            values = _passive.read_values(agent, ctx, _passive.states_of(episodes[:count]))
        outputs.append({"model": model, "values": values})
    return {"checkpoints": outputs}


def simulate(data: dict, count: int, normalize: str) -> dict:
    """T^ with counts normalized per (s, a) (right), per state, or over everything."""
    counts: dict = {}
    per_pair: dict = {}
    per_state: dict = {}
    total = 0
    for transition in _passive.flat({"episodes": data["episodes"][:count]}):
        s, a, t, _ = _passive.decoded(transition)
        counts[(s, a, t)] = counts.get((s, a, t), 0) + 1
        per_pair[(s, a)] = per_pair.get((s, a), 0) + 1
        per_state[s] = per_state.get(s, 0) + 1
        total += 1
    divide = {
        "pair": lambda s, a: per_pair[(s, a)],
        "state": lambda s, a: per_state[s],
        "all": lambda s, a: total,
    }[normalize]
    return {key: n / divide(key[0], key[1]) for key, n in counts.items()}


def hint(data, position, output) -> str:
    count = data["checkpoints"][position][COUNT]
    actual = {key: p for key, (p, _) in compare.index_outputs(output)["model"].items()}
    if not actual or not all(isinstance(p, float) for p in actual.values()):
        return ""
    tolerance = compare.tolerance_of(data)
    for normalize, text in (
        (
            "state",
            "your T^ normalizes the counts over every action taken in the state; "
            "normalize per (state, action) pair",
        ),
        (
            "all",
            "your T^ divides by the number of all transitions; divide by the times "
            "that action was taken in that state",
        ),
    ):
        simulated = simulate(data, count, normalize)
        if all(compare.close(p, simulated.get(key, 0.0), tolerance) for key, p in actual.items()):
            return text
    return ""


KIND = _passive.Passive(COUNT, work, hint, extra=("model", "values"))
