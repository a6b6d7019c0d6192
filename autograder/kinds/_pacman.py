"""Pieces the Pac-Man kinds share: a test file's board, the agent, and what becomes of
agent code's failures in the middle of a game."""

from __future__ import annotations

from autograder.errors import GraderError, StudentError
from environments.classic import util
from environments.pacman import layout  # loaded before a worker gives up root

GHOSTS = ("RandomGhost", "DirectionalGhost")


def board_of(environment: dict, where: str = ""):
    """The Layout of a test file's ``environment`` (``layout``: a shipped board's name or
    the rows of a board), or a GraderError naming ``environment.layout``."""
    board = environment.get("layout")
    try:
        if isinstance(board, str):
            if "/" in board or "\\" in board or board not in layout.layout_names():
                raise layout.LayoutError(board, "not a shipped board's name")
            return layout.load_layout(board)
        return layout.parse_layout("\n".join(board or []), source="environment.layout")
    except layout.LayoutError as error:
        raise GraderError(
            error.reason if isinstance(board, str) else str(error), where, "environment.layout"
        ) from None


def num_ghosts(environment: dict) -> int:
    return environment.get("num_ghosts", 4)


def ghost_type(environment: dict) -> str:
    return environment.get("ghost", "RandomGhost")


def make_agent(ctx, cls, agent: dict, training: int):
    """In the worker: the agent class built with the test's parameters (the classic's
    defaults for those the file leaves out)."""
    arguments = {"numTraining": training}
    for name, argument in (("epsilon", "epsilon"), ("alpha", "alpha"), ("discount", "gamma")):
        if name in agent:
            arguments[argument] = agent[name]
    if "extractor" in agent:
        arguments["extractor"] = agent["extractor"]
    shown = ", ".join(f"{k}={v!r}" for k, v in arguments.items())
    return ctx.call(f"constructing {cls.__name__}({shown})", lambda: cls(**arguments))


def game_name(number: int, training: int) -> str:
    if number <= training:
        return f"training game {number}"
    return f"test game {number - training} (game {number})"


def reraise(error, ctx, training: int):
    """In the worker: an AgentError of the game loop, made the worker's report. An
    exception of agent code is raised again (its own traceback, the place as what the
    worker was doing); an illegal action becomes a StudentError."""
    who = "Pac-Man" if error.agent == 0 else f"ghost {error.agent}"
    game = game_name(error.game, training)
    if error.method == "getAction":
        place = f"{game}, Pac-Man's move {error.move + 1}: {who}'s getAction"
    elif error.method == "observationFunction":
        place = (
            f"{game}, after Pac-Man's move {error.move}: {who}'s observationFunction (which "
            "calls update with the move's reward)"
        )
    elif error.method == "final":
        place = f"{game}, at its end (after {error.move} moves): {who}'s final"
    else:
        place = f"{game}: {who}'s {error.method}"
    legal = ", ".join(error.legal) or "none"
    board = str(error.state) if error.state is not None else "(unknown)"
    if error.cause is not None:
        if isinstance(error.cause, util.NotDefinedError):
            raise error.cause
        ctx.doing = f"{place}, with the legal actions {legal}, in this state:\n{board}"
        raise error.cause
    raise StudentError("wrong_action", f"{place} {error.reason}, in this state:\n{board}")
