"""The interface of an environment that a learning agent acts in."""


class Environment:
    """An environment with a current state that actions move on."""

    def getCurrentState(self):
        """The state the environment is in now."""
        raise NotImplementedError

    def getPossibleActions(self, state):
        """The actions available in ``state``; none in a terminal state."""
        raise NotImplementedError

    def doAction(self, action):
        """Take ``action`` in the current state; return ``(nextState, reward)``."""
        raise NotImplementedError

    def reset(self):
        """Return to the start state."""
        raise NotImplementedError

    def isTerminal(self):
        """True when the current state offers no action."""
        state = self.getCurrentState()
        return len(self.getPossibleActions(state)) == 0
