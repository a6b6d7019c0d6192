"""Gymnasium adapters: the gridworlds and the crawler as ``gymnasium.Env`` classes.

Optional: ``pip install -e ".[gym]"`` brings gymnasium. Importing this module registers
``rlgrade/Gridworld-v0`` and ``rlgrade/Crawler-v0`` (1,000 actions an episode), so

    import environments.gym, gymnasium
    env = gymnasium.make("rlgrade/Gridworld-v0", grid="DiscountGrid", noise=0.2)

works like any other environment, and any library that speaks gymnasium can train on
the same MDPs the grader uses.

Observations are integers: a gridworld state is its index in ``mdp.getStates()`` (0 is
``TERMINAL_STATE``, where an episode ends); a crawler state is ``[arm, hand]``.
``env.unwrapped.state_of(obs)`` gives the classic state back. The action space is fixed
(``ACTIONS``); ``info["action_mask"]`` marks the actions the classic environment allows.
An action it does not allow is still taken, in a documented way: in a gridworld's exit
cell every action exits, and in an open cell ``exit`` moves north (as action 0 does), so
every gridworld action is one the classic MDP allows and the Env poses the very same
decision problem; a crawler joint at its limit holds still for one action.

``GridworldEnv.P`` is the gridworld's model as data, in the layout of Gymnasium's
toy_text environments (FrozenLake, Taxi, CliffWalking): ``P[s][a]`` is a list of
``(probability, next_observation, reward, terminated)``, so planning code written for
those (value or policy iteration over ``env.unwrapped.P``) runs on our grids unchanged.
Each class's docstring states its contract: action space, observation space, starting
state, rewards, episode end, arguments.
"""

from __future__ import annotations

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # pragma: no cover - depends on the extra
    raise ImportError(
        "environments.gym needs gymnasium, an optional extra: "
        "pip install -e '.[gym]' (or pip install gymnasium)"
    ) from error

import numpy as np

from environments import crawler as _crawler
from environments import gridworld as _gridworld


class GridworldEnv(gymnasium.Env):
    """A gridworld MDP (a layout name, a grid file's path or rows of text) as an Env.

    **Action space** ``Discrete(5)``, the names in ``ACTIONS``: 0 north, 1 west, 2 south,
    3 east, 4 exit. The legal actions of the classic MDP are marked by
    ``info["action_mask"]`` (an int8 array of 5). The others are defined too: in a
    numbered (exit) cell every action exits; in an open cell ``exit`` moves north, as 0
    does. So every action is a legal action of the MDP under another name, and the best
    values over the five are those of the classic MDP.

    **Observation space** ``Discrete(n)``, n the number of states: the index of the
    state in ``mdp.getStates()``. Observation 0 is ``TERMINAL_STATE``; the open and
    numbered cells follow by x, then y. ``state_of(obs)`` and ``observation_of(state)``
    convert, and ``info["state"]`` carries the classic state.

    **Starting state** The layout's ``S``, always (``reset`` draws nothing).

    **Transitions** A move goes where it aims with probability ``1 - noise`` and to each
    side with ``noise / 2`` (into a wall or off the grid: it stays), drawn with the
    environment's ``np_random``, so the seed passed to ``reset`` fixes the episode.
    ``P[s][a]`` lists the outcomes of every (observation, action) as
    ``(probability, next_observation, reward, terminated)``; the terminal observation 0
    is absorbing there (``[(1.0, 0, 0.0, True)]``), as in toy_text, though ``step``
    refuses to act from it.

    **Rewards** Exiting a numbered cell earns its number; every other action earns the
    living reward (``living_reward``, 0 by default), a move into a wall included.

    **Episode end** Terminated when an exit is taken (the observation becomes 0). Never
    truncated by the Env itself; ``rlgrade/Gridworld-v0`` truncates after 200 actions.

    **Arguments** ``grid``: a layout name (``BookGrid``, ``BridgeGrid``, ``CliffGrid``,
    ``CliffGrid2``, ``DiscountGrid``, ``MazeGrid``), the path of a grid file, or rows of
    text (``_`` open, ``#`` wall, ``S`` start, a number an exit). ``noise``: the
    probability of slipping sideways (0.2). ``living_reward`` (0.0). ``render_mode``:
    ``"ansi"`` (the grid as text, the agent's cell in brackets) or ``"rgb_array"``.

    Value iteration over all five actions of ``P`` gives the classic MDP's values (the
    tests check it on random grids); masking with ``info["action_mask"]`` is not needed
    for planning, only to list the classic actions.
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    ACTIONS = _gridworld.MOVES + (_gridworld.EXIT,)

    def __init__(
        self,
        grid="BookGrid",
        noise: float = 0.2,
        living_reward: float = 0.0,
        render_mode: str | None = None,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: choose one of {self.metadata['render_modes']}"
            )
        self.mdp = _gridworld.Gridworld(grid, noise=noise, living_reward=living_reward)
        self.states = self.mdp.getStates()
        self._index = {state: i for i, state in enumerate(self.states)}
        self.observation_space = spaces.Discrete(len(self.states))
        self.action_space = spaces.Discrete(len(self.ACTIONS))
        self.render_mode = render_mode
        self.state = self.mdp.getStartState()
        self.P = self._model()

    def state_of(self, observation: int):
        """The classic state (``(x, y)`` or ``'TERMINAL_STATE'``) of an observation."""
        return self.states[int(observation)]

    def observation_of(self, state) -> int:
        return self._index[state]

    def action_mask(self, state) -> np.ndarray:
        legal = self.mdp.getPossibleActions(state)
        return np.array([action in legal for action in self.ACTIONS], dtype=np.int8)

    def _info(self) -> dict:
        return {"state": self.state, "action_mask": self.action_mask(self.state)}

    def _taken(self, state, name):
        """The legal action that ``name`` stands for in ``state``: itself when legal,
        ``exit`` in an exit cell, ``north`` for ``exit`` in an open cell. ``step`` and
        ``P`` both ask here, so they agree."""
        legal = self.mdp.getPossibleActions(state)
        if name in legal:
            return name
        return _gridworld.EXIT if legal == (_gridworld.EXIT,) else _gridworld.MOVES[0]

    def _model(self) -> dict:
        """``P[s][a] = [(probability, next_observation, reward, terminated), ...]``."""
        model: dict = {}
        for observation, state in enumerate(self.states):
            model[observation] = rows = {}
            for action, name in enumerate(self.ACTIONS):
                if self.mdp.isTerminal(state):
                    rows[action] = [(1.0, observation, 0.0, True)]
                    continue
                taken = self._taken(state, name)
                rows[action] = [
                    (
                        probability,
                        self.observation_of(following),
                        float(self.mdp.getReward(state, taken, following)),
                        self.mdp.isTerminal(following),
                    )
                    for following, probability in self.mdp.getTransitionStatesAndProbs(state, taken)
                ]
        return model

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.state = self.mdp.getStartState()
        return self.observation_of(self.state), self._info()

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        if self.mdp.isTerminal(self.state):
            raise RuntimeError("the episode has ended: call reset() first")
        # One uniform draw picks an outcome of P, in P's order (the MDP's): P is the
        # model step follows, not a copy of it.
        outcomes = self.P[self.observation_of(self.state)][int(action)]
        pick = _gridworld.pick_outcome(
            [(index, probability) for index, (probability, *_) in enumerate(outcomes)],
            self.np_random.random(),
        )
        _probability, observation, reward, terminated = outcomes[pick]
        self.state = self.state_of(observation)
        return observation, reward, terminated, False, self._info()

    def _ansi(self) -> str:
        """The grid, rows top to bottom, with the agent's cell in brackets."""
        lines = []
        for row, tokens in enumerate(self.mdp.grid_text()):
            y = self.mdp.height - 1 - row
            cells = [
                f"[{token:^5}]" if (x, y) == self.state else f" {token:^5} "
                for x, token in enumerate(tokens.split(" "))
            ]
            lines.append("".join(cells).rstrip())
        if self.mdp.isTerminal(self.state):
            lines.append("(the episode has ended)")
        return "\n".join(lines) + "\n"

    def render(self):
        if self.render_mode == "ansi":
            return self._ansi()
        if self.render_mode == "rgb_array":
            from environments import render

            marked = () if self.mdp.isTerminal(self.state) else (self.state,)
            figure = render.draw_gridworld(self.mdp, values={}, marked=marked)
            return render.figure_rgb_array(figure)
        return None


class CrawlerEnv(gymnasium.Env):
    """The pymunk crawler robot as an Env.

    **Action space** ``Discrete(4)``, the names in ``ACTIONS``: 0 arm-up, 1 arm-down,
    2 hand-up, 3 hand-down. ``info["action_mask"]`` marks the legal ones; an action that
    would push a joint past its last bucket holds both joints at their angles for one
    action (the physics still runs, and the reward is what the body moved meanwhile).

    **Observation space** ``MultiDiscrete([arm_buckets, hand_buckets])`` (7 x 9): the
    bucket of the arm's angle and of the hand's, as an int64 array. ``state_of(obs)``
    gives the classic ``(arm, hand)`` tuple; ``info`` carries ``state`` and ``x``, the
    body's position.

    **Starting state** Both joints at their middle bucket, the body settled on the
    ground; ``reset`` rebuilds the physics, so every episode starts identically.

    **Transitions** One action commands the next bucket's angle and runs a fixed number
    of physics substeps. There is no randomness: the seed changes nothing, and the same
    actions give the same rewards (with the same pymunk).

    **Rewards** The body's forward displacement during the action, in world units (the
    body is 80 long); negated with ``invert_reward``, which rewards crawling backwards.

    **Episode end** Never terminated; never truncated by the Env itself.
    ``rlgrade/Crawler-v0`` truncates after 1,000 actions.

    **Arguments** ``invert_reward`` (False), ``render_mode``: ``"rgb_array"`` (a frame
    drawn with matplotlib's Agg canvas).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    ACTIONS = _crawler.ACTIONS

    def __init__(self, invert_reward: bool = False, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: choose one of {self.metadata['render_modes']}"
            )
        self.environment = _crawler.CrawlingRobotEnvironment(invert_reward=invert_reward)
        space = self.environment.states
        self.observation_space = spaces.MultiDiscrete([space.arm_buckets, space.hand_buckets])
        self.action_space = spaces.Discrete(len(self.ACTIONS))
        self.render_mode = render_mode
        self._drawing = None

    @staticmethod
    def state_of(observation):
        return (int(observation[0]), int(observation[1]))

    def _observation(self):
        return np.array(self.environment.getCurrentState(), dtype=np.int64)

    def _info(self) -> dict:
        state = self.environment.getCurrentState()
        legal = self.environment.getPossibleActions(state)
        mask = np.array([action in legal for action in self.ACTIONS], dtype=np.int8)
        return {"state": state, "action_mask": mask, "x": self.environment.crawlingRobot.x}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.environment.reset()
        self._drawing = None
        return self._observation(), self._info()

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        environment = self.environment
        state = environment.getCurrentState()
        name = self.ACTIONS[int(action)]
        if name in environment.getPossibleActions(state):
            _next, reward = environment.doAction(name)
        else:  # a joint at its limit: hold the current angles for one action
            reward = environment.crawlingRobot.command(state)
            if environment.invert_reward:
                reward = -reward
        return self._observation(), float(reward), False, False, self._info()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from environments import render

        if self._drawing is None:
            self._drawing = render.CrawlerDrawing()
        self._drawing.update(self.environment.crawlingRobot)
        return self._drawing.rgb_array()

    def close(self):
        self._drawing = None


def _register() -> None:
    for name, entry, steps in (
        ("rlgrade/Gridworld-v0", "environments.gym:GridworldEnv", 200),
        ("rlgrade/Crawler-v0", "environments.gym:CrawlerEnv", 1000),
    ):
        if name not in gymnasium.registry:
            gymnasium.register(id=name, entry_point=entry, max_episode_steps=steps)


_register()


# -- Pac-Man -------------------------------------------------------------------------------


class PacmanEnv(gymnasium.Env):
    """Pac-Man (``environments.pacman``) as an Env: one step is Pac-Man's move and then
    every ghost's, the reward the score change over them (what a classic learning agent
    observes between its turns), terminated on a win or a loss.

    ``layout`` is a board's name or a file; ``ghost`` ``"RandomGhost"`` or
    ``"DirectionalGhost"``; ``num_ghosts`` caps the board's ghosts. Actions are
    ``ACTIONS`` (the classic order West, Stop, East, North, South); an action that is not
    legal (``info["action_mask"]`` marks the legal ones) is taken as Stop, which always
    is. The observation is a uint8 array ``[channel, row, column]`` with rows from the
    top of the board: channels ``CHANNELS`` (walls, food, capsules, Pac-Man, ghosts,
    scared ghosts; a ghost between two grid points marks the nearer one).
    ``info["state"]`` (and ``env.unwrapped.state``) is the classic ``GameState``.

    The ghosts draw from their own ``random.Random``, seeded by ``reset(seed=...)`` and
    continued across episodes otherwise: with the same seed and the same actions the
    episode is the game the classic API plays with ghosts drawing from a generator
    seeded alike (``tests/test_gym.py`` checks state for state).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 6}
    ACTIONS = ("West", "Stop", "East", "North", "South")
    CHANNELS = ("walls", "food", "capsules", "pacman", "ghosts", "scared_ghosts")

    def __init__(
        self,
        layout="smallGrid",
        ghost: str = "RandomGhost",
        num_ghosts: int = 4,
        render_mode: str | None = None,
    ):
        import random as _random

        from environments.pacman import engine, ghosts
        from environments.pacman import layout as _layout

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: choose one of {self.metadata['render_modes']}"
            )
        if ghost not in ghosts.GHOST_TYPES:
            raise ValueError(f"ghost {ghost!r}: choose one of {sorted(ghosts.GHOST_TYPES)}")
        self._engine = engine
        self.board = layout if isinstance(layout, _layout.Layout) else _layout.load_layout(layout)
        self.rng = _random.Random()
        self.ghosts = [ghosts.GHOST_TYPES[ghost](i + 1) for i in range(num_ghosts)]
        for agent in self.ghosts:
            agent.rng = self.rng
        self.state = engine.initial_state(self.board, num_ghosts)
        self.ghosts = self.ghosts[: self.state.getNumAgents() - 1]
        self.num_ghosts = num_ghosts
        tables = self.board.tables
        shape = (len(self.CHANNELS), tables.height, tables.width)
        self.observation_space: spaces.Box = spaces.Box(0, 1, shape=shape, dtype=np.uint8)
        self.action_space = spaces.Discrete(len(self.ACTIONS))
        self.render_mode = render_mode
        self._walls = np.zeros(shape[1:], dtype=np.uint8)
        for x in range(tables.width):
            for y in range(tables.height):
                self._walls[tables.height - 1 - y, x] = tables.walls[x][y]
        self._seeded = False
        self._drawing = None

    def observation_of(self, state) -> np.ndarray:
        tables = self.board.tables
        height = tables.height
        grid = np.zeros(self.observation_space.shape, dtype=np.uint8)
        grid[0] = self._walls
        for x, y in tables.food_positions(self._engine.food_mask(state)):
            grid[1, height - 1 - y, x] = 1
        for x, y in state.getCapsules():
            grid[2, height - 1 - y, x] = 1
        for index, (x, y, _, timer) in enumerate(self._engine.agents_of(state)):
            channel = 3 if index == 0 else (5 if timer > 0 else 4)
            grid[channel, height - 1 - int(y + 0.5), int(x + 0.5)] = 1
        return grid

    def action_mask(self, state) -> np.ndarray:
        legal = state.getLegalActions(0)
        return np.array([action in legal for action in self.ACTIONS], dtype=np.int8)

    def _info(self) -> dict:
        state = self.state
        return {
            "state": state,
            "action_mask": self.action_mask(state),
            "score": int(state.getScore()),
            "win": state.isWin(),
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.rng.seed(seed)
        elif not self._seeded:
            self.rng.seed(int(self.np_random.integers(2**63)))
        self._seeded = True
        self.state = self._engine.initial_state(self.board, self.num_ghosts)
        self._drawing = None
        return self.observation_of(self.state), self._info()

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        state = self.state
        if state.isWin() or state.isLose():
            raise RuntimeError("the episode has ended: call reset() first")
        name = self.ACTIONS[int(action)]
        if name not in state.getLegalActions(0):
            name = "Stop"
        before = state.getScore()
        state = state.generateSuccessor(0, name)
        for ghost in self.ghosts:
            if state.isWin() or state.isLose():
                break
            state = state.generateSuccessor(ghost.index, ghost.getAction(state))
        self.state = state
        terminated = state.isWin() or state.isLose()
        reward = state.getScore() - before
        return self.observation_of(state), float(reward), terminated, False, self._info()

    def render(self):
        if self.render_mode == "ansi":
            return str(self.state) + "\n"
        if self.render_mode == "rgb_array":
            from environments import render
            from environments.pacman import drawing

            if self._drawing is None:
                self._drawing = drawing.BoardDrawing(self.board)
            self._drawing.update(self.state)
            return render.figure_rgb_array(self._drawing.figure)
        return None

    def close(self):
        self._drawing = None


if "rlgrade/Pacman-v0" not in gymnasium.registry:
    gymnasium.register(
        id="rlgrade/Pacman-v0", entry_point="environments.gym:PacmanEnv", max_episode_steps=1000
    )
