"""Prioritized sweeping value iteration: the value_iteration kind, another class (and
theta).

Which state a priority queue pops among equal priorities depends on the order in which
an implementation visits predecessors, and correct solutions differ there. So the
generator also runs prioritized sweeping itself with the predecessors in three orders
and refuses a test whose expectations depend on that order."""

from autograder import compare
from autograder.kinds import _common
from autograder.kinds.value_iteration import (  # noqa: F401  (the kind's interface)
    answer_schema,
    check,
    from_spec,
    grade,
    payload,
    skeleton,
    work,
)
from autograder.kinds.value_iteration import generate as _generate
from autograder.protocol import decode_state as state_key


def sweep(mdp, discount: float, iterations: int, theta: float, order) -> dict:
    """Prioritized sweeping as the students' docstring states it, with the classic
    ``util.PriorityQueue`` (whose ties follow insertion order), and with ``order(list)``
    arranging each list of predecessors."""
    from environments.classic import util

    states = mdp.getStates()
    values = {s: 0.0 for s in states}
    predecessors: dict = {s: [] for s in states}
    for s in states:
        for a in mdp.getPossibleActions(s):
            for t, p in mdp.getTransitionStatesAndProbs(s, a):
                if p > 0 and s not in predecessors[t]:
                    predecessors[t].append(s)

    def best(s):
        return max(
            sum(
                p * (mdp.getReward(s, a, t) + discount * values[t])
                for t, p in mdp.getTransitionStatesAndProbs(s, a)
            )
            for a in mdp.getPossibleActions(s)
        )

    queue = util.PriorityQueue()
    for s in states:
        if mdp.getPossibleActions(s):
            queue.push(s, -abs(values[s] - best(s)))
    for _ in range(iterations):
        if queue.isEmpty():
            break
        s = queue.pop()
        if mdp.getPossibleActions(s):
            values[s] = best(s)
        for p in order(predecessors[s]):
            if mdp.getPossibleActions(p):
                error = abs(values[p] - best(p))
                if error > theta:
                    queue.update(p, -error)
    return values


ORDERS = (list, lambda items: list(reversed(items)), lambda items: sorted(items, key=repr))


def generate(data: dict, run) -> dict:
    data = _generate(data, run)
    tolerance = compare.tolerance_of(data)
    mdp = _common.check_gridworld(data["environment"], "")
    agent = data["agent"]
    for checkpoint in data["checkpoints"]:
        stored = {state_key(e["state"]): e["value"] for e in checkpoint.get("values", [])}
        for order in ORDERS:
            values = sweep(
                mdp, agent["discount"], checkpoint["iterations"], agent.get("theta", 1e-5), order
            )
            for state, value in stored.items():
                if not compare.close(values[state], value, tolerance):
                    raise ValueError(
                        f"after {checkpoint['iterations']} iterations the value of {state!r} "
                        "depends on the order in which predecessors are visited: choose "
                        "another grid or other parameters"
                    )
    return data
