"""The grader's own planning and learning, for the kinds where the agent's part is a few
numbers (the analysis questions): value iteration, a tabular Q-learner, and the greedy
walks of a policy, ties included. Runs in the grader process on the grader's MDPs; no
agent code is involved, so what it finds is the grader's own finding.

A greedy walk follows the best actions on a noise-free grid. Where several actions tie
(within :data:`TIE`), a correct agent may take any of them, so :func:`walks` considers
every choice: the walk's outcome is the set of what the branches do.
"""

from __future__ import annotations

import random

from autograder.records import field, record

TIE = 1e-9  # Q-values this close (absolute, or relative to their size) are tied


def value_iteration(mdp, discount: float, iterations: int) -> dict:
    """Batch value iteration: ``iterations`` rounds from V = 0. The MDP's transitions and
    rewards are read once; each Q-value adds the same terms in the same order as
    :func:`q_value`, and the best is kept as ``max`` keeps it, so the values are the same
    to the last bit. A round that changes nothing ends the rounds: each round is the same
    function of the last one's values, so every later round would give them again. (No
    value is ever -0.0, as every Q-value starts from the integer 0, and a NaN never
    equals itself: ``==`` with the same type is the bits' equality here.)"""
    model = []
    for state in mdp.getStates():
        actions = []
        for action in mdp.getPossibleActions(state):
            outcomes = mdp.getTransitionStatesAndProbs(state, action)
            actions.append([(p, mdp.getReward(state, action, t), t) for t, p in outcomes])
        model.append((state, actions))
    values = {state: 0.0 for state, _ in model}
    for _ in range(iterations):
        fresh = {}
        for state, actions in model:
            best = None
            for outcomes in actions:
                q = 0
                for p, reward, target in outcomes:
                    q += p * (reward + discount * values[target])
                if best is None or q > best:
                    best = q
            fresh[state] = 0.0 if best is None else best
        if fresh == values and all(type(fresh[s]) is type(values[s]) for s in fresh):
            break  # a fixed point, to the last bit
        values = fresh
    return values


def q_value(mdp, values: dict, state, action, discount: float) -> float:
    return sum(
        p * (mdp.getReward(state, action, t) + discount * values[t])
        for t, p in mdp.getTransitionStatesAndProbs(state, action)
    )


def tied(a: float, b: float) -> bool:
    return abs(a - b) <= TIE * max(1.0, abs(a), abs(b))


def best_actions(q_of: dict) -> list:
    """The actions whose Q-value ties with the best, in their order (``q_of``: action ->
    Q-value)."""
    if not q_of:
        return []
    best = max(q_of.values())
    return [a for a, q in q_of.items() if tied(q, best)]


def planned_policy(mdp, discount: float, iterations: int):
    """``state -> best actions`` of value iteration on ``mdp``."""
    values = value_iteration(mdp, discount, iterations)

    def best(state):
        return best_actions(
            {a: q_value(mdp, values, state, a, discount) for a in mdp.getPossibleActions(state)}
        )

    return best


def table_policy(q: dict):
    """``state -> best actions`` of a table ``state -> {action: Q}``."""
    return lambda state: best_actions(q[state])


@record
class Walks:
    """What the greedy walks from the start can do, over every choice among ties."""

    path: list  # the walk that always takes the first of the tied actions
    exits: set  # the exits some walk reaches
    loops: bool  # some walk never reaches an exit
    visited: set  # every state some walk visits
    ties: list = field(default_factory=list)  # (state, tied actions), path's first
    successors: dict = field(default_factory=dict)  # state -> states a choice leads to

    def outcomes(self) -> set:
        """Where the walks end: exits, and None for a walk that never reaches one."""
        return set(self.exits) | ({None} if self.loops else set())

    def reaches_avoiding(self, exit_state, avoid: set) -> bool:
        """Whether some walk reaches ``exit_state`` without visiting a state of ``avoid``."""
        start = self.path[0]
        if start in avoid:
            return False
        seen, stack = {start}, [start]
        while stack:
            state = stack.pop()
            if state == exit_state:
                return True
            for target in self.successors.get(state, ()):
                if target not in seen and target not in avoid:
                    seen.add(target)
                    stack.append(target)
        return False


def walks(plain, start, best) -> Walks:
    """The greedy walks from ``start`` on the noise-free MDP ``plain``, ``best(state)``
    giving the tied best actions of a state."""

    def step(state, action):
        (target, _), *_ = plain.getTransitionStatesAndProbs(state, action)
        return target

    path, state, seen = [start], start, {start}
    while True:  # the walk of first choices; it ends at an exit or where it loops
        actions = best(state)
        if not actions:
            break
        target = step(state, actions[0])
        if plain.isTerminal(target) or target in seen:
            break
        path.append(target)
        seen.add(target)
        state = target
    exits, visited, ties = set(), {start}, []
    successors: dict = {}
    stack = [start]
    while stack:  # every state some choice reaches
        state = stack.pop()
        actions = best(state)
        if len(actions) > 1:
            ties.append((state, actions))
        successors[state] = []
        for action in actions:
            target = step(state, action)
            if plain.isTerminal(target):
                exits.add(state)
                continue
            successors[state].append(target)
            if target not in visited:
                visited.add(target)
                stack.append(target)
    ties.sort(key=lambda entry: path.index(entry[0]) if entry[0] in path else len(path))
    return Walks(path, exits, _has_cycle(successors, start), visited, ties, successors)


def _has_cycle(successors: dict, start) -> bool:
    """Whether a walk from ``start`` can go on for ever (a cycle in the choice graph)."""
    state_of = {}  # 1: on the current branch, 2: done
    stack = [(start, iter(successors.get(start, ())))]
    state_of[start] = 1
    while stack:
        node, children = stack[-1]
        for child in children:
            mark = state_of.get(child)
            if mark == 1:
                return True
            if mark is None:
                state_of[child] = 1
                stack.append((child, iter(successors.get(child, ()))))
                break
        else:
            state_of[node] = 2
            stack.pop()
    return False


def q_learning(mdp, epsilon, alpha, discount, episodes, max_steps, seed):
    """A tabular Q-learner trained by acting on ``mdp`` (epsilon-greedy, ties broken at
    random), seeded: its Q-values, as ``state -> {action: Q}``."""
    from environments.gridworld import GridworldEnvironment

    rng = random.Random(seed)
    environment = GridworldEnvironment(mdp, rng=random.Random(seed + 1))
    q: dict = {}

    def q_of(state) -> dict:
        return {a: q.get((state, a), 0.0) for a in mdp.getPossibleActions(state)}

    for _ in range(episodes):
        environment.reset()
        for _ in range(max_steps):
            state = environment.getCurrentState()
            legal = mdp.getPossibleActions(state)
            if not legal:
                break
            if rng.random() < epsilon:
                action = rng.choice(legal)
            else:
                action = rng.choice(best_actions(q_of(state)))
            target, reward = environment.doAction(action)
            future = max(q_of(target).values(), default=0.0)
            old = q.get((state, action), 0.0)
            q[(state, action)] = (1 - alpha) * old + alpha * (reward + discount * future)
    return {state: q_of(state) for state in mdp.getStates()}
