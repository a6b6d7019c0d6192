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
