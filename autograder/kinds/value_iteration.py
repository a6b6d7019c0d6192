"""Value iteration on a gridworld: ``ValueIterationAgent`` (batch), and for the kinds
``async_value_iteration`` (an alias of this module in the registry) and
``prioritized_sweeping`` the asynchronous and prioritized-sweeping agents, which take
the same inputs (the test's ``agent.class`` says which).

Each checkpoint builds a fresh agent with its number of iterations on a fresh MDP, then
reads every state's value, every legal action's Q-value and the greedy action.
"""

from __future__ import annotations

from autograder import compare
from autograder.display import plural
from autograder.kinds import _common


def answer_schema() -> dict:
    return _common.checkpoints_answer(_common.READOUT)


def check(data: dict, where: str) -> None:
    gridworld = _common.check_gridworld(data["environment"], where)
    _common.check_states(
        data, set(gridworld.getStates()), where, legal=gridworld.getPossibleActions
    )


def payload(data: dict) -> dict:
    return {
        "environment": data["environment"],
        "agent": data["agent"],
        "iterations": [checkpoint["iterations"] for checkpoint in data["checkpoints"]],
    }


def work(payload: dict, ctx) -> dict:
    agent_spec = payload["agent"]
    cls = _common.load_agent_class(ctx, agent_spec["class"])
    discount = agent_spec["discount"]
    extra = [agent_spec["theta"]] if "theta" in agent_spec else []
    shown_extra = f", theta={agent_spec['theta']}" if extra else ""
    outputs = []
    for iterations in payload["iterations"]:
        mdp = _common.build_gridworld(payload["environment"])
        states = mdp.getStates()
        agent = ctx.call(
            f"constructing {cls.__name__}(mdp, discount={discount}, "
            f"iterations={iterations}{shown_extra})",
            cls,
            mdp,
            discount,
            iterations,
            *extra,
        )
        ctx.doing = f"reading the agent after {plural(iterations, 'iteration')}"
        outputs.append(_common.read_agent(agent, ctx, states, mdp.getPossibleActions))
    return {"checkpoints": outputs}


grade = _common.checkpoint_grader(
    payload,
    lambda position, checkpoint: f"after {plural(checkpoint['iterations'], 'iteration')}",
    hint=lambda *failure: mistake_hint(*failure),  # (data, position, outputs, mismatches)
    details=("actual", "mismatches"),
)


# -- known mistakes of batch value iteration, told by simulating them -------------------
MISTAKES = {
    "in_place": "updating self.values in place during a round: batch value iteration "
    "computes every new value from the last round's values (a new util.Counter each "
    "round, stored when the round ends)",
    "no_discount": "leaving out the discount: Q(s, a) = sum over s' of "
    "T(s, a, s') * (R(s, a, s') + discount * V(s'))",
    "reward_outside": "adding each outcome's reward without its probability: "
    "sum over s' of T(s, a, s') * (R(s, a, s') + discount * V(s'))",
    "extra_iteration": "one round more than asked: run exactly self.iterations rounds",
    "max_from_zero": "a best Q-value that starts at 0: a state whose every action costs "
    "has a value below 0 (start from the first action's Q-value)",
}
READINGS = {
    "policy": "the values and Q-values are right but the greedy action is not: getPolicy "
    "(computeActionFromValues) must return an action of the best Q-value",
    "none": "the values and Q-values are right but the greedy action is not: getPolicy "
    "(computeActionFromValues) must return None at a state without legal actions",
}


def simulate(data: dict, variant: str) -> dict:
    """``{iterations: {state: value}}`` at each checkpoint, of batch value iteration done
    right (``"right"``) or with the known mistake ``variant``."""
    mdp = _common.check_environment(data["environment"], "")
    discount = data["agent"]["discount"]
    states = mdp.getStates()
    model = {
        state: [
            [
                (p, mdp.getReward(state, action, t), t)
                for t, p in mdp.getTransitionStatesAndProbs(state, action)
            ]
            for action in mdp.getPossibleActions(state)
        ]
        for state in states
    }
    gamma = 1.0 if variant == "no_discount" else discount

    def best_q(state, values):
        best = 0.0 if variant == "max_from_zero" else None
        for outcomes in model[state]:
            if variant == "reward_outside":
                q = sum(reward + p * gamma * values.get(t, 0.0) for p, reward, t in outcomes)
            else:
                q = sum(p * (reward + gamma * values.get(t, 0.0)) for p, reward, t in outcomes)
            best = q if best is None or q > best else best
        return best

    tables = {}
    for checkpoint in data["checkpoints"]:
        rounds = checkpoint["iterations"] + (1 if variant == "extra_iteration" else 0)
        values: dict = {}
        for _ in range(rounds):
            fresh = values if variant == "in_place" else dict(values)
            for state in states:
                if model[state]:
                    fresh[state] = best_q(state, values)
            values = fresh
        tables[checkpoint["iterations"]] = values
    return tables


def _agrees(actual: dict, simulated: dict, tolerance) -> bool:
    return all(compare.close(v, simulated.get(s, 0.0), tolerance) for s, v in actual.items())


def mistake_hint(data: dict, position: int, outputs: list, mismatches) -> str:
    """For batch value iteration: the known mistake whose values the agent's match at
    every checkpoint (where they are all numbers), or a right reading's slip; else ""."""
    if mismatches and all(m.what == "policy" for m in mismatches):
        without = [m.expected == [None] for m in mismatches]  # states without actions
        if all(without):
            return READINGS["none"]
        return "" if any(without) else READINGS["policy"]
    if data["agent"]["class"] != "ValueIterationAgent":
        return ""
    readings = []
    for checkpoint, output in zip(data["checkpoints"], outputs):
        actual = compare.index_outputs(output)["values"]
        if not actual or not all(isinstance(v, float) for v in actual.values()):
            return ""
        readings.append((checkpoint["iterations"], actual))
    tolerance = compare.tolerance_of(data)

    def agrees(variant):
        tables = simulate(data, variant)
        return all(_agrees(actual, tables[n], tolerance) for n, actual in readings)

    right = simulate(data, "right")
    wrong_states = max(
        sum(not compare.close(v, right[n].get(s, 0.0), tolerance) for s, v in actual.items())
        for n, actual in readings
    )
    if wrong_states < 2:  # one wrong state is no evidence of a mistake made everywhere
        return ""
    matches = [hint for variant, hint in MISTAKES.items() if agrees(variant)]
    if len(matches) == 1:
        return f"your values match {matches[0]}"
    return ""


def mistakes_caught(data: dict) -> dict:
    """``{mistake: caught}`` for batch value iteration's known mistakes: caught when at
    some checkpoint a value the test stores differs between the mistake's simulation and
    the right one."""
    if data["agent"]["class"] != "ValueIterationAgent":
        return {}
    tolerance = compare.tolerance_of(data)
    right = simulate(data, "right")
    found = {}
    for name in MISTAKES:
        wrong = simulate(data, name)
        found[name] = any(
            not compare.close(
                wrong[cp["iterations"]].get(s, 0.0), right[cp["iterations"]].get(s, 0.0), tolerance
            )
            for cp in data["checkpoints"]
            for s in {_common.decode_state(e["state"]) for e in cp.get("values", [])}
        )
    return found


def skeleton(data: dict) -> dict:
    """The test's inputs without its expectations (what ``generate`` fills in)."""
    return _common.checkpoint_inputs(data, "iterations")


def generate(data: dict, run) -> dict:
    """Fill in every checkpoint's expectations from the reference (``run(payload)``)."""
    outputs = run(payload(data))["checkpoints"]
    tolerance = compare.tolerance_of(data)
    for checkpoint, output in zip(data["checkpoints"], outputs):
        checkpoint.update(_common.expectations(output, tolerance))
    return data


def from_spec(spec: dict) -> dict:
    """A test's inputs from a generator spec: checkpoints may be plain iteration counts."""
    data = dict(spec)
    data["checkpoints"] = [
        cp if isinstance(cp, dict) else {"iterations": cp} for cp in data["checkpoints"]
    ]
    return data
