"""``python -m environments.gridworld``: watch an agent plan or learn, in the terminal.

The classic flags (``-a -i -k -g -d -n -r -e -l -q -t``) plus ``--agent-dir`` (whose
agent files to load), ``--seed``, ``--json PATH`` (values, Q-values and policy in the
contract's shape) and ``--save PNG`` (values, policy arrows, Q-value triangles).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import random
import sys

from environments import arguments, text
from environments import gridworld as gw

VALUE_AGENTS = {
    "value": "ValueIterationAgent",
    "asynchvalue": "AsynchronousValueIterationAgent",
    "priosweepvalue": "PrioritizedSweepingValueIterationAgent",
}
# An episode stops after this many steps, so that no policy can run forever.
STEP_LIMIT = 10_000
# The picture formats --save writes (matplotlib picks the format by the extension).
PICTURE_EXTENSIONS = arguments.PICTURE_EXTENSIONS


class AgentProblem(Exception):
    """Agent code that does not do what the runner needs; the message names the file."""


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
        "-i",
        "--iterations",
        type=arguments.whole(0),
        default=10,
        help="value iteration rounds, 0 or more (default 10)",
    )
    parser.add_argument(
        "-k",
        "--episodes",
        type=arguments.whole(0),
        default=1,
        help="episodes to run (default 1); 0 only with a value agent: its values, no episodes",
    )
    parser.add_argument(
        "-g",
        "--grid",
        default="BookGrid",
        help="a layout (" + ", ".join(gw.LAYOUTS) + ") or a grid file",
    )
    parser.add_argument(
        "-d", "--discount", type=arguments.fraction, default=0.9, help="from 0 to 1 (default 0.9)"
    )
    parser.add_argument(
        "-n",
        "--noise",
        type=arguments.fraction,
        default=0.2,
        help="chance of slipping sideways, from 0 to 1 (default 0.2)",
    )
    parser.add_argument(
        "-r",
        "--livingReward",
        "--living-reward",
        dest="living_reward",
        type=arguments.number,
        default=0.0,
        help="reward of every non-exit step (default 0)",
    )
    parser.add_argument(
        "-e",
        "--epsilon",
        type=arguments.fraction,
        default=0.3,
        help="exploration rate of the Q-learning agent, from 0 to 1 (default 0.3)",
    )
    parser.add_argument(
        "-l",
        "--learningRate",
        "--learning-rate",
        dest="learning_rate",
        type=arguments.fraction,
        default=0.5,
        help="learning rate of the Q-learning agent, from 0 to 1 (default 0.5)",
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
    parser.add_argument(
        "--save",
        metavar="PNG",
        help="draw values, policy and Q-values (" + ", ".join(PICTURE_EXTENSIONS) + ")",
    )
    parser.add_argument(
        "--html", metavar="PATH", help="write a page that replays the iterations or the learning"
    )
    return parser


OUTPUT_FLAGS = (("--json", "json"), ("--html", "html"), ("--save", "save"))


def check_args(parser, args) -> None:
    """Usage errors (exit 2) that argparse cannot see alone, before anything runs."""
    if args.episodes == 0 and args.agent not in VALUE_AGENTS:
        parser.error(
            f"argument -k/--episodes: the {args.agent} agent needs 1 episode or more "
            "(0 is for the value agents: their values, no episodes)"
        )
    if args.agent != "random":
        from environments import loading

        folder = loading.resolve_agent_dir(args.agent_dir)
        if not os.path.isdir(folder):
            parser.error(f"argument --agent-dir: no folder {folder}")
    outputs = [
        (flag, getattr(args, name), PICTURE_EXTENSIONS if name == "save" else None)
        for flag, name in OUTPUT_FLAGS
    ]
    if args.agent == "random":
        for flag, path, _extensions in outputs:
            if path is not None:
                parser.error(f"argument {flag}: the random agent has no values to write or draw")
    arguments.check_outputs(lambda message: parser.error(f"argument {message}"), outputs)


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
        cls = agent_class(agent_dir, "qlearningAgents", "QLearningAgent")
        return cls(
            actionFn=environment.getPossibleActions,
            gamma=args.discount,
            alpha=args.learning_rate,
            epsilon=args.epsilon,
        )
    cls = agent_class(agent_dir, "valueIterationAgents", VALUE_AGENTS[args.agent])
    return cls(mdp, args.discount, args.iterations)


def agent_class(agent_dir: str, module_name: str, class_name: str):
    """The class ``class_name`` of the agent file ``module_name``.py."""
    from environments import loading

    module = loading.load_agent_module(agent_dir, module_name)
    cls = getattr(module, class_name, None)
    if not isinstance(cls, type):
        raise AgentProblem(f"{module.__file__} defines no class {class_name}")
    return cls


def _method_place(agent, name: str) -> str:
    """ " (file, line N)" where the agent's method ``name`` is defined, or ""."""
    try:
        method = getattr(type(agent), name)
        return f" ({inspect.getsourcefile(method)}, line {inspect.getsourcelines(method)[1]})"
    except (AttributeError, OSError, TypeError):
        return ""


def run_episode(agent, environment, discount, number, say, on_step=None):
    """One episode; returns its discounted return. Learning agents learn as they go;
    ``on_step(number, step, state, action, nextState, reward)`` sees every step."""
    learning = hasattr(agent, "observeTransition")
    if hasattr(agent, "startEpisode"):
        agent.startEpisode()
    environment.reset()
    total, weight = 0.0, 1.0
    say(f"Episode {number}, starting in {environment.getCurrentState()}")
    steps = 0
    while True:
        state = environment.getCurrentState()
        actions = environment.getPossibleActions(state)
        if not actions:
            break
        if steps == STEP_LIMIT:
            print(f"Episode {number} stopped at the step limit of {STEP_LIMIT} steps")
            break
        steps += 1
        action = agent.getAction(state)
        if action not in actions:
            raise AgentProblem(
                f"{type(agent).__name__}.getAction{_method_place(agent, 'getAction')} "
                f"returned {action!r} in the state {state!r}; the legal actions there are "
                + ", ".join(map(str, actions))
            )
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

    agent_dir = loading.resolve_agent_dir(args.agent_dir)
    cls = agent_class(agent_dir, "valueIterationAgents", VALUE_AGENTS[args.agent])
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
    parser = build_parser()
    args = parser.parse_args(argv)
    check_args(parser, args)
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
        elif isinstance(error, (AgentFileMissing, AgentProblem, arguments.OutputFailed)):
            print(f"gridworld: {error}", file=sys.stderr)
        else:
            import traceback

            from environments.python2 import hint_for

            if isinstance(error, SyntaxError):
                text, where = error.msg, f"{error.filename}, line {error.lineno}"
            else:
                # The innermost line of the agent's files, not of a library it called.
                from environments.loading import resolve_agent_dir

                folder = resolve_agent_dir(args.agent_dir) + os.sep
                frames = traceback.extract_tb(error.__traceback__)
                ours = [f for f in frames if os.path.abspath(f.filename).startswith(folder)]
                frame = (ours or frames)[-1]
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
        return 0  # the random agent (check_args refuses its output flags)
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
    outputs: list = []  # (path, write(path), what to print once it is saved, or None)
    if args.json:

        def write_json(path):
            with open(path, "w", encoding="utf-8") as handle:
                json.dump(contract_json(mdp, values, qvalues, policy), handle, indent=1)
                handle.write("\n")

        outputs.append((args.json, write_json, None))
    if args.html:
        from environments import html

        if args.agent != "q":
            frames = value_frames(args, mdp)
        title = f"{args.agent} agent on {mdp.source}"
        outputs.append(
            (
                args.html,
                lambda path: html.gridworld_page(mdp, frames, title, path),
                f"saved {args.html} ({len(frames)} frames)",
            )
        )
    if args.save:
        from environments import render

        title = f"{args.agent} agent on {mdp.source}"
        outputs.append(
            (
                args.save,
                lambda path: render.draw_gridworld(
                    mdp, values, qvalues, policy, title=title, path=path
                ),
                f"saved {args.save}",
            )
        )
    arguments.write_outputs(outputs)
    for _, _, saved in outputs:
        if saved:
            print(saved)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
