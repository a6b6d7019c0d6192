"""The Markov decision process interface that agent code programs against."""


class MarkovDecisionProcess:
    """A finite MDP. Subclasses supply every method below."""

    def getStates(self):
        """Every state of the MDP, in a fixed order."""
        raise NotImplementedError

    def getStartState(self):
        """The state an episode starts in."""
        raise NotImplementedError

    def getPossibleActions(self, state):
        """The actions available in ``state`` (empty for a terminal state)."""
        raise NotImplementedError

    def getTransitionStatesAndProbs(self, state, action):
        """A list of ``(nextState, probability)`` pairs for taking ``action`` in ``state``."""
        raise NotImplementedError

    def getReward(self, state, action, nextState):
        """The reward for the transition ``state --action--> nextState``."""
        raise NotImplementedError

    def isTerminal(self, state):
        """True when no further action can be taken from ``state``."""
        raise NotImplementedError
