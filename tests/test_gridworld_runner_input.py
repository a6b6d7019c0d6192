"""``python -m environments.gridworld`` on bad input: usage errors (exit 2) that name the
flag before anything runs, agent errors (exit 1) that name the student's file, episodes
that end, and no output file left by a failed run."""

from __future__ import annotations

import os

import pytest

from environments import gridworld as gw
from environments import gridworld_runner

from .conftest import ROOT

REFERENCE = os.path.join(ROOT, "reference")
MODULE = "environments.gridworld"

# A value agent whose getAction is the student's; the rest does nothing.
STUB_AGENT = """\
class ValueIterationAgent:
    def __init__(self, mdp, discount=0.9, iterations=100):
        self.mdp = mdp

    def getValue(self, state):
        return 0.0

    def getQValue(self, state, action):
        return 0.0

    def getPolicy(self, state):
        return None

    def getAction(self, state):
{body}
"""


def stub_folder(tmp_path, body: str, name="agents"):
    folder = tmp_path / name
    folder.mkdir()
    source = STUB_AGENT.format(body="\n".join("        " + line for line in body.splitlines()))
    (folder / "valueIterationAgents.py").write_text(source)
    return folder


def run(cli, *flags):
    # From the project root: elsewhere another checkout's environments could be imported.
    return cli("--agent-dir", REFERENCE, *flags, module=MODULE, timeout=60)


def assert_usage_error(result, flag):
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert f"argument {flag}" in result.stderr
    assert "Traceback" not in result.stderr
    assert "Values after" not in result.stdout  # refused before running


@pytest.mark.parametrize(
    "flags, named",
    [
        (["-k", "-1"], "-k/--episodes"),
        (["-i", "-3"], "-i/--iterations"),
        (["-e", "1.5"], "-e/--epsilon"),
        (["-e", "nan"], "-e/--epsilon"),
        (["-l", "2"], "-l/--learningRate"),
        (["-l", "nan"], "-l/--learningRate"),
        (["-d", "1.5"], "-d/--discount"),
        (["-d", "nan"], "-d/--discount"),
        (["-r", "nan"], "-r/--livingReward"),
        (["-r", "inf"], "-r/--livingReward"),
        (["-n", "1.5"], "-n/--noise"),
        (["-n", "-0.5"], "-n/--noise"),
        (["-n", "nan"], "-n/--noise"),
    ],
)
def test_bad_numbers_are_usage_errors_naming_the_flag(cli, flags, named):
    assert_usage_error(run(cli, "-a", "value", "-i", "3", "-q", *flags), named)


def test_zero_episodes_only_with_a_value_agent(cli):
    for agent in ("q", "random"):
        assert_usage_error(run(cli, "-a", agent, "-k", "0", "-q"), "-k/--episodes")
    # A value agent's values alone, even after 0 iterations, are something to look at.
    result = run(cli, "-a", "value", "-i", "0", "-k", "0", "-q")
    assert result.returncode == 0, result.stderr
    assert "Values after 0 iterations" in result.stdout
    assert "Average return" not in result.stdout


def test_the_gridworld_refuses_a_noise_that_is_not_a_probability():
    for noise in (1.5, -0.5, float("nan")):
        with pytest.raises(ValueError, match="noise must be a probability"):
            gw.Gridworld("BookGrid", noise=noise)
        with pytest.raises(ValueError, match="noise must be a probability"):
            gw.Gridworld("BookGrid").setNoise(noise)


def test_an_episode_stops_at_the_step_limit(cli, tmp_path):
    # North until the exit: in BookGrid's first column that bumps into the top wall forever.
    folder = stub_folder(tmp_path, 'return "exit" if state == (3, 2) else "north"')
    result = cli("-a", "value", "-n", "0", "-q", "--agent-dir", folder, module=MODULE, timeout=60)
    assert result.returncode == 0, result.stderr
    limit = gridworld_runner.STEP_LIMIT
    assert f"Episode 1 stopped at the step limit of {limit} steps" in result.stdout


@pytest.mark.parametrize(
    "flag, path, says",
    [
        ("--save", "nodir/v.png", "no folder"),
        ("--save", "x.txt", ".png, .svg, .pdf, .jpg or .jpeg"),
        ("--save", "noextension", ".png, .svg, .pdf, .jpg or .jpeg"),
        ("--save", "out2", "is a folder"),
        ("--json", "nodir/a.json", "no folder"),
        ("--json", "out2", "is a folder"),
        ("--html", "nodir/x.html", "no folder"),
        ("--html", "out2", "is a folder"),
    ],
)
def test_output_paths_are_checked_before_running(cli, tmp_path, flag, path, says):
    (tmp_path / "out2").mkdir()
    result = run(cli, "-a", "value", "-i", "3", "-q", flag, tmp_path / path)
    assert_usage_error(result, flag)
    assert says in result.stderr
    assert "the agent raised" not in result.stderr
    assert sorted(os.listdir(tmp_path)) == ["out2"]
    assert os.listdir(tmp_path / "out2") == []


def test_the_random_agent_refuses_output_flags(cli, tmp_path):
    assert_usage_error(run(cli, "--json", tmp_path / "a.json"), "--json")
    assert not (tmp_path / "a.json").exists()


def test_one_bad_output_path_leaves_no_other_output(cli, tmp_path):
    (tmp_path / "out2").mkdir()
    json_path, html_path = tmp_path / "out2" / "a.json", tmp_path / "nodir" / "x.html"
    result = run(cli, "-a", "value", "-q", "--json", json_path, "--html", html_path)
    assert_usage_error(result, "--html")
    assert os.listdir(tmp_path / "out2") == []


def test_an_output_that_fails_to_write_leaves_no_file(tmp_path, monkeypatch, capsys):
    from environments import html

    def broken(gridworld, frames, title, path):
        with open(path, "w", encoding="utf-8") as handle:
            handle.write("<html>half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(html, "gridworld_page", broken)
    flags = ["--agent-dir", REFERENCE, "-a", "value", "-i", "2", "-q"]
    code = gridworld_runner.main(
        [*flags, "--json", str(tmp_path / "a.json"), "--html", str(tmp_path / "x.html")]
    )
    assert code == 1
    assert "cannot write" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []
    # Written, the files are where they were asked for, with no temporary file beside.
    monkeypatch.undo()
    svg = tmp_path / "v.svg"
    code = gridworld_runner.main([*flags, "--json", str(tmp_path / "a.json"), "--save", str(svg)])
    assert code == 0
    assert sorted(os.listdir(tmp_path)) == ["a.json", "v.svg"]
    assert f"saved {svg}" in capsys.readouterr().out


def test_a_missing_class_names_the_students_file(cli, tmp_path):
    folder = tmp_path / "agents"
    folder.mkdir()
    (folder / "valueIterationAgents.py").write_text("class ValueIterationAgnet:\n    pass\n")
    result = cli("-a", "value", "-q", "--agent-dir", folder, module=MODULE)
    assert result.returncode == 1
    assert "valueIterationAgents.py defines no class ValueIterationAgent" in result.stderr
    assert "gridworld_runner.py" not in result.stderr
    assert "Traceback" not in result.stderr


def test_an_illegal_action_names_the_agents_method(cli, tmp_path):
    folder = stub_folder(tmp_path, 'return "up"')
    result = cli("-a", "value", "-q", "--agent-dir", folder, module=MODULE)
    assert result.returncode == 1
    assert "ValueIterationAgent.getAction" in result.stderr
    assert "valueIterationAgents.py, line 14) returned 'up'" in result.stderr
    assert "gridworld_runner.py" not in result.stderr


def test_an_error_in_a_library_the_agent_called_names_the_agents_line(cli, tmp_path):
    folder = stub_folder(tmp_path, "import random\nreturn random.choice([])")
    result = cli("-a", "value", "-q", "--agent-dir", folder, module=MODULE)
    assert result.returncode == 1
    assert "IndexError" in result.stderr
    assert "valueIterationAgents.py, line 16)" in result.stderr


def test_a_missing_agent_folder_is_a_usage_error(cli, tmp_path):
    missing = tmp_path / "nowhere"
    result = cli("-a", "value", "-q", "--agent-dir", missing, module=MODULE)
    assert_usage_error(result, "--agent-dir")
    assert str(missing) in result.stderr
    # The random agent needs no agent files.
    empty = tmp_path / "empty"
    empty.mkdir()
    result = cli("-q", "--agent-dir", empty, module=MODULE)
    assert result.returncode == 0, result.stderr
