"""Properties of the reference value iteration, on random grids and random finite MDPs.

These pin down the mathematics the tests cases rest on: one Bellman update is a
gamma-contraction, k iterations give the optimal k-step values (checked against brute
force over every non-stationary policy), enough iterations reach a fixed point, and
with non-negative rewards the values grow monotonically from zero.
"""

from __future__ import annotations

import itertools

from hypothesis import given
from hypothesis import strategies as st

from environments.classic import util
from environments.gridworld import Gridworld

from .independent import value_iteration as independent_vi
from .strategies import finite_mdps, grids

discounts = st.sampled_from([0.0, 0.3, 0.5, 0.9, 0.99])


def bellman(agent_class, mdp, discount, values):
    """One batch update applied to arbitrary values, through the agent's own code."""
    agent = agent_class(mdp, discount, 0)
    agent.values = util.Counter(values)
    agent.iterations = 1
    agent.runValueIteration()
    return {s: agent.getValue(s) for s in mdp.getStates()}


def value_functions(mdp):
    states = mdp.getStates()
    return st.lists(
        st.floats(-50, 50, allow_nan=False), min_size=len(states), max_size=len(states)
    ).map(lambda vs: dict(zip(states, vs)))


@given(st.data(), st.one_of(grids().map(Gridworld), finite_mdps()), discounts)
def test_one_update_is_a_gamma_contraction(reference_vi, data, mdp, discount):
    u = data.draw(value_functions(mdp))
    v = data.draw(value_functions(mdp))
    # Terminal states keep the value 0 whatever they held before.
    bu, bv = bellman(reference_vi, mdp, discount, u), bellman(reference_vi, mdp, discount, v)
    distance = max(abs(u[s] - v[s]) for s in u)
    after = max(abs(bu[s] - bv[s]) for s in bu)
    assert after <= discount * distance + 1e-9


def brute_force_values(mdp, discount, horizon):
    """max over all non-stationary deterministic policies of the expected k-step return."""
    states = mdp.getStates()
    choices = [mdp.getPossibleActions(s) or (None,) for s in states]
    rules = [dict(zip(states, rule)) for rule in itertools.product(*choices)]
    best = {s: float("-inf") for s in states}
    for policy in itertools.product(rules, repeat=horizon):
        worth = {s: 0.0 for s in states}
        for rule in reversed(policy):  # the last decision rule is applied last
            worth = {
                s: 0.0
                if rule[s] is None
                else sum(
                    p * (mdp.getReward(s, rule[s], t) + discount * worth[t])
                    for t, p in mdp.getTransitionStatesAndProbs(s, rule[s])
                )
                for s in states
            }
        for s in states:
            best[s] = max(best[s], worth[s])
    return best if horizon else {s: 0.0 for s in states}


@given(finite_mdps(max_states=3, max_actions=2), discounts, st.integers(0, 3))
def test_k_iterations_give_the_optimal_k_step_values(reference_vi, mdp, discount, k):
    agent = reference_vi(mdp, discount, k)
    expected = brute_force_values(mdp, discount, k)
    for state in mdp.getStates():
        assert abs(agent.getValue(state) - expected[state]) <= 1e-9


@given(st.one_of(grids().map(Gridworld), finite_mdps()), st.sampled_from([0.3, 0.5, 0.8]))
def test_enough_iterations_reach_a_fixed_point(reference_vi, mdp, discount):
    agent = reference_vi(mdp, discount, 120)
    for state in mdp.getStates():
        actions = mdp.getPossibleActions(state)
        target = max((agent.getQValue(state, a) for a in actions), default=0.0)
        assert abs(agent.getValue(state) - target) <= 1e-6
        if actions:
            assert agent.getQValue(state, agent.getPolicy(state)) >= target - 1e-12


@given(finite_mdps(), st.sampled_from([0.5, 0.9]))
def test_values_grow_monotonically_with_non_negative_rewards(reference_vi, mdp, discount):
    for key in mdp.rewards:
        mdp.rewards[key] = abs(mdp.rewards[key])
    previous = None
    for k in range(6):
        agent = reference_vi(mdp, discount, k)
        current = {s: agent.getValue(s) for s in mdp.getStates()}
        if previous is not None:
            assert all(current[s] >= previous[s] - 1e-12 for s in current)
        previous = current


@given(
    grids(),
    st.floats(0, 0.5),
    st.integers(-2, 2).map(lambda r: r / 10),
    discounts,
    st.integers(0, 12),
)
def test_reference_agrees_with_the_independent_implementation(
    reference_vi, rows, noise, living, discount, k
):
    agent = reference_vi(Gridworld(rows, noise=noise, living_reward=living), discount, k)
    values, qvalues = independent_vi(rows, noise, living, discount, k)
    for state, value in values.items():
        assert abs(agent.getValue(state) - value) <= 1e-9
    for (state, action), q in qvalues.items():
        assert abs(agent.getQValue(state, action) - q) <= 1e-9


def by_definition(mdp, discount, iterations):
    """``iterations`` rounds of max over actions of the grader's q_value, from V = 0."""
    from autograder.kinds import _planning

    values = {state: 0.0 for state in mdp.getStates()}
    for _ in range(iterations):
        values = {
            state: max(
                (
                    _planning.q_value(mdp, values, state, action, discount)
                    for action in mdp.getPossibleActions(state)
                ),
                default=0.0,
            )
            for state in mdp.getStates()
        }
    return values


@given(st.one_of(grids().map(Gridworld), finite_mdps()), discounts, st.integers(0, 12))
def test_the_graders_value_iteration_is_the_plain_definition_to_the_last_bit(
    mdp, discount, iterations
):
    """The grader's own planner (the analysis questions) reads the MDP once; its values
    are exactly those of max over actions of q_value, round after round."""
    from autograder.kinds import _planning

    values = by_definition(mdp, discount, iterations)
    fast = _planning.value_iteration(mdp, discount, iterations)
    assert {s: repr(v) for s, v in fast.items()} == {s: repr(v) for s, v in values.items()}


@given(grids(), st.floats(0, 0.5), discounts, st.integers(20, 120))
def test_the_graders_value_iteration_stops_early_only_at_an_exact_fixed_point(
    rows, noise, discount, iterations
):
    """Stopping once a round changes nothing (design note 85) gives the values of every
    round run, to the last bit: a stop at a tolerance would not."""
    from autograder.kinds import _planning

    mdp = Gridworld(rows, noise=noise)
    values = by_definition(mdp, discount, iterations)
    fast = _planning.value_iteration(mdp, discount, iterations)
    assert {s: repr(v) for s, v in fast.items()} == {s: repr(v) for s, v in values.items()}
