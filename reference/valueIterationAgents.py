# valueIterationAgents.py -- reference solution (instructor-only; not in the handout)
import mdp
import util
from learningAgents import ValueEstimationAgent


class ValueIterationAgent(ValueEstimationAgent):
    """Batch value iteration, run in the constructor."""

    def __init__(self, mdp, discount=0.9, iterations=100):
        self.mdp = mdp
        self.discount = discount
        self.iterations = iterations
        self.values = util.Counter()
        self.runValueIteration()

    def runValueIteration(self):
        states = self.mdp.getStates()
        for _ in range(self.iterations):
            updated = util.Counter()
            for state in states:
                actions = self.mdp.getPossibleActions(state)
                if actions:
                    updated[state] = max(self.computeQValueFromValues(state, a) for a in actions)
            self.values = updated

    def getValue(self, state):
        return self.values[state]

    def computeQValueFromValues(self, state, action):
        values = self.values
        total = 0.0
        for nextState, prob in self.mdp.getTransitionStatesAndProbs(state, action):
            reward = self.mdp.getReward(state, action, nextState)
            total += prob * (reward + self.discount * dict.get(values, nextState, 0.0))
        return total

    def computeActionFromValues(self, state):
        best_action, best_q = None, None
        for action in self.mdp.getPossibleActions(state):
            q = self.computeQValueFromValues(state, action)
            if best_q is None or q > best_q:
                best_action, best_q = action, q
        return best_action

    def getPolicy(self, state):
        return self.computeActionFromValues(state)

    def getAction(self, state):
        return self.computeActionFromValues(state)

    def getQValue(self, state, action):
        return self.computeQValueFromValues(state, action)
