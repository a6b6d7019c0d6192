"""Base classes for agents that estimate values and agents that learn from experience."""

from environments.classic.game import Agent


class ValueEstimationAgent(Agent):
    """An agent that keeps estimates of values, Q-values and a policy.

    ``alpha`` is the learning rate, ``epsilon`` the exploration rate, ``gamma`` the
    discount (stored as ``self.discount``) and ``numTraining`` the number of training
    episodes.
    """

    def __init__(self, alpha=1.0, epsilon=0.05, gamma=0.8, numTraining=10):
        self.alpha = float(alpha)
        self.epsilon = float(epsilon)
        self.discount = float(gamma)
        self.numTraining = int(numTraining)

    def getQValue(self, state, action):
        """The estimated value of taking ``action`` in ``state``."""
        raise NotImplementedError

    def getValue(self, state):
        """The estimated value of ``state``: the best Q-value over its legal actions."""
        raise NotImplementedError

    def getPolicy(self, state):
        """The best action in ``state`` (None when there is none)."""
        raise NotImplementedError

    def getAction(self, state):
        """The action to take in ``state``, possibly exploring."""
        raise NotImplementedError


class ReinforcementAgent(ValueEstimationAgent):
    """An agent that learns from observed transitions.

    Subclasses write ``update(state, action, nextState, reward)`` and ``getAction``.
    The environment loop calls ``startEpisode``, then ``observeTransition`` after each
    step (which calls ``update``), then ``stopEpisode``. After ``numTraining`` episodes,
    exploration and learning are switched off (``epsilon`` and ``alpha`` become 0).
    """

    def __init__(self, actionFn=None, numTraining=100, epsilon=0.5, alpha=0.5, gamma=1):
        if actionFn is None:
            actionFn = _legal_actions_of_state
        self.actionFn = actionFn
        self.episodesSoFar = 0
        self.accumTrainRewards = 0.0
        self.accumTestRewards = 0.0
        self.numTraining = int(numTraining)
        self.epsilon = float(epsilon)
        self.alpha = float(alpha)
        self.discount = float(gamma)
        self.lastState = None
        self.lastAction = None
        self.episodeRewards = 0.0
        self.lastWindowAccumRewards = 0.0

    def update(self, state, action, nextState, reward):
        """Learn from one transition. Subclasses implement this."""
        raise NotImplementedError

    def getLegalActions(self, state):
        """The actions available in ``state``, from the environment's action function."""
        return self.actionFn(state)

    def observeTransition(self, state, action, nextState, deltaReward):
        """Record the reward of one step and learn from it."""
        self.episodeRewards += deltaReward
        self.update(state, action, nextState, deltaReward)

    def startEpisode(self):
        """Called by the environment loop before an episode."""
        self.lastState = None
        self.lastAction = None
        self.episodeRewards = 0.0

    def stopEpisode(self):
        """Called after an episode; ends exploration and learning after training."""
        if self.episodesSoFar < self.numTraining:
            self.accumTrainRewards += self.episodeRewards
        else:
            self.accumTestRewards += self.episodeRewards
        self.episodesSoFar += 1
        if self.episodesSoFar >= self.numTraining:
            self.epsilon = 0.0
            self.alpha = 0.0

    def isInTraining(self):
        return self.episodesSoFar < self.numTraining

    def isInTesting(self):
        return not self.isInTraining()

    def setEpsilon(self, epsilon):
        self.epsilon = epsilon

    def setLearningRate(self, alpha):
        self.alpha = alpha

    def setDiscount(self, discount):
        self.discount = discount

    def doAction(self, state, action):
        """Remember the action just taken (used by game loops that report back later)."""
        self.lastState = state
        self.lastAction = action

    # Hooks of the classic Pac-Man game loop. Agent files that define Pac-Man agents call
    # them; here they only need to exist and behave sensibly for states with a score.
    def observationFunction(self, state):
        if self.lastState is not None and hasattr(state, "getScore"):
            reward = state.getScore() - self.lastState.getScore()
            self.observeTransition(self.lastState, self.lastAction, state, reward)
        return state

    def registerInitialState(self, state):
        self.startEpisode()

    def final(self, state):
        if self.lastState is not None and hasattr(state, "getScore"):
            reward = state.getScore() - self.lastState.getScore()
            self.observeTransition(self.lastState, self.lastAction, state, reward)
        self.stopEpisode()


def _legal_actions_of_state(state):
    return state.getLegalActions()
