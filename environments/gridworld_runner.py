"""``python -m environments.gridworld``: watch an agent plan or learn, in the terminal.

The classic flags (``-a -i -k -g -d -n -r -e -l -q -t``) plus ``--agent-dir`` (whose
agent files to load), ``--seed``, ``--json PATH`` (values, Q-values and policy in the
contract's shape) and ``--save PNG`` (values, policy arrows, Q-value triangles).
"""

from __future__ import annotations

import argparse
import json
import random
import sys

from environments import gridworld as gw
from environments import text

VALUE_AGENTS = {
    "value": "ValueIterationAgent",
    "asynchvalue": "AsynchronousValueIterationAgent",
    "priosweepvalue": "PrioritizedSweepingValueIterationAgent",
}


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m environments.gridworld",
        description="Run an agent on a gridworld, headless: text in the terminal, "
        "optionally a PNG and a JSON file.",
    )
    parser.add_argument(
        "-a",
        "--agent",
        default="random",
        choices=["random", "q", *VALUE_AGENTS],
        help="the agent (default: random)",
    )
    parser.add_argument(
        "-i", "--iterations", type=int, default=10, help="value iteration rounds (default 10)"
    )
    parser.add_argument("-k", "--episodes", type=int, default=1, help="episodes to run (default 1)")
    parser.add_argument(
        "-g",
        "--grid",
        default="BookGrid",
        help="a layout (" + ", ".join(gw.LAYOUTS) + ") or a grid file",
    )
    parser.add_argument("-d", "--discount", type=float, default=0.9)
    parser.add_argument("-n", "--noise", type=float, default=0.2)
    parser.add_argument(
        "-r", "--livingReward", "--living-reward", dest="living_reward", type=float, default=0.0
    )
    parser.add_argument(
        "-e", "--epsilon", type=float, default=0.3, help="exploration rate of the Q-learning agent"
    )
    parser.add_argument(
        "-l", "--learningRate", "--learning-rate", dest="learning_rate", type=float, default=0.5
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no step-by-step output")
    parser.add_argument(
        "-t", "--text", action="store_true", help="text display (always on: there is no window)"
    )
    parser.add_argument(
        "--agent-dir",
        default="student",
        help="folder of the agent files: student (default), reference, or a path",
    )
    parser.add_argument("--seed", type=int, default=None, help="seed for the episodes")
    parser.add_argument("--json", metavar="PATH", help="write values, Q-values and policy")
    parser.add_argument("--save", metavar="PNG", help="draw values, policy and Q-values")
    parser.add_argument(
        "--html", metavar="PATH", help="write a page that replays the iterations or the learning"
    )
    return parser


class RandomAgent:
    def __init__(self, actionFn, rng):
        self.actionFn = actionFn
        self.rng = rng

    def getAction(self, state):
        actions = self.actionFn(state)
        return self.rng.choice(list(actions)) if actions else None


def make_agent(args, mdp, environment, rng):
    from environments import loading

    agent_dir = loading.resolve_agent_dir(args.agent_dir)
    if args.agent == "random":
        return RandomAgent(mdp.getPossibleActions, rng)
    if args.agent == "q":
        module = loading.load_agent_module(agent_dir, "qlearningAgents")
        return module.QLearningAgent(
            actionFn=environment.getPossibleActions,
            gamma=args.discount,
            alpha=args.learning_rate,
            epsilon=args.epsilon,
        )
    module = loading.load_agent_module(agent_dir, "valueIterationAgents")
    cls = getattr(module, VALUE_AGENTS[args.agent])
    return cls(mdp, args.discount, args.iterations)


def run_episode(agent, environment, discount, number, say, on_step=None):
    """One episode; returns its discounted return. Learning agents learn as they go;
    ``on_step(number, step, state, action, nextState, reward)`` sees every step."""
    learning = hasattr(agent, "observeTransition")
    if hasattr(agent, "startEpisode"):
        agent.startEpisode()
    environment.reset()
    total, weight = 0.0, 1.0
    say(f"Episode {number}, starting in {environment.getCurrentState()}")
    while True:
        state = environment.getCurrentState()
        actions = environment.getPossibleActions(state)
        if not actions:
            break
        action = agent.getAction(state)
        if action not in actions:
            raise ValueError(f"the agent chose {action!r} in {state!r}; legal: {actions}")
        nextState, reward = environment.doAction(action)
        say(f"  {state!s:>9} --{action}--> {nextState!s:<16} reward {reward:g}")
        if learning:
            agent.observeTransition(state, action, nextState, reward)
        if on_step is not None:
            on_step(number, state, action, nextState, reward)
        total += weight * reward
        weight *= discount
    if hasattr(agent, "stopEpisode"):
        agent.stopEpisode()
    return total


def collect(agent, mdp):
    """Values, Q-values and policy of an agent that has them, keyed by state."""
    values, qvalues, policy = {}, {}, {}
    for state in mdp.getStates():
        values[state] = agent.getValue(state)
        for action in mdp.getPossibleActions(state):
            qvalues[(state, action)] = agent.getQValue(state, action)
        policy[state] = agent.getPolicy(state)
    return values, qvalues, policy


def contract_json(mdp, values, qvalues, policy) -> dict:
    def shown(state):
        return list(state) if isinstance(state, tuple) else state

    return {
        "values": [{"state": shown(s), "value": float(v)} for s, v in values.items()],
        "qvalues": [
            {"state": shown(s), "action": a, "value": float(q)} for (s, a), q in qvalues.items()
        ],
        "policy": [{"state": shown(s), "action": a} for s, a in policy.items()],
    }


def value_frames(args, mdp, limit: int = 101) -> list:
    """One frame per iteration count (at most ``limit``, spread evenly)."""
    from environments import loading
    from environments.html import grid_frame

    module = loading.load_agent_module(
        loading.resolve_agent_dir(args.agent_dir), "valueIterationAgents"
    )
    cls = getattr(module, VALUE_AGENTS[args.agent])
    counts = list(range(args.iterations + 1))
    if len(counts) > limit:
        counts = sorted({round(i * args.iterations / (limit - 1)) for i in range(limit)})
    frames = []
    for count in counts:
        values, qvalues, policy = collect(cls(mdp, args.discount, count), mdp)
        frames.append(
            grid_frame(
                values, qvalues, policy, f"after {count} iteration{'s' if count != 1 else ''}"
            )
        )
    return frames


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from environments import bootstrap

    if not bootstrap.set_up("gridworld"):
        return 2
    try:
        mdp = gw.Gridworld(args.grid, noise=args.noise, living_reward=args.living_reward)
    except gw.GridError as error:
        print(f"gridworld: {error}", file=sys.stderr)
        return 2
    rng = random.Random(args.seed)
    if args.seed is not None:
        random.seed(args.seed)  # agents draw from the random module, as in the classic code
    environment = gw.GridworldEnvironment(mdp, rng=rng)
    try:
        return _run(args, mdp, environment, rng)
    except Exception as error:  # agent code: report it in one paragraph, not a traceback
        from environments.classic import util
        from environments.loading import AgentFileMissing

        missing = bootstrap.missing_dependency(error)
        if missing:
            message = bootstrap.not_installed(missing, error)
            print(f"gridworld: {message}", file=sys.stderr)
            return 2
        if isinstance(error, util.NotDefinedError):
            print(f"gridworld: {error}; write it first", file=sys.stderr)
        elif isinstance(error, AgentFileMissing):
            print(f"gridworld: {error}", file=sys.stderr)
        else:
            import traceback

            from environments.python2 import hint_for

            if isinstance(error, SyntaxError):
                text, where = error.msg, f"{error.filename}, line {error.lineno}"
            else:
                frame = traceback.extract_tb(error.__traceback__)[-1]
                text, where = str(error), f"{frame.filename}, line {frame.lineno}"
            print(
                f"gridworld: the agent raised {type(error).__name__}: {text} ({where})",
                file=sys.stderr,
            )
            if hint_for(error):
                print(f"gridworld: {hint_for(error)}", file=sys.stderr)
        return 1


def _run(args, mdp, environment, rng) -> int:
    agent = make_agent(args, mdp, environment, rng)
    say = (lambda message: None) if args.quiet else print
    has_values = hasattr(agent, "getValue")
    if has_values and args.agent != "q":
        values, qvalues, policy = collect(agent, mdp)
        print(
            text.values_grid(
                mdp,
                values,
                policy,
                f"Values after {args.iterations} iteration{'s' if args.iterations != 1 else ''}",
            )
        )
        print(text.qvalues_table(mdp, qvalues, "Q-values"))
    frames: list = []
    on_step = None
    if args.html and args.agent == "q":
        from environments.html import grid_frame

        def on_step(number, state, action, next_state, reward):
            if len(frames) < 3000:
                values, qvalues, policy = collect(agent, mdp)
                caption = f"episode {number}: {state} --{action}--> {next_state}, reward {reward:g}"
                where = next_state if isinstance(next_state, tuple) else None
                frames.append(grid_frame(values, qvalues, policy, caption, where))

    returns = []
    for number in range(1, args.episodes + 1):
        returns.append(run_episode(agent, environment, args.discount, number, say, on_step))
        say(f"  return: {returns[-1]:.4f}")
    if returns:
        print(f"Average return over {len(returns)} episodes: {sum(returns) / len(returns):.4f}")
    if not has_values:
        if args.json or args.save:
            print("gridworld: the random agent has no values to write or draw", file=sys.stderr)
        return 0
    values, qvalues, policy = collect(agent, mdp)
    if args.agent == "q":
        print(
            text.values_grid(
                mdp,
                values,
                policy,
                f"Values after {args.episodes} episode{'s' if args.episodes != 1 else ''}",
            )
        )
        print(text.qvalues_table(mdp, qvalues, "Q-values"))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(contract_json(mdp, values, qvalues, policy), handle, indent=1)
            handle.write("\n")
    if args.html:
        from environments import html

        if args.agent != "q":
            frames = value_frames(args, mdp)
        html.gridworld_page(mdp, frames, f"{args.agent} agent on {mdp.source}", args.html)
        print(f"saved {args.html} ({len(frames)} frames)")
    if args.save:
        from environments import render

        title = f"{args.agent} agent on {mdp.source}"
        render.draw_gridworld(mdp, values, qvalues, policy, title=title, path=args.save)
        print(f"saved {args.save}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
