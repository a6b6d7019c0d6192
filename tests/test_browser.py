"""Pictures and pages, checked as a person would see them: the replay pages and the HTML
report opened in headless Chromium (Debian's `chromium`), the failure pictures as PNGs."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from .conftest import ROOT

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium is not installed: 'apt-get install chromium' (Debian) "
    "brings it; .ci/run installs it",
)
REFERENCE = os.path.join(ROOT, "reference")


def dom(path, tmp_path, fragment="") -> str:
    """The page's DOM after its scripts ran, as Chromium serialises it."""
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'chromium-profile'}",
        "--dump-dom",
        f"file://{path}{fragment}",
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=90)
    assert result.returncode == 0, result.stderr[-500:]
    return result.stdout


def text_of(page: str, element_id: str) -> str:
    match = re.search(rf'id="{re.escape(element_id)}"[^>]*>([^<]*)<', page)
    assert match, f"no element {element_id}"
    return match.group(1)


def page_data(path) -> dict:
    text = open(path, encoding="utf-8").read()
    payload = re.search(r"<script type='application/json' id='data'>(.*?)</script>", text, re.S)
    return json.loads(payload.group(1).replace("<\\/", "</"))


@needs_chromium
def test_the_value_iteration_page_shows_the_values_of_each_iteration(cli, tmp_path):
    from environments.gridworld import Gridworld
    from environments.loading import load_agent_module

    page = tmp_path / "vi.html"
    result = cli(
        "-a",
        "value",
        "-i",
        "12",
        "-k",
        "0",
        "-q",
        "-g",
        "MazeGrid",
        "--agent-dir",
        REFERENCE,
        "--html",
        page,
        module="environments.gridworld",
    )
    assert result.returncode == 0, result.stderr
    agent_class = load_agent_module(REFERENCE, "valueIterationAgents").ValueIterationAgent
    for k in (0, 4, 12):
        drawn = dom(page, tmp_path, f"#frame={k}")
        agent = agent_class(Gridworld("MazeGrid"), 0.9, k)
        for state in [(0, 0), (2, 2), (3, 4), (2, 4)]:
            assert text_of(drawn, f"v-{state[0]}-{state[1]}") == f"{agent.getValue(state):.2f}"
        assert f"after {k} iterations" in drawn
        assert text_of(drawn, "q-2-2-north") == f"{agent.getQValue((2, 2), 'north'):.2f}"


@needs_chromium
def test_the_q_learning_page_replays_episodes_and_steps(cli, tmp_path):
    page, out = tmp_path / "q.html", tmp_path / "q.json"
    result = cli(
        "-a",
        "q",
        "-k",
        "6",
        "-e",
        "0.8",
        "-q",
        "--seed",
        "2",
        "--agent-dir",
        REFERENCE,
        "--html",
        page,
        "--json",
        out,
        module="environments.gridworld",
    )
    assert result.returncode == 0, result.stderr
    data = page_data(page)
    last = len(data["frames"]) - 1
    for k in (1, last // 2, last):
        drawn = dom(page, tmp_path, f"#frame={k}")
        frame = data["frames"][k]
        for key, value in list(frame["qvalues"].items())[:6]:
            assert text_of(drawn, f"q-{key}") == f"{value:.2f}"
        assert frame["caption"].split(":")[0] in drawn  # "episode N"
    final = {
        (tuple(e["state"]), e["action"]): e["value"]
        for e in json.loads(out.read_text())["qvalues"]
        if isinstance(e["state"], list)
    }
    drawn = dom(page, tmp_path, f"#frame={last}")
    for (state, action), value in list(final.items())[:8]:
        assert text_of(drawn, f"q-{state[0]}-{state[1]}-{action}") == f"{value:.2f}"


@needs_chromium
def test_the_crawler_page_replays_the_robot(cli, tmp_path):
    page = tmp_path / "crawl.html"
    result = cli(
        "--agent-dir",
        REFERENCE,
        "--steps",
        "2000",
        "--gif-actions",
        "10",
        "--html",
        page,
        module="environments.crawler",
    )
    assert result.returncode == 0, result.stderr
    data = page_data(page)
    assert len(data["frames"]) == 31 and len(data["curve"]) == 50
    for k in (0, 15, 30):
        drawn = dom(page, tmp_path, f"#frame={k}")
        moved = data["frames"][k]["x"] - data["frames"][0]["x"]
        assert text_of(drawn, "distance") == f"{moved:.1f}"
        assert "<polyline" in drawn


@needs_chromium
def test_the_html_report_opens_from_disk_with_its_pictures(cli, tmp_path, vi_in_place):
    report = tmp_path / "report.html"
    result = cli(
        "--student-dir",
        vi_in_place,
        "-q",
        "q1",
        "--html",
        report,
        "--feedback-dir",
        tmp_path / "feedback",
        cwd=tmp_path,
        pictures=True,
    )
    assert result.returncode == 1
    drawn = dom(report, tmp_path)
    assert drawn.count('class="fail"') >= 3 and drawn.count('class="pass"') >= 1
    assert drawn.count("data:image/png;base64,") == 1
    assert "http" not in open(report).read().replace("http://www.w3.org", "")


def test_a_failing_grid_test_gets_a_picture_and_a_text_diff(cli, tmp_path, vi_in_place):
    folder = vi_in_place
    result = cli("--student-dir", folder, "-q", "q1", cwd=tmp_path, pictures=True)
    assert result.returncode == 1
    pictures = sorted(os.listdir(tmp_path / "feedback"))
    assert pictures == ["q1-03-vertical-bridge.png"]  # the first failed test of q1
    assert (tmp_path / "feedback" / pictures[0]).read_bytes()[:4] == b"\x89PNG"
    assert "picture: feedback/q1-03-vertical-bridge.png" in result.stdout
    assert "expected" in result.stdout and "yours" in result.stdout and "differ: " in result.stdout
    quiet = cli(
        "--student-dir",
        vi_in_place,
        "-q",
        "q1",
        "--no-pictures",
        cwd=tmp_path / "feedback",
        pictures=True,
    )
    assert "picture:" not in quiet.stdout
    every = cli(
        "--student-dir",
        folder,
        "-q",
        "q1",
        "--all-pictures",
        "--feedback-dir",
        tmp_path / "all",
        pictures=True,
    )
    assert len(os.listdir(tmp_path / "all")) == every.stdout.count("FAIL") == 4


def test_a_passing_run_imports_no_matplotlib(tmp_path):
    code = (
        "import sys, runpy\n"
        f"sys.argv = ['autograder.py', '--student-dir', {REFERENCE!r}, '-q', 'q1,q6']\n"
        "try:\n    runpy.run_path('autograder.py', run_name='__main__')\n"
        "except SystemExit as e:\n    code = e.code\n"
        "print('MPL', 'matplotlib' in sys.modules, code)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert "MPL False 0" in result.stdout, result.stdout[-300:]
