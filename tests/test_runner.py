"""``python -m environments.gridworld``: its JSON agrees with an independent value
iteration on every layout and on grids it has never seen, given as files."""

from __future__ import annotations

import json
import os

import pytest

from environments.gridworld import LAYOUTS

from .conftest import ROOT
from .independent import value_iteration

REFERENCE = os.path.join(ROOT, "reference")


def run_value(cli, tmp_path, grid, *flags):
    out = tmp_path / "out.json"
    result = cli(
        "-a",
        "value",
        "-g",
        grid,
        "--agent-dir",
        REFERENCE,
        "-q",
        "-k",
        "0",
        "--json",
        out,
        *flags,
        module="environments.gridworld",
    )
    assert result.returncode == 0, result.stderr
    return json.loads(out.read_text()), result


def check_against_independent(data, rows, noise, living, discount, iterations):
    values, qvalues = value_iteration(rows, noise, living, discount, iterations)

    def key(state):
        return tuple(state) if isinstance(state, list) else state

    got_values = {key(e["state"]): e["value"] for e in data["values"]}
    assert got_values.keys() == values.keys()
    for state, value in values.items():
        assert got_values[state] == pytest.approx(value, abs=1e-9)
    got_q = {(key(e["state"]), e["action"]): e["value"] for e in data["qvalues"]}
    assert got_q.keys() == qvalues.keys()
    for pair, q in qvalues.items():
        assert got_q[pair] == pytest.approx(q, abs=1e-9)
    for entry in data["policy"]:
        state = key(entry["state"])
        options = {a: q for (s, a), q in qvalues.items() if s == state}
        if not options:
            assert entry["action"] is None
        else:
            assert options[entry["action"]] == pytest.approx(max(options.values()), abs=1e-9)


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_json_agrees_with_an_independent_implementation(cli, tmp_path, name):
    data, _ = run_value(cli, tmp_path, name, "-i", "25", "-d", "0.85", "-n", "0.25", "-r", "-0.1")
    check_against_independent(data, LAYOUTS[name], 0.25, -0.1, 0.85, 25)


UNSEEN = {
    "corridor.grid": ["S _ _ _ _ _ _ 3"],
    "ring.grid": ["_ _ _ _", "_ # # _", "S # 4 _", "_ _ _ -2"],
    "tall.grid": ["5", "_", "_", "S", "#", "-5"],
    "floats.grid": ["0.5 _ _", "_ # 2.25", "S _ -1.5"],
}


@pytest.mark.parametrize("name", sorted(UNSEEN))
def test_json_agrees_on_grids_given_as_files(cli, tmp_path, name):
    path = tmp_path / name
    path.write_text("\n".join(UNSEEN[name]) + "\n")
    data, result = run_value(cli, tmp_path, path, "-i", "40", "-d", "0.9", "-n", "0.2")
    check_against_independent(data, UNSEEN[name], 0.2, 0.0, 0.9, 40)
    assert "Values after 40 iterations" in result.stdout


def test_book_grid_sanity_check(cli, tmp_path):
    data, _ = run_value(cli, tmp_path, "BookGrid", "-i", "100")
    start = next(e for e in data["values"] if e["state"] == [0, 0])
    assert start["value"] == pytest.approx(0.4907, abs=5e-5)
    assert next(e for e in data["policy"] if e["state"] == [0, 0])["action"] == "north"


def test_save_writes_a_png(cli, tmp_path):
    png = tmp_path / "values.png"
    _, result = run_value(cli, tmp_path, "MazeGrid", "-i", "30", "--save", png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000


def test_random_agent_runs_episodes_with_a_seed(cli):
    runs = [
        cli("-g", "BookGrid", "-k", "3", "--seed", "4", module="environments.gridworld")
        for _ in range(2)
    ]
    assert runs[0].returncode == 0, runs[0].stderr
    assert runs[0].stdout == runs[1].stdout
    assert runs[0].stdout.count("Episode") == 3


def test_bad_grid_and_stub_agent_errors_are_one_paragraph(cli, tmp_path):
    bad = tmp_path / "bad.grid"
    bad.write_text("S _\n_ ? _\n")
    result = cli("-g", bad, module="environments.gridworld")
    assert result.returncode == 2
    assert "bad.grid, line 2, column 3: unknown cell '?'" in result.stderr
    result = cli("-a", "value", module="environments.gridworld")
    assert result.returncode == 1
    assert "runValueIteration is not implemented yet" in result.stderr
    assert "Traceback" not in result.stderr
