"""Pictures and pages, checked as a person would see them: the replay pages and the HTML
report opened in headless Chromium (Debian's `chromium`), the failure pictures as PNGs."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import pytest

from .conftest import ROOT, loaded_by_a_grade

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None,
    reason="headless Chromium is not installed: 'apt-get install chromium' (Debian) "
    "brings it; .ci/run installs it",
)
try:
    import selenium  # noqa: F401
except ImportError:
    selenium = None
needs_driver = pytest.mark.skipif(
    CHROMIUM is None or DRIVER is None or selenium is None,
    reason="driving Chromium needs Debian's 'chromium' and 'chromium-driver' and the "
    "'selenium' package (the dev extra); .ci/run installs them",
)


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium driven through chromedriver (no download of anything)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1200,900",
    ):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def slide_to(browser, frame: int) -> None:
    """Move the page's slider with the keyboard, as a person would, one step a key."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    slider = browser.find_element(By.ID, "frame")
    slider.send_keys(Keys.HOME)
    for _ in range(frame):
        slider.send_keys(Keys.ARROW_RIGHT)
    assert slider.get_attribute("value") == str(frame)


def shown(browser, element_id: str) -> str:
    from selenium.webdriver.common.by import By

    return browser.find_element(By.ID, element_id).text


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


@needs_driver
def test_the_value_iteration_page_shows_the_values_of_each_iteration(cli, tmp_path, browser):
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
    browser.get(f"file://{page}")
    for k in (0, 4, 12, 7):
        slide_to(browser, k)
        agent = agent_class(Gridworld("MazeGrid"), 0.9, k)
        for state in [(0, 0), (2, 2), (3, 4), (2, 4)]:
            assert shown(browser, f"v-{state[0]}-{state[1]}") == f"{agent.getValue(state):.2f}"
        assert shown(browser, "caption") == f"after {k} iterations"
        assert shown(browser, "q-2-2-north") == f"{agent.getQValue((2, 2), 'north'):.2f}"
    # A link can open the page at a frame too.
    assert "after 5 iterations" in dom(page, tmp_path, "#frame=5")


@needs_driver
def test_the_q_learning_page_replays_episodes_and_steps(cli, tmp_path, browser):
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


@needs_driver
def test_the_crawler_page_replays_the_robot(cli, tmp_path, browser):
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
    browser.get(f"file://{page}")
    for k in (0, 15, 30):
        slide_to(browser, k)
        moved = data["frames"][k]["x"] - data["frames"][0]["x"]
        assert shown(browser, "distance") == f"{moved:.1f}"
        assert shown(browser, "action") == data["frames"][k]["action"]
    assert "<polyline" in dom(page, tmp_path)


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
    assert "http" not in open(report, encoding="utf-8").read().replace("http://www.w3.org", "")


def test_a_failing_grid_test_gets_a_picture_and_a_text_diff(cli, tmp_path, vi_in_place):
    folder = vi_in_place
    result = cli("--student-dir", folder, "-q", "q1", cwd=tmp_path, pictures=True)
    assert result.returncode == 1
    pictures = sorted(os.listdir(tmp_path / "feedback"))
    assert pictures == ["q1-03-vertical-bridge.png"]  # the first failed test of q1
    assert (tmp_path / "feedback" / pictures[0]).read_bytes()[:4] == b"\x89PNG"
    assert "picture: feedback/q1-03-vertical-bridge.png" in result.stdout
    assert (
        "expected" in result.stdout
        and "yours" in result.stdout
        and " differences, in " in result.stdout
    )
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
    assert loaded_by_a_grade(REFERENCE, "q1,q6", ("matplotlib",)) == ([], 0)


@needs_driver
def test_the_assignment_page_opens_offline_with_every_picture(tmp_path, browser):
    """The handout's assignment.html (here for q1 and q9: a gridworld and two crawler
    pictures, drawn with the reference), opened with the network switched off."""
    from selenium.webdriver.common.by import By

    from autograder import discovery
    from autograder.instructor import assignment

    tests = tmp_path / "test_cases"
    for qid in ("q1", "q9"):
        shutil.copytree(os.path.join(ROOT, "test_cases", qid), tests / qid)
    questions = discovery.discover(str(tests))
    written = assignment.write(str(tests), questions, str(tmp_path), REFERENCE)
    page = tmp_path / "assignment.html"
    assert str(page) in written and (tmp_path / "assignment.md").exists()
    text = page.read_text(encoding="utf-8")
    assert not re.findall(r"(?:src|href)='(?!data:|#)", text)  # nothing to fetch
    markdown = (tmp_path / "assignment.md").read_text(encoding="utf-8")
    for name in ("q1-1.png", "q9-1-1.gif", "q9-1-2.png"):  # q9's command draws two
        assert f"(assignment-pictures/{name})" in markdown
        assert (tmp_path / "assignment-pictures" / name).stat().st_size > 1000
    offline = {"offline": True, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0}
    browser.execute_cdp_cmd("Network.enable", {})
    browser.execute_cdp_cmd("Network.emulateNetworkConditions", offline)
    try:
        browser.get(f"file://{page}")
        images = browser.find_elements(By.TAG_NAME, "img")
        assert len(images) == 3
        for image in images:
            loaded = browser.execute_script(
                "return arguments[0].complete && arguments[0].naturalWidth", image
            )
            assert loaded and loaded > 100, image.get_attribute("alt")
        headings = [h.text for h in browser.find_elements(By.TAG_NAME, "h2")]
        assert headings == ["q1: Value iteration (6 points)", "q9: The crawler (3 points)"]
        rows = browser.find_elements(By.CSS_SELECTOR, "table tr")
        assert [r.text for r in rows[1:]] == ["q1 Value iteration 6", "q9 The crawler 3 q6"]
    finally:
        browser.execute_cdp_cmd("Network.emulateNetworkConditions", {**offline, "offline": False})
