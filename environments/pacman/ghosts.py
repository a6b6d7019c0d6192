"""Ghost agents, with the classic ``ghostAgents`` API (``getAction``, ``getDistribution``).

A ghost chooses with exactly one ``random.random()`` draw per move from Python's global
generator: its distribution over the legal actions is normalised, the actions are put
in sorted order (East, North, South, West), renormalised when the weights do not sum to
exactly 1, and the first action whose cumulative weight reaches the draw is taken. The
arithmetic is the classic's, step for step, so the same draw picks the same action.

* :class:`RandomGhost`: equal weight on every legal action.
* :class:`DirectionalGhost`: the actions that bring it closest to Pac-Man (farthest when
  scared, its speed then 0.5) share ``prob_attack`` (``prob_scaredFlee``); every legal
  action shares the rest.
"""

from __future__ import annotations

import random

from environments.classic import util
from environments.classic.game import Agent, Directions
from environments.pacman import engine


def normalized(pairs):
    """``(key, weight)`` pairs scaled to sum to 1, summed in the order given."""
    total = float(sum(weight for _, weight in pairs))
    if total == 0:
        return list(pairs)
    return [(key, weight / total) for key, weight in pairs]


def draw(distribution, rng=random):
    """One action from a ``{action: weight}`` mapping, with one ``rng.random()``."""
    pairs = sorted(distribution.items())
    weights = [weight for _, weight in pairs]
    total = sum(weights)
    if total != 1:
        weights = [weight / float(total) for weight in weights]
    choice = rng.random()
    cumulative = 0.0
    for (action, _), weight in zip(pairs, weights):
        cumulative += weight
        if choice <= cumulative:
            return action
    return pairs[-1][0]


_UNIFORM: dict[int, tuple[float, ...]] = {}


def _uniform_thresholds(count):
    """The cumulative weights ``draw`` computes for ``count`` equally weighted actions."""
    thresholds = _UNIFORM.get(count)
    if thresholds is None:
        weights = [weight for _, weight in normalized([(i, 1.0) for i in range(count)])]
        total = sum(weights)
        if total != 1:
            weights = [weight / float(total) for weight in weights]
        thresholds, cumulative = [], 0.0
        for weight in weights:
            cumulative += weight
            thresholds.append(cumulative)
        thresholds = _UNIFORM[count] = tuple(thresholds)
    return thresholds


class GhostAgent(Agent):
    """A ghost: ``getDistribution(state)`` gives weights over its legal actions;
    ``getAction`` draws from them (Stop when there is nothing to draw from). ``rng`` is
    where the draws come from: Python's global generator, as in the classic, unless an
    instance is given its own ``random.Random``."""

    rng = random

    def __init__(self, index):
        self.index = index

    def getAction(self, state):
        distribution = self.getDistribution(state)
        if len(distribution) == 0:
            return Directions.STOP
        return draw(distribution, self.rng)

    def getDistribution(self, state):
        """A ``util.Counter`` over the legal actions (subclasses write this)."""
        util.raiseNotDefined()


class RandomGhost(GhostAgent):
    """A ghost that picks uniformly among its legal actions."""

    def getDistribution(self, state):
        distribution = util.Counter()
        legal = state.getLegalActions(self.index)
        for action, weight in normalized([(action, 1.0) for action in legal]):
            distribution[action] = weight
        return distribution

    def getAction(self, state):
        if type(self).getDistribution is not RandomGhost.getDistribution or not isinstance(
            state, engine.GameState
        ):
            return GhostAgent.getAction(self, state)
        # The same draw as GhostAgent.getAction, without building the Counter.
        if state._win or state._lose:
            return Directions.STOP
        legal = state._legal(self.index)
        if not legal:
            return Directions.STOP
        ordered = sorted(legal)
        choice = self.rng.random()
        for action, threshold in zip(ordered, _uniform_thresholds(len(ordered))):
            if choice <= threshold:
                return action
        return ordered[-1]


class DirectionalGhost(GhostAgent):
    """A ghost that prefers to chase Pac-Man (or to flee him while scared)."""

    def __init__(self, index, prob_attack=0.8, prob_scaredFlee=0.8):
        self.index = index
        self.prob_attack = prob_attack
        self.prob_scaredFlee = prob_scaredFlee

    def getDistribution(self, state):
        legal = state.getLegalActions(self.index)
        distribution = util.Counter()
        if not legal:
            return distribution
        scared = state.getGhostState(self.index).scaredTimer > 0
        speed = 0.5 if scared else 1
        x, y = state.getGhostPosition(self.index)
        px, py = state.getPacmanPosition()
        distances = []
        for action in legal:
            dx, dy = engine.VECTORS[action]
            distances.append(abs(x + dx * speed - px) + abs(y + dy * speed - py))
        if scared:
            target, share = max(distances), self.prob_scaredFlee
        else:
            target, share = min(distances), self.prob_attack
        best = [action for action, distance in zip(legal, distances) if distance == target]
        weights = {}
        for action in best:
            weights[action] = share / len(best)
        for action in legal:
            weights[action] = weights.get(action, 0) + (1 - share) / len(legal)
        for action, weight in normalized(list(weights.items())):
            distribution[action] = weight
        return distribution


GHOST_TYPES = {"RandomGhost": RandomGhost, "DirectionalGhost": DirectionalGhost}
