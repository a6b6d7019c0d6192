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
cell every action exits; elsewhere ``exit`` stays put (and earns the living reward); a
crawler joint at its limit holds still for one action.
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
    Transitions are drawn with the environment's ``np_random`` from the MDP's own
    probabilities, so the seed passed to ``reset`` fixes the episode."""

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

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.state = self.mdp.getStartState()
        return self.observation_of(self.state), self._info()

    def step(self, action):
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        if self.mdp.isTerminal(self.state):
            raise RuntimeError("the episode has ended: call reset() first")
        state = self.state
        legal = self.mdp.getPossibleActions(state)
        name = self.ACTIONS[int(action)]
        if name not in legal:
            name = _gridworld.EXIT if legal == (_gridworld.EXIT,) else None
        if name is None:  # 'exit' in an open cell: stay
            next_state = state
            reward = self.mdp.livingReward
        else:
            next_state = self._sample(state, name)
            reward = self.mdp.getReward(state, name, next_state)
        self.state = next_state
        terminated = self.mdp.isTerminal(next_state)
        return self.observation_of(next_state), float(reward), terminated, False, self._info()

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

    def _sample(self, state, action):
        outcomes = self.mdp.getTransitionStatesAndProbs(state, action)
        return _gridworld.pick_outcome(outcomes, self.np_random.random())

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
    """The pymunk crawler as an Env: reward is the body's displacement during the action
    (negated with ``invert_reward``). The physics has no randomness; it never terminates
    (``rlgrade/Crawler-v0`` truncates after 1,000 actions)."""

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
