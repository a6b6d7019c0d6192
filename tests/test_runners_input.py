"""Bad input to the crawler and Pac-Man runners: one paragraph, no traceback.

Usage errors (flags, output paths, boards) exit 2 before anything runs; agent code that
fails exits 1 with its file and line.
"""

from __future__ import annotations

import os

import pytest

from environments import crawler_runner
from environments.pacman import layout, runner

from .conftest import ROOT

REFERENCE = os.path.join(ROOT, "reference")

SYNTAX_ERROR = "class QLearningAgent:\n    def __init__(self, **args)\n        pass\n"
INIT_RAISES = (
    "class QLearningAgent:\n"
    "    def __init__(self, **args):\n"
    "        raise RuntimeError('broken on purpose')\n"
    "\n"
    "\n"
    "class PacmanQAgent(QLearningAgent):\n"
    "    pass\n"
)
ILLEGAL = (
    "class QLearningAgent:\n"
    "    def __init__(self, **args):\n"
    "        pass\n"
    "\n"
    "    def getAction(self, state):\n"
    "        return 'fly'\n"
)
# Learns nothing; its greedy policy fails at the sixth call (after the evaluation).
LATE_FAILURE = (
    "import random\n"
    "\n"
    "\n"
    "class QLearningAgent:\n"
    "    def __init__(self, actionFn, **args):\n"
    "        self.actionFn = actionFn\n"
    "        self.calls = 0\n"
    "\n"
    "    def getAction(self, state):\n"
    "        return random.choice(list(self.actionFn(state)))\n"
    "\n"
    "    def observeTransition(self, state, action, next_state, reward):\n"
    "        pass\n"
    "\n"
    "    def getPolicy(self, state):\n"
    "        self.calls += 1\n"
    "        if self.calls > 5:\n"
    "            raise RuntimeError('late failure')\n"
    "        return self.actionFn(state)[0]\n"
)
OBSERVE_RAISES = (
    "class PacmanQAgent:\n"
    "    def __init__(self, **args):\n"
    "        pass\n"
    "\n"
    "    def observationFunction(self, state):\n"
    "        return 1 / 0\n"
    "\n"
    "    def getAction(self, state):\n"
    "        return 'Stop'\n"
)
STOPPER = "class Stopper:\n    def getAction(self, state):\n        return 'Stop'\n"


def agent_dir(tmp_path, source: str) -> str:
    folder = tmp_path / "agents"
    folder.mkdir()
    (folder / "qlearningAgents.py").write_text(source, encoding="utf-8")
    return str(folder)


def crawl(argv, capsys):
    """The crawler's exit code (a usage error's too) and its stderr."""
    try:
        code = crawler_runner.main(["--steps", "20", *argv])
    except SystemExit as stop:
        code = stop.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    "source, words, line",
    [
        (SYNTAX_ERROR, "SyntaxError", 2),
        (INIT_RAISES, "broken on purpose", 3),
        (ILLEGAL, "'fly'", None),
        ("x = 1\n", "no class QLearningAgent", None),
    ],
)
def test_crawler_agent_failures_name_the_file(source, words, line, tmp_path, capsys):
    code, err = crawl(["--agent-dir", agent_dir(tmp_path, source)], capsys)
    assert code == 1
    assert words in err and "qlearningAgents.py" in err and "Traceback" not in err
    if line is not None:
        assert f"qlearningAgents.py, line {line}" in err


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--eval-actions", "0"),
        ("--gif-actions", "0"),
        ("--curve-every", "-1"),
        ("--steps", "-5"),
        ("--epsilon", "nan"),
        ("--alpha", "2"),
        ("--discount", "-0.1"),
    ],
)
def test_crawler_counts_and_rates_out_of_range_are_usage_errors(flag, value, capsys):
    code, err = crawl(["--agent-dir", REFERENCE, flag, value], capsys)
    assert code == 2 and f"argument {flag}" in err


@pytest.mark.parametrize(
    "flag, name, words",
    [
        ("--json", "nodir/c.json", "no folder"),
        ("--plot", "nodir/c.png", "no folder"),
        ("--gif", "nodir/c.gif", "no folder"),
        ("--html", "nodir/c.html", "no folder"),
        ("--plot", "folder", "is a folder"),
        ("--plot", "c.gif", "ending in .png"),
        ("--gif", "c.png", "ending in .gif"),
    ],
)
def test_crawler_output_paths_are_checked_before_the_run(flag, name, words, tmp_path, capsys):
    (tmp_path / "folder").mkdir()
    broken = agent_dir(tmp_path, SYNTAX_ERROR)  # never loaded: the path fails first
    code, err = crawl(["--agent-dir", broken, flag, str(tmp_path / name)], capsys)
    assert code == 2 and flag in err and words in err
    assert sorted(os.listdir(tmp_path)) == ["agents", "folder"]


def test_a_failed_crawler_run_leaves_no_output(tmp_path, capsys):
    outputs = ["--json", str(tmp_path / "c.json"), "--html", str(tmp_path / "c.html")]
    argv = ["--agent-dir", agent_dir(tmp_path, LATE_FAILURE), "--eval-actions", "5", *outputs]
    code, err = crawl(argv, capsys)
    assert code == 1 and "late failure" in err and "qlearningAgents.py, line 18" in err
    assert sorted(os.listdir(tmp_path)) == ["agents"]


def pacman(argv, capsys):
    code = runner.main(["-l", "smallGrid", "-q", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    "source, words, line", [(SYNTAX_ERROR, "SyntaxError", 2), (INIT_RAISES, "broken", 3)]
)
def test_pacman_agent_files_that_fail_name_the_file(source, words, line, tmp_path, capsys):
    code, _, err = pacman(["--agent-dir", agent_dir(tmp_path, source)], capsys)
    assert code == 1 and words in err and f"qlearningAgents.py, line {line}" in err


def test_pacman_agent_code_that_raises_names_the_file_and_line(tmp_path, capsys):
    code, _, err = pacman(["--agent-dir", agent_dir(tmp_path, OBSERVE_RAISES)], capsys)
    assert code == 1
    assert "observationFunction: ZeroDivisionError" in err
    assert "qlearningAgents.py, line 6" in err


@pytest.mark.parametrize(
    "args, words",
    [
        ("-a epsilon=abc", "epsilon must be a number"),
        ("-a alpha=1.5", "alpha must be from"),
        ("-a numTraining=x", "numTraining must be a whole number"),
        ("-p ApproximateQAgent -a extractor=simpleExtractor", "no such feature extractor"),
    ],
)
def test_pacman_bad_agent_arguments_are_usage_errors(args, words, capsys):
    code, _, err = pacman(["--agent-dir", REFERENCE, *args.split()], capsys)
    assert code == 2 and words in err


def test_a_pacman_output_that_fails_to_write_leaves_none(tmp_path, monkeypatch, capsys):
    from environments.pacman import drawing

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(drawing, "film_game", disk_full)
    names = ("p.json", "p.png", "p.gif", "p.html")
    outputs = [f"--{n[2:]}" if n != "p.png" else "--plot" for n in names]
    argv = ["--agent-dir", REFERENCE, "-p", "PacmanQAgent", "-x", "20", "-n", "21"]
    for flag, name in zip(outputs, names):
        argv += [flag, str(tmp_path / name)]
    code, out, err = pacman(argv, capsys)
    assert code == 1 and "Traceback" not in err
    assert f"cannot write {tmp_path / 'p.gif'}: No space left on device" in err
    assert os.listdir(tmp_path) == [] and "saved" not in out


@pytest.mark.parametrize(
    "flag, name, words",
    [
        ("--json", "nodir/p.json", "no folder"),
        ("--plot", "nodir/p.png", "no folder"),
        ("--gif", "nodir/p.gif", "no folder"),
        ("--html", "nodir/p.html", "no folder"),
        ("--plot", "folder", "is a folder"),
    ],
)
def test_pacman_output_paths_are_checked_before_the_run(flag, name, words, tmp_path, capsys):
    (tmp_path / "folder").mkdir()
    good = ["--json", str(tmp_path / "first.json")] if flag != "--json" else []
    argv = ["--agent-dir", REFERENCE, *good, flag, str(tmp_path / name)]
    code, _, err = pacman(argv, capsys)
    assert code == 2 and flag in err and words in err
    assert sorted(os.listdir(tmp_path)) == ["folder"]


def test_built_in_agents_need_no_agent_file(tmp_path, capsys):
    broken = agent_dir(tmp_path, SYNTAX_ERROR)
    code, out, _ = pacman(["-p", "RandomAgent", "--agent-dir", broken], capsys)
    assert code == 0 and "game 1: Pac-Man" in out


@pytest.mark.parametrize(
    "board, words",
    [
        ("%%%%\n%P %\n%%%%\n", "no food"),
        ("%%%%%\n%P%.%\n%%%%%\n", "line 2, column 4: Pac-Man cannot reach"),
    ],
)
def test_a_board_that_cannot_be_won_is_refused(board, words, tmp_path, capsys):
    path = tmp_path / "stuck.lay"
    path.write_text(board, encoding="utf-8")
    with pytest.raises(layout.LayoutError):  # first: unchecked, the game would never end
        layout.check_playable(layout.load_layout(str(path)))
    for agent in ("RandomAgent", "LeftTurnAgent"):
        code, _, err = pacman(["-p", agent, "-l", str(path)], capsys)
        assert code == 2 and str(path) in err and words in err


def test_a_game_stops_at_the_move_limit(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(runner, "MOVE_LIMIT", 30)
    folder = agent_dir(tmp_path, STOPPER)
    out = str(tmp_path / "p.json")
    code, _, err = pacman(
        ["-p", "Stopper", "-k", "0", "--agent-dir", folder, "--json", out], capsys
    )
    assert code == 1 and "reached 30 moves" in err
    assert not os.path.exists(out)
