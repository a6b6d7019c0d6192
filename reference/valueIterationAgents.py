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


class AsynchronousValueIterationAgent(ValueIterationAgent):
    """Cyclic value iteration: one state per iteration, in getStates() order."""

    def __init__(self, mdp, discount=0.9, iterations=1000):
        ValueIterationAgent.__init__(self, mdp, discount, iterations)

    def runValueIteration(self):
        states = self.mdp.getStates()
        if not states:
            return
        for iteration in range(self.iterations):
            state = states[iteration % len(states)]
            if self.mdp.isTerminal(state):
                continue
            actions = self.mdp.getPossibleActions(state)
            if actions:
                self.values[state] = max(self.computeQValueFromValues(state, a) for a in actions)


class PrioritizedSweepingValueIterationAgent(AsynchronousValueIterationAgent):
    """Prioritized sweeping: update first the states whose Bellman error is largest."""

    def __init__(self, mdp, discount=0.9, iterations=100, theta=1e-5):
        self.theta = theta
        ValueIterationAgent.__init__(self, mdp, discount, iterations)

    def _best_q(self, state):
        return max(
            self.computeQValueFromValues(state, a) for a in self.mdp.getPossibleActions(state)
        )

    def runValueIteration(self):
        states = self.mdp.getStates()
        predecessors = {state: [] for state in states}
        for state in states:
            for action in self.mdp.getPossibleActions(state):
                for nextState, prob in self.mdp.getTransitionStatesAndProbs(state, action):
                    if prob > 0 and state not in predecessors[nextState]:
                        predecessors[nextState].append(state)
        queue = util.PriorityQueue()
        for state in states:
            if not self.mdp.isTerminal(state) and self.mdp.getPossibleActions(state):
                queue.update(state, -abs(self.values[state] - self._best_q(state)))
        for _ in range(self.iterations):
            if queue.isEmpty():
                return
            state = queue.pop()
            if not self.mdp.isTerminal(state):
                self.values[state] = self._best_q(state)
            for predecessor in predecessors[state]:
                if self.mdp.isTerminal(predecessor):
                    continue
                error = abs(self.values[predecessor] - self._best_q(predecessor))
                if error > self.theta:
                    queue.update(predecessor, -error)
