"""``python -m environments.pacman``: play Pac-Man, train a learning agent, headless.

The classic's flags (``-p AGENT -a k=v,... -x TRAINING -n GAMES -l LAYOUT -k GHOSTS -g
GHOSTTYPE -q``; ``-f`` is accepted and is the default: the seed is fixed), plus
``--seed``, ``--agent-dir`` (whose ``qlearningAgents.py`` to use), ``--json``,
``--plot``, ``--gif`` and ``--html``. The first ``-x`` games are training games (a
progress bar on a terminal); the others are test games, each reported, with the board
after every move unless ``-q``.

    python -m environments.pacman -p PacmanQAgent -x 2000 -n 2010 -l smallGrid -q
    python -m environments.pacman -p ApproximateQAgent -a extractor=SimpleExtractor \\
        -x 50 -n 60 -l mediumGrid --html replay.html --plot curve.png
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import random
import sys
import time

from environments.arguments import OutputFailed, write_outputs

DEFAULT_SEED = "cs188"
CURVE_WINDOW = 100
# Pac-Man's moves in one game before it is stopped (the classic has no limit; a game on
# a shipped board takes hundreds).
MOVE_LIMIT = 100_000
# -a options that ReinforcementAgent reads as numbers: (kind, lowest, highest).
NUMBER_OPTIONS = {
    "epsilon": (float, 0.0, 1.0),
    "alpha": (float, 0.0, 1.0),
    "gamma": (float, 0.0, 1.0),
    "numTraining": (int, 0, None),
}


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m environments.pacman",
        description="Play Pac-Man headless: the classic game, its agents and yours.",
    )
    parser.add_argument(
        "-p",
        "--pacman",
        default="PacmanQAgent",
        help="the Pac-Man agent: a class of qlearningAgents.py in --agent-dir, or "
        "LeftTurnAgent, GreedyAgent, RandomAgent (default PacmanQAgent)",
    )
    parser.add_argument(
        "-a",
        "--agentArgs",
        default="",
        metavar="K=V,...",
        help="arguments for the agent, as in the classic: epsilon=0.1,extractor=SimpleExtractor",
    )
    parser.add_argument(
        "-x", "--numTraining", type=int, default=0, help="training games, played first (0)"
    )
    parser.add_argument("-n", "--numGames", type=int, default=1, help="games in all (1)")
    parser.add_argument(
        "-l", "--layout", default="mediumClassic", help="a board's name or a file (mediumClassic)"
    )
    parser.add_argument("-k", "--numghosts", type=int, default=4, help="at most this many ghosts")
    parser.add_argument(
        "-g", "--ghost", default="RandomGhost", help="RandomGhost (default) or DirectionalGhost"
    )
    parser.add_argument("-q", "--quietTextGraphics", action="store_true", help="no boards")
    parser.add_argument(
        "-f",
        "--fixRandomSeed",
        action="store_true",
        help="accepted for the classic's sake: the seed is always fixed (see --seed)",
    )
    parser.add_argument(
        "--seed",
        default=DEFAULT_SEED,
        help="seed of Python's random (an integer, or text; default 'cs188', the classic's -f)",
    )
    parser.add_argument(
        "--agent-dir",
        default="student",
        help="folder of qlearningAgents.py: student (default), reference, a path",
    )
    parser.add_argument("--json", metavar="PATH", help="write the games and the curve as JSON")
    parser.add_argument("--plot", metavar="PNG", help="draw the training curve")
    parser.add_argument("--gif", metavar="PATH", help="film the first test game")
    parser.add_argument("--html", metavar="PATH", help="a replay page of the first test game")
    return parser


class UsageError(Exception):
    """A flag that cannot work: the message says which and why."""


class GameTooLong(Exception):
    """A game reached :data:`MOVE_LIMIT` moves of Pac-Man."""


def _usage(message: str):
    raise UsageError(message)


def check_numbers(options: dict) -> None:
    """The -a options read as numbers must be numbers in their range."""
    for key, (kind, low, high) in NUMBER_OPTIONS.items():
        if key not in options:
            continue
        text = options[key]
        try:
            value = kind(text)
        except (TypeError, ValueError):
            noun = "a whole number" if kind is int else "a number"
            raise UsageError(f"-a {key}={text}: {key} must be {noun}") from None
        if not (low <= value and (high is None or value <= high)):  # also refuses nan
            bound = f"from {low} to {high}" if high is not None else f"at least {low}"
            raise UsageError(f"-a {key}={text}: {key} must be {bound}")


def parse_agent_args(text: str) -> dict:
    """``k=v,k2=v2`` as the classic read it: values stay text, a bare ``k`` means 1."""
    options = {}
    for part in (text or "").split(","):
        part = part.strip()
        if not part:
            continue
        key, sep, value = part.partition("=")
        if not key.strip():
            raise UsageError(f"-a: {part!r} has no name before '='")
        options[key.strip()] = value if sep else 1
    return options


def seed_value(text):
    try:
        return int(text)
    except (TypeError, ValueError):
        return text


def find_agent_class(name: str, agent_dir: str):
    """The class called ``name``: one of the built-in Pac-Man agents, else from
    ``qlearningAgents.py`` in ``agent_dir`` (loaded only then)."""
    from environments import loading
    from environments.pacman import agents

    if name in agents.PACMAN_AGENTS:  # needs no agent file
        return agents.PACMAN_AGENTS[name]
    try:
        module = loading.load_agent_module(agent_dir, "qlearningAgents")
    except loading.AgentFileMissing:
        raise UsageError(f"-p {name}: there is no qlearningAgents.py in {agent_dir}") from None
    if isinstance(getattr(module, name, None), type):
        return getattr(module, name)
    known = sorted(agents.PACMAN_AGENTS) + ["PacmanQAgent", "ApproximateQAgent"]
    raise UsageError(f"-p {name}: no such agent (try {', '.join(known)})")


def make_agent(cls, options: dict, training: int):
    options = dict(options)
    if training > 0 and "numTraining" not in options:
        parameters = inspect.signature(cls).parameters
        accepts = "numTraining" in parameters or any(
            p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()
        )
        if accepts:
            options["numTraining"] = training
    try:
        return cls(**options)
    except TypeError as error:
        raise UsageError(f"-a: {cls.__name__} does not take these arguments ({error})") from None
    except Exception as error:
        # util.lookup's words for a name it cannot find: -a extractor=... names none.
        text = str(error)
        if (
            "extractor" in options
            and str(options["extractor"]) in text
            and ("neither a name" in text or "ambiguous" in text)
        ):
            raise UsageError(
                f"-a extractor={options['extractor']}: no such feature extractor "
                "(IdentityExtractor, CoordinateExtractor, SimpleExtractor, or a class of "
                "your qlearningAgents.py; names are case-sensitive)"
            ) from None
        raise


def learning_curve(results, window: int | None = None) -> list:
    """Average score and win rate of each ``window`` training games (the last window may
    be shorter): by default :data:`CURVE_WINDOW`, or a tenth of the training games when
    there are fewer than ten windows' worth, so that a short training still draws a
    curve (50 games: ten points of 5, not one of 50)."""
    training = [r for r in results if r.training]
    if window is None:
        window = max(1, min(CURVE_WINDOW, len(training) // 10))
    curve = []
    for start in range(0, len(training), window):
        chunk = training[start : start + window]
        curve.append(
            {
                "games": start + len(chunk),
                "average_reward": sum(r.score for r in chunk) / len(chunk),
                "win_rate": sum(r.win for r in chunk) / len(chunk),
            }
        )
    return curve


def summary(layout_name, results) -> dict:
    tests = [r for r in results if not r.training]
    return {
        "layout": layout_name,
        "training_games": sum(r.training for r in results),
        "test_games": [{"score": r.score, "win": r.win} for r in tests],
        "wins": sum(r.win for r in tests),
        "curve": learning_curve(results),
    }


def turns_of_pacman(history, agents_count):
    """The states before each of Pac-Man's moves, and the last one."""
    frames = history[::agents_count]
    if frames[-1] is not history[-1]:
        frames.append(history[-1])
    return frames


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from environments import bootstrap

    if not bootstrap.set_up("pacman"):
        return 2
    try:
        return run(args)
    except UsageError as error:
        print(f"pacman: {error}", file=sys.stderr)
        return 2
    except OutputFailed as error:
        print(f"pacman: {error}; no output was written", file=sys.stderr)
        return 1
    except Exception as error:  # agent code: one paragraph naming its file, no traceback
        from environments.crawler_runner import describe_agent_error

        name = bootstrap.missing_dependency(error)
        if name is not None:
            print(f"pacman: {bootstrap.not_installed(name, error)}", file=sys.stderr)
            return 2
        for line in describe_agent_error(error):
            print(f"pacman: {line}", file=sys.stderr)
        return 1


def run(args) -> int:
    from environments import loading
    from environments.arguments import FILM_EXTENSIONS, PICTURE_EXTENSIONS, check_outputs
    from environments.classic import util
    from environments.crawler_runner import Progress
    from environments.pacman import ghosts, layout, play

    check_outputs(
        _usage,
        [
            ("--json", args.json, None),
            ("--plot", args.plot, PICTURE_EXTENSIONS),
            ("--gif", args.gif, FILM_EXTENSIONS),
            ("--html", args.html, None),
        ],
    )

    if args.numGames < 1 or args.numTraining < 0:
        raise UsageError("-n must be at least 1 and -x at least 0")
    if args.numghosts < 0:
        raise UsageError("-k must be at least 0")
    if args.ghost not in ghosts.GHOST_TYPES:
        raise UsageError(f"-g {args.ghost}: choose {' or '.join(ghosts.GHOST_TYPES)}")
    try:
        board = layout.load_layout(args.layout)
        layout.check_playable(board)
    except layout.LayoutError as error:
        raise UsageError(str(error)) from None
    agent_dir = loading.resolve_agent_dir(args.agent_dir)
    options = parse_agent_args(args.agentArgs)
    check_numbers(options)
    random.seed(seed_value(args.seed))
    try:
        cls = find_agent_class(args.pacman, agent_dir)
        pacman = make_agent(cls, options, args.numTraining)
    except UsageError:
        raise
    except util.NotDefinedError as error:
        print(f"pacman: {error}; write it first", file=sys.stderr)
        return 1
    team = [ghosts.GHOST_TYPES[args.ghost](i + 1) for i in range(args.numghosts)]
    training = min(args.numTraining, args.numGames)
    progress = Progress(training) if training else None
    first_test = training + 1 if args.numGames > training else None
    film = bool(args.gif or args.html)
    show = not args.quietTextGraphics
    started = time.perf_counter()
    results = []
    try:
        for number in range(1, args.numGames + 1):
            testing = number > training
            kept = film and number == first_test
            result = play.play_game(
                board,
                pacman,
                team,
                number=number,
                training=not testing,
                record=testing and (show or kept),
                move_limit=MOVE_LIMIT,
                limit_error=GameTooLong,
            )
            results.append(result)
            if not testing:
                if progress is not None:
                    progress.update(number)
                    if number == training:
                        progress.close()
                continue
            if show:
                for state in turns_of_pacman(result.history, len(result.history[0]._agents)):
                    print(state)
                    print()
            outcome = "won" if result.win else "lost"
            print(f"game {number}: Pac-Man {outcome}, score {result.score} ({result.moves} moves)")
            if not kept:
                result.history = []
    except GameTooLong:
        if progress is not None:
            progress.close()
        print(
            f"pacman: game {number} reached {MOVE_LIMIT:,} moves of Pac-Man without ending "
            "and was stopped (a game ends when Pac-Man eats all the food or a ghost catches "
            "him); no output was written",
            file=sys.stderr,
        )
        return 1
    except (util.NotDefinedError, play.AgentError) as error:
        if progress is not None:
            progress.close()
        if isinstance(error, play.AgentError) and isinstance(error.cause, util.NotDefinedError):
            error = error.cause
        if isinstance(error, util.NotDefinedError):
            print(f"pacman: {error}; write it first", file=sys.stderr)
        else:
            print(f"pacman: {describe_failure(error)}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - started
    report(args, board, results, training, seconds)
    return 0


def describe_failure(error) -> str:
    lines = [str(error)]
    if error.state is not None:
        lines.append(f"legal actions there: {', '.join(error.legal) or 'none'}")
        lines.append(str(error.state))
    return "\n".join(lines)


def report(args, board, results, training, seconds) -> None:
    tests = [r for r in results if not r.training]
    rate = len(results) / seconds if seconds > 0 else float("inf")
    print(f"played {len(results)} games in {seconds:.2f} s ({rate:,.0f} per second)")
    if training:
        print(f"trained on {training} games")
    if tests:
        wins = sum(r.win for r in tests)
        average = sum(r.score for r in tests) / len(tests)
        print(
            f"test games: {wins}/{len(tests)} won ({wins / len(tests):.2f}), "
            f"average score {average:.1f}"
        )
    data = summary(board.name, results)
    first = next((r for r in tests if r.history), None)
    agents_count = len(first.history[0]._agents) if first else 1
    for flag, wanted in (("--gif", args.gif), ("--html", args.html)):
        if wanted and first is None:
            what = "films" if flag == "--gif" else "replays"
            print(
                f"pacman: {flag} {what} a test game, and there is none (-n <= -x)", file=sys.stderr
            )
    # (path, write it to a given path, unused): written together through temporary files,
    # so that a failure leaves none of them; each write says what to print once all are.
    outputs: list = []
    said: dict = {}
    if args.json:

        def write_json(path):
            with open(path, "w", encoding="utf-8") as handle:
                json.dump(data, handle, indent=1)
                handle.write("\n")
            said[args.json] = f"saved {args.json}"

        outputs.append((args.json, write_json, None))
    if args.plot:
        from environments.pacman import drawing

        def write_plot(path):
            title = f"{args.pacman} on {board.name}, seed {args.seed}"
            drawing.learning_plot(data["curve"], path, title)
            said[args.plot] = f"saved {args.plot}"

        outputs.append((args.plot, write_plot, None))
    if args.gif and first is not None:
        from environments.pacman import drawing

        def write_gif(path):
            frames = turns_of_pacman(first.history, agents_count)
            count = drawing.film_game(board, frames, path, title=board.name)
            said[args.gif] = f"saved {args.gif} ({count} frames)"

        outputs.append((args.gif, write_gif, None))
    if args.html and first is not None:
        from environments.pacman import replay

        heading = (
            f"{args.pacman} on {os.path.basename(board.name)}: "
            f"the first test game after {training} training games"
        )

        def write_html(path):
            count = replay.replay_page(board, first.history, data["curve"], heading, path)
            said[args.html] = f"saved {args.html} ({count} frames)"

        outputs.append((args.html, write_html, None))
    write_outputs(outputs)
    for path, _, _ in outputs:
        print(said[path])


if __name__ == "__main__":
    raise SystemExit(main())
