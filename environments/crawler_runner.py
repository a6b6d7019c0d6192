"""``python -m environments.crawler``: teach the crawler to crawl, headless.

The agent (``QLearningAgent`` from ``--agent-dir``) learns for ``--steps`` actions;
then its greedy policy drives a freshly reset robot. ``--json`` writes the steps, the
greedy velocity and the learning curve; ``--plot`` draws the curve; ``--gif`` films the
greedy robot.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m environments.crawler",
        description="Train a Q-learning agent on the simulated crawler robot (pymunk).",
    )
    parser.add_argument("--steps", type=int, default=5000, help="training actions (5000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the agent's randomness")
    parser.add_argument("--epsilon", type=float, default=0.5)
    parser.add_argument("--alpha", type=float, default=0.8)
    parser.add_argument("--discount", type=float, default=0.9)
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
        type=int,
        default=100,
        help="greedy actions to measure the learned velocity (100)",
    )
    parser.add_argument(
        "--curve-every",
        type=int,
        default=0,
        help="steps per point of the learning curve (default: steps / 50)",
    )
    parser.add_argument("--json", metavar="PATH", help="write steps, velocity and curve")
    parser.add_argument("--plot", metavar="PNG", help="draw the learning curve")
    parser.add_argument("--gif", metavar="PATH", help="film the greedy robot")
    parser.add_argument(
        "--html", metavar="PATH", help="write a page that replays the greedy robot and the curve"
    )
    parser.add_argument("--gif-actions", type=int, default=40, help="actions filmed (40)")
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


def train(agent, environment, steps: int, curve_every: int, progress=None):
    curve, window = [], 0.0
    for step in range(1, steps + 1):
        state = environment.getCurrentState()
        action = agent.getAction(state)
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
        action = agent.getPolicy(state)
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
        action = agent.getPolicy(state)
        next_state = environment.states.next_state(state, action)
        environment.crawlingRobot.command(
            next_state, frames=3, on_frame=lambda robot, a=action: snapshot(robot, a)
        )
        environment.state = next_state
    return frames


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from environments import bootstrap

    if not bootstrap.set_up("crawler"):
        return 2
    try:
        return _run(args)
    except Exception as error:
        from environments.python2 import hint_for

        name = bootstrap.missing_dependency(error)
        if name is not None:
            print(f"crawler: {bootstrap.not_installed(name, error)}", file=sys.stderr)
            return 2
        if hint_for(error) is None:
            raise
        print(f"crawler: the agent raised {type(error).__name__}: {error}", file=sys.stderr)
        print(f"crawler: {hint_for(error)}", file=sys.stderr)
        return 1


def _run(args) -> int:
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
    seconds = time.perf_counter() - started
    direction = "backwards" if args.invert_reward else "forwards"
    print(
        f"learned for {args.steps} actions ({args.steps / seconds:,.0f} per second), "
        f"rewarded for crawling {direction}"
    )
    print(f"greedy velocity: {velocity:+.3f} units per action")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(
                {"steps": args.steps, "greedy_velocity": velocity, "curve": curve}, handle, indent=1
            )
            handle.write("\n")
    if args.plot:
        from environments import render

        render.learning_curve(
            curve, args.plot, f"Q-learning on the crawler ({direction}), seed {args.seed}"
        )
        print(f"saved {args.plot}")
    if args.html:
        from environments import html

        frames = record_frames(agent, args.gif_actions)
        html.crawler_page(
            frames, curve, f"The crawler after {args.steps} actions ({direction})", args.html
        )
        print(f"saved {args.html} ({len(frames)} frames)")
    if args.gif:
        from environments import render

        film = render.CrawlerAnimation(args.gif)
        greedy_run(agent, CrawlingRobotEnvironment(), args.gif_actions, film)
        film.close()
        print(f"saved {args.gif} ({film.frames} frames)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
