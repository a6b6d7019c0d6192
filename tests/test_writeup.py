"""The questions' write-ups (test_cases/QUESTION/README.md): their checks, --about, the
HTML report, and verify's refusals."""

from __future__ import annotations

import os
import shutil

import pytest

from autograder import discovery, writeup
from autograder.instructor import assignment

from .conftest import ROOT

TEST_CASES = os.path.join(ROOT, "test_cases")
QUESTIONS = discovery.discover(TEST_CASES)


@pytest.mark.parametrize("question", QUESTIONS, ids=[q.id for q in QUESTIONS])
def test_every_question_has_a_write_up_that_agrees_with_its_question_json(question):
    found, problems = assignment.problems_of(TEST_CASES, question)
    assert problems == []
    assert found.qid == question.id and found.points == question.points
    assert {"sh"} <= {c.block for c in found.commands}
    assert any(f"python autograder.py -q {question.id}" == c.line for c in found.commands)


GOOD = """# q2: Bridge crossing analysis (1 point)

The task, with `code` and an equation:

```text
V(s) = max over a of Q(s, a)
```

## What to write

- `question2()` in `analysis.py`,
  on two lines.

## Run it and watch

```sh
python autograder.py -q q2
```

## How it is graded

One test, worth the 1 point.

## Common mistakes

1. One.
2. Two.
"""


def check(text, points=1.0, shares=(1.0,)):
    return writeup.check(writeup.parse(text), "q2", "Bridge crossing analysis", points, shares)


def test_a_good_write_up_parses_into_its_blocks():
    found = writeup.parse(GOOD)
    assert check(GOOD) == []
    assert found.sections == list(writeup.SECTIONS)
    kinds = [b.kind for b in found.blocks]
    assert kinds.count("code") == 2 and "list" in kinds and "numbered" in kinds
    bullet = next(b for b in found.blocks if b.kind == "list")
    assert bullet.lines == ["`question2()` in `analysis.py`, on two lines."]
    assert [c.line for c in found.commands] == ["python autograder.py -q q2"]


@pytest.mark.parametrize(
    "change, problem",
    [
        (("(1 point)", "(2 points)"), "line 1 says 2 points, question.json gives 1"),
        (("# q2: Bridge", "# q3: Bridge"), "line 1 names 'q3', but the file is q2's"),
        (("crossing analysis", "crossing"), "line 1 gives the title 'Bridge crossing'"),
        (("worth the 1 point", "worth 3 points"), "line 22 states 3 points"),
        (("## Common mistakes", "## Pitfalls"), "no section '## Common mistakes'"),
        (("The task,", "| a | table |\n\nThe task,"), "a table, which write-ups do not use"),
        (("- `question2()`", "  - `question2()`"), "a nested list"),
    ],
)
def test_a_write_up_that_disagrees_with_the_data_is_refused(change, problem):
    text = GOOD.replace(*change)
    problems = check(text)
    if problem is None:
        assert problems == []
    else:
        assert any(problem in p for p in problems), problems


def test_a_share_of_the_points_may_be_stated():
    text = GOOD.replace("worth the 1 point", "worth 0.5 points of the 1")
    assert check(text, shares=(0.5, 0.5)) == []
    assert check(text) != []


def test_rendering_escapes_and_keeps_the_picture_command():
    text = GOOD.replace("The task,", "The task <script>alert(1)</script> `<b>`,")
    text += "\n```picture\npython -m environments.gridworld --save a.png\nA <caption>.\n```\n"
    found = writeup.parse(text)
    page = writeup.to_html(found)
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "<code>&lt;b&gt;</code>" in page
    assert "python -m environments.gridworld --save a.png" in page
    assert "A &lt;caption&gt;." in page
    drawn = writeup.to_html(found, picture=lambda command: ["data:image/png;base64,AAAA"])
    assert "<img src='data:image/png;base64,AAAA' alt='A &lt;caption&gt;.'>" in drawn
    markdown = writeup.to_markdown(found, picture=lambda command: ["pictures/q2-1.png"])
    assert "![A <caption>.](pictures/q2-1.png)" in markdown
    again = writeup.parse(writeup.to_markdown(found))
    assert (again.qid, again.title, again.points) == (found.qid, found.title, found.points)
    assert again.sections == found.sections
    assert [c.line for c in again.commands] == [c.line for c in found.commands]


def test_about_prints_the_write_up_without_loading_numpy(cli):
    result = cli("--about", "q6")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("q6: Q-learning (6 points)\n=====")
    assert "    sample   = r + gamma * max over legal a' of Q(s', a')" in result.stdout
    assert "Common mistakes\n---------------" in result.stdout
    assert "```" not in result.stdout
    code = (
        "import sys, autograder.cli as c; c.main(['--about', 'q1']); "
        "print(sorted(m for m in ('numpy', 'matplotlib', 'pymunk') if m in sys.modules))"
    )
    import subprocess
    import sys

    light = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert light.stdout.rstrip().endswith("[]"), light.stdout[-200:]


def test_about_an_unknown_question_says_which_exist(cli):
    result = cli("--about", "q99")
    assert result.returncode == 2
    assert "no question 'q99'; the questions: q1 q2 q3" in result.stderr


def test_the_html_report_shows_the_write_up_folded(cli, tmp_path):
    page = tmp_path / "report.html"
    result = cli("-q", "q2", "--no-pictures", "--html", page)
    assert result.returncode == 1  # the stub's answer is wrong
    text = page.read_text(encoding="utf-8")
    assert "<details class='writeup' id='about-q2'><summary>What q2 asks</summary>" in text
    assert "BridgeGrid is a narrow bridge" in text
    assert "python -m environments.gridworld -a value -i 100 -g BridgeGrid -q" in text


def verify_q2_changed(cli, tmp_path, name, old="", new=""):
    """verify on a copy of q2 whose file ``name`` has ``old`` replaced by ``new`` (or,
    with no ``old``, is removed)."""
    shutil.copytree(os.path.join(TEST_CASES, "q2"), tmp_path / "q2")
    path = tmp_path / "q2" / name
    if old:
        text = path.read_text(encoding="utf-8")
        assert old in text
        path.write_text(text.replace(old, new), encoding="utf-8")
    else:
        path.unlink()
    result = cli("verify", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 2
    return result.stderr


def test_verify_refuses_a_question_without_a_write_up(cli, tmp_path):
    stderr = verify_q2_changed(cli, tmp_path, "README.md")
    assert "README.md: this question has no write-up" in stderr


def test_verify_refuses_points_that_are_not_the_graded_ones(cli, tmp_path):
    stderr = verify_q2_changed(cli, tmp_path, "question.json", '"points": 1', '"points": 2')
    assert "line 1 says 1 points, question.json gives 2" in stderr


def test_verify_refuses_a_command_that_does_not_run(cli, tmp_path):
    command = "python -m environments.gridworld -a value -i 100 -g BridgeGrid -d 0.9 -n 0.2"
    with open(os.path.join(TEST_CASES, "q2", "README.md"), encoding="utf-8") as handle:
        number = 1 + handle.read().splitlines().index(command)
    stderr = verify_q2_changed(
        cli, tmp_path, "README.md", "-g BridgeGrid -d 0.9", "-g BridgeGird -d 0.9"
    )
    assert f"README.md:{number}: the command 'python -m environments.gridworld" in stderr
    assert "BridgeGird" in stderr and "exits with 2" in stderr


def test_smoke_runs_cap_the_long_flags_and_keep_files_out_of_the_project(tmp_path):
    args, accepted = assignment.prepare(
        "python -m environments.crawler --steps 5000 --gif crawl.gif",
        str(tmp_path),
        "REF",
        quick=True,
    )
    assert args[3:] == ["--steps", "200", "--gif", str(tmp_path / "crawl.gif")] + [
        "--agent-dir",
        "REF",
        "--eval-actions",  # the runner's defaults capped too: 100 and 40 actions
        "10",
        "--gif-actions",
        "2",
    ]
    assert accepted == (0,)
    args, accepted = assignment.prepare("python autograder.py -q q1", str(tmp_path), "", True)
    assert args[1] == os.path.join(ROOT, "autograder.py") and "--no-pictures" in args
    assert accepted == (0, 1)
    with pytest.raises(ValueError, match="start with 'python'"):
        assignment.prepare("rm -rf /", str(tmp_path), "", True)
    with pytest.raises(ValueError, match="runs 'python autograder.py' or"):
        assignment.prepare("python -c 'print(1)'", str(tmp_path), "", True)
