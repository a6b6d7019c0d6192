# qlearningAgents.py -- reference solution (instructor-only; not in the handout)
import random, util, math

from game import *
from learningAgents import ReinforcementAgent
from featureExtractors import *


class QLearningAgent(ReinforcementAgent):
    """Tabular Q-learning with epsilon-greedy exploration."""

    def __init__(self, **args):
        ReinforcementAgent.__init__(self, **args)
        self.qvalues = util.Counter()

    def getQValue(self, state, action):
        return self.qvalues[(state, action)]

    def computeValueFromQValues(self, state):
        actions = self.getLegalActions(state)
        if not actions:
            return 0.0
        return max(self.getQValue(state, action) for action in actions)

    def computeActionFromQValues(self, state):
        actions = self.getLegalActions(state)
        if not actions:
            return None
        best = max(self.getQValue(state, action) for action in actions)
        return random.choice([a for a in actions if self.getQValue(state, a) == best])

    def getAction(self, state):
        actions = self.getLegalActions(state)
        if not actions:
            return None
        if util.flipCoin(self.epsilon):
            return random.choice(actions)
        return self.computeActionFromQValues(state)

    def update(self, state, action, nextState, reward):
        sample = reward + self.discount * self.computeValueFromQValues(nextState)
        old = self.getQValue(state, action)
        self.qvalues[(state, action)] = (1 - self.alpha) * old + self.alpha * sample

    def getPolicy(self, state):
        return self.computeActionFromQValues(state)

    def getValue(self, state):
        return self.computeValueFromQValues(state)


class PacmanQAgent(QLearningAgent):
    """QLearningAgent with defaults for the Pac-Man game (kept for classic files)."""

    def __init__(self, epsilon=0.05, gamma=0.8, alpha=0.2, numTraining=0, **args):
        args["epsilon"] = epsilon
        args["gamma"] = gamma
        args["alpha"] = alpha
        args["numTraining"] = numTraining
        self.index = 0
        QLearningAgent.__init__(self, **args)

    def getAction(self, state):
        action = QLearningAgent.getAction(self, state)
        self.doAction(state, action)
        return action


class ApproximateQAgent(PacmanQAgent):
    """Approximate Q-learning: Q(s, a) = w . f(s, a), one weight per feature."""

    def __init__(self, extractor="IdentityExtractor", **args):
        self.featExtractor = util.lookup(extractor, globals())()
        PacmanQAgent.__init__(self, **args)
        self.weights = util.Counter()

    def getWeights(self):
        return self.weights

    def getQValue(self, state, action):
        return self.weights * self.featExtractor.getFeatures(state, action)

    def update(self, state, action, nextState, reward):
        features = self.featExtractor.getFeatures(state, action)
        target = reward + self.discount * self.computeValueFromQValues(nextState)
        difference = target - self.getQValue(state, action)
        for feature, value in features.items():
            self.weights[feature] += self.alpha * difference * value

    def final(self, state):
        PacmanQAgent.final(self, state)
