"""``python -m environments.crawler``: teach the crawler to crawl, headless.

The agent (``QLearningAgent`` from ``--agent-dir``) learns for ``--steps`` actions;
then its greedy policy drives a freshly reset robot. ``--json`` writes the steps, the
greedy velocity and the learning curve; ``--plot`` draws the curve; ``--gif`` films the
greedy robot.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import time

from environments import arguments
from environments.arguments import FILM_EXTENSIONS, PICTURE_EXTENSIONS, check_outputs


def agent_place(error: BaseException) -> str:
    """Where agent code failed: "file, line N" of the deepest frame outside this
    package (the agent's file, not the framework it called), else the deepest frame."""
    import traceback

    if isinstance(error, SyntaxError) and error.filename:
        return f"{error.filename}, line {error.lineno}"
    frames = traceback.extract_tb(error.__traceback__)
    if not frames:
        return ""
    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    outside = [f for f in frames if not os.path.abspath(f.filename).startswith(package)]
    frame = (outside or frames)[-1]
    return f"{frame.filename}, line {frame.lineno}"


def describe_agent_error(error: BaseException) -> list[str]:
    """The lines that report agent code failing: what it raised, where, and a hint when
    the error looks like Python 2."""
    from environments.python2 import hint_for

    text = error.msg if isinstance(error, SyntaxError) else str(error)
    place = agent_place(error)
    lines = [f"the agent raised {type(error).__name__}: {text}" + (f" ({place})" if place else "")]
    hint = hint_for(error)
    if hint:
        lines.append(hint)
    return lines


class IllegalAction(Exception):
    """The agent chose an action the crawler cannot take."""


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m environments.crawler",
        description="Train a Q-learning agent on the simulated crawler robot (pymunk).",
    )
    parser.add_argument(
        "--steps", type=arguments.whole(1), default=5000, help="training actions (5000)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the agent's randomness")
    parser.add_argument(
        "--epsilon", type=arguments.fraction, default=0.5, help="exploration rate, 0 to 1 (0.5)"
    )
    parser.add_argument(
        "--alpha", type=arguments.fraction, default=0.8, help="learning rate, 0 to 1 (0.8)"
    )
    parser.add_argument(
        "--discount", type=arguments.fraction, default=0.9, help="discount, 0 to 1 (0.9)"
    )
    parser.add_argument(
        "--invert-reward", action="store_true", help="reward moving backwards instead of forwards"
    )
    parser.add_argument(
        "--agent-dir",
        default="student",
        help="folder of qlearningAgents.py: student (default), reference, a path",
    )
    parser.add_argument(
        "--eval-actions",
        type=arguments.whole(1),
        default=100,
        help="greedy actions to measure the learned velocity (100)",
    )
    parser.add_argument(
        "--curve-every",
        type=arguments.whole(1),
        default=None,
        help="steps per point of the learning curve (default: steps / 50)",
    )
    parser.add_argument("--json", metavar="PATH", help="write steps, velocity and curve")
    parser.add_argument("--plot", metavar="PNG", help="draw the learning curve")
    parser.add_argument("--gif", metavar="PATH", help="film the greedy robot")
    parser.add_argument(
        "--html", metavar="PATH", help="write a page that replays the greedy robot and the curve"
    )
    parser.add_argument(
        "--gif-actions", type=arguments.whole(1), default=40, help="actions filmed (40)"
    )
    return parser


class Progress:
    """A one-line progress bar on a terminal; silent otherwise."""

    def __init__(self, total: int, stream=None):
        self.total = total
        self.stream = stream or sys.stderr
        self.active = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.last = -1

    def update(self, done: int) -> None:
        if not self.active:
            return
        percent = 100 * done // self.total
        if percent != self.last:
            self.last = percent
            bar = "#" * (percent // 4)
            self.stream.write(f"\rlearning [{bar:<25}] {percent:3d}%  {done}/{self.total}")
            self.stream.flush()

    def close(self) -> None:
        if self.active:
            self.stream.write("\n")


def legal(environment, state, action, method: str):
    """``action`` when the crawler can take it in ``state``, else :class:`IllegalAction`."""
    actions = environment.getPossibleActions(state)
    if action not in actions:
        raise IllegalAction(
            f"{method} returned {action!r} in state {state!r}, which is not a legal action "
            f"(legal: {', '.join(map(repr, actions))})"
        )
    return action


def train(agent, environment, steps: int, curve_every: int, progress=None):
    curve, window = [], 0.0
    for step in range(1, steps + 1):
        state = environment.getCurrentState()
        action = legal(environment, state, agent.getAction(state), "getAction")
        next_state, reward = environment.doAction(action)
        agent.observeTransition(state, action, next_state, reward)
        window += reward
        if step % curve_every == 0:
            curve.append({"step": step, "velocity": window / curve_every})
            window = 0.0
        if progress is not None and step % 50 == 0:
            progress.update(step)
    return curve


def greedy_run(agent, environment, actions: int, film=None) -> float:
    start = environment.crawlingRobot.x
    for index in range(actions):
        state = environment.getCurrentState()
        action = legal(environment, state, agent.getPolicy(state), "getPolicy")
        if film is not None:
            next_state = environment.states.next_state(state, action)
            environment.crawlingRobot.command(
                next_state,
                frames=3,
                on_frame=lambda robot, caption=f"action {index + 1}": film.frame(robot, caption),
            )
            environment.state = next_state
        else:
            environment.doAction(action)
    return (environment.crawlingRobot.x - start) / actions


def record_frames(agent, actions: int) -> list:
    """The greedy robot, three frames per action, for the replay page."""
    from environments.crawler import CrawlingRobotEnvironment

    environment = CrawlingRobotEnvironment()
    frames = []

    def snapshot(robot, action):
        frames.append(
            {
                "x": robot.x,
                "body": [list(p) for p in robot.body_corners()],
                "limbs": [list(p) for p in robot.limb_points()],
                "action": action,
            }
        )

    snapshot(environment.crawlingRobot, "start")
    for _ in range(actions):
        state = environment.getCurrentState()
        action = legal(environment, state, agent.getPolicy(state), "getPolicy")
        next_state = environment.states.next_state(state, action)
        environment.crawlingRobot.command(
            next_state, frames=3, on_frame=lambda robot, a=action: snapshot(robot, a)
        )
        environment.state = next_state
    return frames


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_outputs(
        parser.error,
        [
            ("--json", args.json, None),
            ("--plot", args.plot, PICTURE_EXTENSIONS),
            ("--html", args.html, None),
            ("--gif", args.gif, FILM_EXTENSIONS),
        ],
    )
    from environments import bootstrap

    if not bootstrap.set_up("crawler"):
        return 2
    written: list = []
    try:
        return _run(args, written)
    except Exception as error:  # agent code: one paragraph naming its file, no traceback
        for path in written:  # no partial outputs
            if os.path.isfile(path):
                os.remove(path)
        name = bootstrap.missing_dependency(error)
        if name is not None:
            print(f"crawler: {bootstrap.not_installed(name, error)}", file=sys.stderr)
            return 2
        if isinstance(error, IllegalAction):
            from environments import loading

            path = os.path.join(loading.resolve_agent_dir(args.agent_dir), "qlearningAgents.py")
            print(f"crawler: QLearningAgent of {path}: {error}", file=sys.stderr)
            return 1
        for line in describe_agent_error(error):
            print(f"crawler: {line}", file=sys.stderr)
        return 1


def _run(args, written: list) -> int:
    """Train and report; every output path is added to ``written`` before it is
    opened, so that a failure can remove it."""
    from environments import loading
    from environments.classic import util
    from environments.crawler import CrawlingRobotEnvironment

    try:
        module = loading.load_agent_module(
            loading.resolve_agent_dir(args.agent_dir), "qlearningAgents"
        )
    except loading.AgentFileMissing as error:
        print(f"crawler: {error}", file=sys.stderr)
        return 2
    if not isinstance(getattr(module, "QLearningAgent", None), type):
        print(
            f"crawler: {module.__file__} has no class QLearningAgent; the crawler drives it",
            file=sys.stderr,
        )
        return 1
    random.seed(args.seed)
    environment = CrawlingRobotEnvironment(invert_reward=args.invert_reward)
    agent = module.QLearningAgent(
        actionFn=environment.getPossibleActions,
        alpha=args.alpha,
        epsilon=args.epsilon,
        gamma=args.discount,
        numTraining=10**9,
    )
    every = args.curve_every or max(1, args.steps // 50)
    progress = Progress(args.steps)
    started = time.perf_counter()
    try:
        curve = train(agent, environment, args.steps, every, progress)
        progress.close()
        velocity = greedy_run(agent, CrawlingRobotEnvironment(), args.eval_actions)
    except util.NotDefinedError as error:
        progress.close()
        print(f"crawler: {error}; write it first", file=sys.stderr)
        return 1
    except Exception:
        progress.close()  # end the bar's line before the report
        raise
    seconds = time.perf_counter() - started
    direction = "backwards" if args.invert_reward else "forwards"
    print(
        f"learned for {args.steps} actions ({args.steps / seconds:,.0f} per second), "
        f"rewarded for crawling {direction}"
    )
    print(f"greedy velocity: {velocity:+.3f} units per action")
    if args.json:
        written.append(args.json)
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(
                {"steps": args.steps, "greedy_velocity": velocity, "curve": curve}, handle, indent=1
            )
            handle.write("\n")
    if args.plot:
        from environments import render

        written.append(args.plot)
        render.learning_curve(
            curve, args.plot, f"Q-learning on the crawler ({direction}), seed {args.seed}"
        )
        print(f"saved {args.plot}")
    if args.html:
        from environments import html

        frames = record_frames(agent, args.gif_actions)
        written.append(args.html)
        html.crawler_page(
            frames, curve, f"The crawler after {args.steps} actions ({direction})", args.html
        )
        print(f"saved {args.html} ({len(frames)} frames)")
    if args.gif:
        from environments import render

        written.append(args.gif)
        film = render.CrawlerAnimation(args.gif)
        greedy_run(agent, CrawlingRobotEnvironment(), args.gif_actions, film)
        film.close()
        print(f"saved {args.gif} ({film.frames} frames)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
