"""``python -m environments.pacman``: the classic's flags play the classic's games; the
outputs (JSON, plot, GIF, replay page); clear errors."""

from __future__ import annotations

import json
import os

import pytest

from environments.pacman import runner

from .conftest import ROOT, run_cli
from .test_pacman import golden_setups

REFERENCE = os.path.join(ROOT, "reference")


@pytest.mark.parametrize("setup", golden_setups()[-3:], ids=lambda s: s["flags"])
def test_the_classic_flags_play_the_recorded_games(setup, tmp_path, capsys):
    out = tmp_path / "games.json"
    assert runner.main([*setup["flags"].split(), "--json", str(out)]) == 0
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["test_games"] == [
        {"score": int(g["score"]), "win": g["win"]} for g in setup["games"]
    ]
    assert data["wins"] == sum(g["win"] for g in setup["games"])
    assert data["training_games"] == 0 and data["curve"] == []
    printed = capsys.readouterr().out
    assert printed.count("game ") == len(setup["games"])


def test_training_writes_json_plot_gif_and_page(tmp_path, capsys):
    paths = {name: tmp_path / name for name in ("g.json", "c.png", "g.gif", "r.html")}
    argv = "-p PacmanQAgent -x 250 -n 253 -l smallGrid -q".split()
    argv += ["--agent-dir", REFERENCE, "--seed", "7", "--json", str(paths["g.json"])]
    argv += ["--plot", str(paths["c.png"]), "--gif", str(paths["g.gif"])]
    argv += ["--html", str(paths["r.html"])]
    assert runner.main(argv) == 0
    data = json.loads(paths["g.json"].read_text(encoding="utf-8"))
    assert set(data) == {"layout", "training_games", "test_games", "wins", "curve"}
    assert data["layout"] == "smallGrid" and data["training_games"] == 250
    assert len(data["test_games"]) == 3
    assert [point["games"] for point in data["curve"]] == list(range(25, 251, 25))
    for point in data["curve"]:
        assert set(point) == {"games", "average_reward", "win_rate"}
        assert 0 <= point["win_rate"] <= 1
    assert paths["c.png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths["g.gif"].read_bytes()[:6] == b"GIF89a"
    page = paths["r.html"].read_text(encoding="utf-8")
    assert "id='board'" in page and '"frames"' in page and "first test game" in page
    assert "saved" in capsys.readouterr().out
    # The same seed plays the same games.
    again = tmp_path / "again.json"
    argv = "-p PacmanQAgent -x 250 -n 253 -l smallGrid -q".split()
    assert runner.main([*argv, "--agent-dir", REFERENCE, "--seed", "7", "--json", str(again)]) == 0
    assert json.loads(again.read_text(encoding="utf-8")) == data


def test_boards_are_printed_unless_quiet(capsys):
    assert runner.main("-p LeftTurnAgent -l testClassic -k 1 -n 1".split()) == 0
    printed = capsys.readouterr().out
    assert "%%%%%" in printed and "Score:" in printed


@pytest.mark.parametrize(
    "argv, words",
    [
        ("-l noSuchBoard -p GreedyAgent", "no such layout"),
        ("-g SmartGhost -p GreedyAgent", "DirectionalGhost"),
        ("-p NoAgent", "no such agent"),
        ("-p GreedyAgent -a foo=1", "does not take"),
        ("-p GreedyAgent -n 0", "-n must be"),
    ],
)
def test_bad_flags_exit_2_with_a_sentence(argv, words, capsys):
    assert runner.main(argv.split()) == 2
    assert words in capsys.readouterr().err


def test_a_malformed_layout_file_is_named(tmp_path, capsys):
    bad = tmp_path / "bad.lay"
    bad.write_text("%%%%\n%P x\n%%%%\n", encoding="utf-8")
    assert runner.main(["-p", "GreedyAgent", "-l", str(bad)]) == 2
    assert f"{bad}, line 2, column 4" in capsys.readouterr().err


def test_the_stubs_say_what_to_write(capsys):
    assert runner.main("-p PacmanQAgent -x 2 -n 3 -l smallGrid -q".split()) == 1
    assert "not implemented yet" in capsys.readouterr().err


def test_an_illegal_action_names_the_game_the_move_and_the_legal_actions(tmp_path, capsys):
    (tmp_path / "qlearningAgents.py").write_text(
        "from game import *\n"
        "class NorthAgent(Agent):\n"
        "    def getAction(self, state):\n"
        "        return Directions.NORTH\n",
        encoding="utf-8",
    )
    argv = ["-p", "NorthAgent", "-l", "smallGrid", "-q", "--agent-dir", str(tmp_path)]
    assert runner.main(argv) == 1
    err = capsys.readouterr().err
    assert "game 1, move 0" in err and "'North'" in err
    assert "legal actions there: West, Stop, East" in err and "% P   %" in err


def test_the_module_runs_as_a_program(tmp_path):
    out = tmp_path / "g.json"
    done = run_cli(
        "-p",
        "GreedyAgent",
        "-l",
        "smallGrid",
        "-n",
        "3",
        "-q",
        "--json",
        out,
        module="environments.pacman",
    )
    assert done.returncode == 0, done.stderr
    assert len(json.loads(out.read_text(encoding="utf-8"))["test_games"]) == 3
