"""Model-based learning (``ModelBasedLearner``): the empirical model T^ and R^ learned
from recorded episodes, and the values, Q-values and greedy actions of value iteration
(the student's own ``ValueIterationAgent``, ``iterations`` rounds) on the learned MDP,
whose rewards may depend on the action and the outcome, as a gridworld's do not.

At each checkpoint (after that many episodes, fed from the start to a fresh learner) the
grader reads the values of every state seen so far, then T^ and R^ for every transition
that occurs anywhere in the episodes (0 for those not seen yet).
"""

from __future__ import annotations

from autograder import compare
from autograder.kinds import _common, _passive
from autograder.protocol import decode_state, encode_number

COUNT = "after_episodes"


def work(payload: dict, ctx) -> dict:
    cls = _common.load_agent_class(ctx, payload["agent"]["class"])
    discount = payload["agent"]["discount"]
    episodes = payload["episodes"]
    triples = []
    for transition in _passive.flat({"episodes": episodes}):
        key = (transition[0], transition[1], transition[2])
        if key not in triples:
            triples.append(key)
    outputs = []
    for count in payload["counts"]:
        # A fresh learner per checkpoint, and its values before its model is read: the
        # model is read at transitions not seen yet, which a util.Counter stores as 0s.
        learner = ctx.call(f"constructing {cls.__name__}(discount={discount})", cls, discount)
        for episode in episodes[:count]:
            for transition in episode:
                _passive.observe(ctx, learner, transition)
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
            states = _passive.states_of(episodes[:count])
            values = _passive.read_values(agent, ctx, states)
            # Its Q-values and greedy actions too, at every state seen, for the actions
            # taken there so far: where rewards depend on the action or the outcome, a
            # policy that leaves out the reward is wrong (in a gridworld it is not seen).
            taken = _actions_taken(episodes[:count])
            readout = _common.read_agent(
                agent,
                ctx,
                [decode_state(s) for s in states],
                lambda state, taken=taken: taken.get(state, []),
                with_values=False,
            )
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
        output = {"model": model, "values": values}
        if "iterations" in payload:
            output.update(qvalues=readout["qvalues"], policy=readout["policy"])
        outputs.append(output)
    return {"checkpoints": outputs}


def _actions_taken(episodes) -> dict:
    """``{state: [action, ...]}``: the actions taken in each state, in the order first
    taken (the actions of the learned MDP)."""
    taken: dict = {}
    for episode in episodes:
        for state, action, _, _ in episode:
            actions = taken.setdefault(decode_state(state), [])
            if action not in actions:
                actions.append(action)
    return taken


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


def simulate_rewards(data: dict, count: int, average: str) -> dict:
    """R^ averaged per (s, a, s') (right), per (s, a) over every outcome, or the last
    reward seen."""
    sums: dict = {}
    seen: dict = {}
    last: dict = {}
    for transition in _passive.flat({"episodes": data["episodes"][:count]}):
        s, a, t, reward = _passive.decoded(transition)
        key = (s, a) if average == "pair" else (s, a, t)
        sums[key] = sums.get(key, 0.0) + reward
        seen[key] = seen.get(key, 0) + 1
        last[(s, a, t)] = reward
    if average == "last":
        return last
    share = (lambda s, a, t: (s, a)) if average == "pair" else (lambda s, a, t: (s, a, t))
    return {(s, a, t): sums[share(s, a, t)] / seen[share(s, a, t)] for (s, a, t) in last}


class _Model:
    """The MDP a learner's model describes (what ``getLearnedMDP`` gives value
    iteration), each outcome listed ``listed[(s, a, s')]`` times."""

    def __init__(self, t_hat: dict, r_hat: dict, listed: dict):
        self.states: list = []
        self.outcomes: dict = {}
        for s, a, t in t_hat:
            for state in (s, t):
                if state not in self.states:
                    self.states.append(state)
            self.outcomes.setdefault(s, {}).setdefault(a, []).extend([t] * listed[(s, a, t)])
        self.t_hat, self.r_hat = t_hat, r_hat

    def getStates(self):
        return self.states

    def getPossibleActions(self, state):
        return list(self.outcomes.get(state, {}))

    def getTransitionStatesAndProbs(self, state, action):
        return [(t, self.t_hat[(state, action, t)]) for t in self.outcomes[state][action]]

    def getReward(self, state, action, next_state):
        return self.r_hat[(state, action, next_state)]


def simulate_values(data: dict, count: int, listing: str = "once") -> dict:
    """The values of value iteration (the test's ``iterations``) on the right model after
    ``count`` episodes, each outcome listed once (right) or once per time it was seen
    ("seen": an outcome listed again at every observation)."""
    from autograder.kinds import _planning

    seen: dict = {}
    for transition in _passive.flat({"episodes": data["episodes"][:count]}):
        s, a, t, _ = _passive.decoded(transition)
        seen[(s, a, t)] = seen.get((s, a, t), 0) + 1
    listed = seen if listing == "seen" else dict.fromkeys(seen, 1)
    model = _Model(simulate(data, count, "pair"), simulate_rewards(data, count, "outcome"), listed)
    return _planning.value_iteration(model, data["agent"]["discount"], data["iterations"])


HINTS = {
    "state": "your T^ normalizes the counts over every action taken in the state; "
    "normalize per (state, action) pair",
    "all": "your T^ divides by the number of all transitions; divide by the times that "
    "action was taken in that state",
    "pair": "your R^ averages the rewards over every outcome of (state, action); average "
    "them per (state, action, nextState)",
    "last": "your R^ is the last reward seen; average every reward seen on that transition",
    "listed": "your T^ and R^ are right, but the values of value iteration on your learned "
    "MDP match a model that lists an outcome twice, once for every time it was seen: "
    "getObservedOutcomes must list each outcome of (state, action) once",
    "policy": "your model, values and Q-values are right, but your ValueIterationAgent's "
    "greedy action is not the action of the best Q-value: here rewards depend on the "
    "action, so computeActionFromValues must compare whole Q-values, reward included "
    "(q1's gridworlds give every action of a state the same reward, which hides this)",
}


def hint(data, position, output) -> str:
    count = data["checkpoints"][position][COUNT]
    model = compare.index_outputs(output)["model"]
    numbers = all(isinstance(p, float) and isinstance(r, float) for p, r in model.values())
    if not model or not numbers:
        return ""
    tolerance = compare.tolerance_of(data)

    def agrees(simulated, which):
        return all(
            compare.close(pair[which], simulated.get(key, 0.0), tolerance)
            for key, pair in model.items()
        )

    if not agrees(simulate(data, count, "pair"), 0):
        for normalize in ("state", "all"):
            if agrees(simulate(data, count, normalize), 0):
                return HINTS[normalize]
        return ""
    if not agrees(simulate_rewards(data, count, "outcome"), 1):
        for average in ("pair", "last"):
            if agrees(simulate_rewards(data, count, average), 1):
                return HINTS[average]
        return ""
    if "iterations" in data and not _passive.matches(
        output, simulate_values(data, count), tolerance
    ):
        if _passive.matches(output, simulate_values(data, count, "seen"), tolerance):
            return HINTS["listed"]
        return ""
    checkpoint = data["checkpoints"][position]
    found = compare.compare_checkpoint(checkpoint, compare.index_outputs(output), tolerance)
    if found and all(mismatch.what == "policy" for mismatch in found):
        return HINTS["policy"]
    return ""


def caught(data) -> dict:
    """``{mistake: caught}``: a T^ (R^) mistake is caught when at some checkpoint a
    probability (reward) the test stores differs, beyond the tolerance, from the right."""
    tolerance = compare.tolerance_of(data)
    mistakes: dict[str, tuple] = {"state": (simulate, "pair"), "all": (simulate, "pair")}
    mistakes.update({"pair": (simulate_rewards, "outcome"), "last": (simulate_rewards, "outcome")})
    found = dict.fromkeys(HINTS, False)
    for checkpoint in data["checkpoints"]:
        count = checkpoint[COUNT]
        keys = [
            (decode_state(e["state"]), e["action"], decode_state(e["next"]))
            for e in checkpoint.get("model", [])
        ]
        for name, (simulation, right_name) in mistakes.items():
            right, wrong = simulation(data, count, right_name), simulation(data, count, name)
            found[name] = found[name] or any(
                not compare.close(wrong.get(key, 0.0), right.get(key, 0.0), tolerance)
                for key in keys
            )
        states = [decode_state(entry["state"]) for entry in checkpoint.get("values", [])]
        if states and "iterations" in data:
            right, wrong = simulate_values(data, count), simulate_values(data, count, "seen")
            found["listed"] = found["listed"] or any(
                not compare.close(wrong.get(s, 0.0), right.get(s, 0.0), tolerance) for s in states
            )
        if checkpoint.get("policy") and "iterations" in data:
            found["policy"] = found["policy"] or _policy_without_reward_fails(
                data, count, checkpoint["policy"], tolerance
            )
    return found


def _policy_without_reward_fails(data, count, policy, tolerance) -> bool:
    """Whether a greedy action taken from the next states' values alone (the reward and
    the discount left out) is refused at some state of ``policy``, however it breaks ties."""
    values = simulate_values(data, count)
    t_hat = simulate(data, count, "pair")
    for entry in policy:
        accepted = entry["actions"]
        state = decode_state(entry["state"])
        outcomes: dict = {}
        for (s, a, t), p in t_hat.items():
            if s == state:
                outcomes[a] = outcomes.get(a, 0.0) + p * values.get(t, 0.0)
        if not outcomes or accepted == [None]:
            continue
        best = max(outcomes.values())
        chosen = [a for a, v in outcomes.items() if compare.close(v, best, tolerance)]
        if all(a not in accepted for a in chosen):
            return True
    return False


KIND = _passive.Passive(
    COUNT, work, hint, extra=("model", "values", "qvalues", "policy"), caught=caught
)
