"""What a newcomer meets first: question names in any case, words in the right number,
a skipped question shown once, what agent code printed on request (issue 16)."""

from __future__ import annotations

import json
import os
import xml.etree.ElementTree as ET

import pytest

from .conftest import ROOT, posix_only
from .edited import reference_with


def _solved_with_a_print(folder) -> str:
    """The reference, with a value iteration that prints as it goes."""
    marker = "    def runValueIteration(self):\n"
    added = "        print('sweeping', self.iterations)\n"
    return reference_with(folder, "valueIterationAgents.py", marker, marker + added)


def test_a_question_is_named_in_any_case(cli):
    result = cli("-q", "Q2", "--json", "-")
    assert result.returncode in (0, 1), result.stderr
    assert [q["id"] for q in json.loads(result.stdout)["questions"]] == ["q2"]
    assert "unknown question" in cli("-q", "Q99").stderr


def test_the_list_says_point_for_one_point(cli):
    lines = cli("--list").stdout.splitlines()
    assert any(" 1 point  " in line for line in lines)
    assert not any(" 1 points" in line for line in lines)


def test_verbose_shows_what_agent_code_printed_for_passed_tests(cli, tmp_path):
    folder = _solved_with_a_print(tmp_path / "solved")
    quiet = cli("--student-dir", folder, "-q", "q1")
    assert quiet.returncode == 0, quiet.stdout
    assert "what your code printed" not in quiet.stdout
    for flag in ("-v", "--verbose"):
        loud = cli("--student-dir", folder, "-q", "q1", flag)
        assert loud.returncode == 0
        assert loud.stdout.count("what your code printed:") == 6  # every test of q1
        assert "        | sweeping " in loud.stdout


def test_a_skipped_question_is_shown_once_as_skipped(cli, vi_in_place, tmp_path):
    junit = tmp_path / "r.xml"
    result = cli("--student-dir", vi_in_place, "-q", "q1,q2", "--junit", junit)
    text = result.stdout
    q2 = text[text.index("Question q2") : text.index("q2 score")]
    assert "SKIPPED  it builds on q1, which did not get full marks (1 test not run)" in q2
    assert "FAIL" not in q2 and "PASS" not in q2
    suite = ET.parse(junit).getroot().find("testsuite[@name='q2']")
    assert suite.get("skipped") == "1" and suite.get("failures") == "0"
    assert suite.find("testcase/skipped") is not None and suite.find("testcase/failure") is None


def test_the_crawler_page_s_learning_curve_has_numbered_axes(cli, tmp_path):
    import re

    page = tmp_path / "crawl.html"
    result = cli(
        "--agent-dir",
        os.path.join(ROOT, "reference"),
        "--steps",
        "1000",
        "--gif-actions",
        "5",
        "--html",
        page,
        module="environments.crawler",
    )
    assert result.returncode == 0, result.stderr
    text = page.read_text(encoding="utf-8")
    curve = text[
        text.index("<svg id='curve'") : text.index("</svg>", text.index("<svg id='curve'"))
    ]
    steps = [float(t) for t in re.findall(r"class='x-tick'[^>]*>([-0-9.e]+)<", curve)]
    speeds = [float(t) for t in re.findall(r"class='y-tick'[^>]*>([-0-9.e]+)<", curve)]
    assert steps[0] == 0 and steps[-1] == 1000 and len(steps) >= 3
    assert len(speeds) >= 3 and speeds == sorted(speeds) and 0 in speeds
    assert "training steps" in curve and "<polyline" in curve


def test_axis_ticks_are_round_numbers_covering_the_range():
    from environments.html import nice_ticks

    assert nice_ticks(0, 2000) == [0, 500, 1000, 1500, 2000]
    assert nice_ticks(-0.3, 3.4) == [0, 1, 2, 3]
    assert nice_ticks(0, 0.1) == [0, 0.02, 0.04, 0.06, 0.08, 0.1]
    assert nice_ticks(2, 2) == [2]


def test_the_differ_line_counts_what_the_message_counts_and_starts_where_it_does(cli, vi_in_place):
    import re

    result = cli("--student-dir", vi_in_place, "-q", "q1")
    lines = result.stdout.splitlines()
    checked = 0
    for position, line in enumerate(lines):
        found = re.search(r"V\((\(\d+, \d+\))\): .*\(and (\d+) more differences?\)", line)
        if not found:
            continue
        differ = next(x for x in lines[position:] if " differences, in " in x or "difference," in x)
        count = re.search(r"(\d+) differences?, in (\d+) cells?: (.*)", differ)
        assert int(count.group(1)) == int(found.group(2)) + 1
        assert count.group(3).startswith(found.group(1))
        cells = re.findall(r"\(\d+, \d+\)", count.group(3))
        assert len(cells) == min(int(count.group(2)), 12) and len(set(cells)) == len(cells)
        checked += 1
    assert checked >= 3
    assert "after 1 iterations" not in result.stdout and "after 1 iteration:" in result.stdout


def _approximate_without_the_difference(folder) -> str:
    """An approximate Q-learner whose update forgets to subtract Q(s, a)."""
    line = "difference = target - self.getQValue(state, action)"
    return reference_with(folder, "qlearningAgents.py", line, "difference = target")


def test_an_identity_extractor_failure_keeps_its_diff_and_picture(cli, tmp_path):
    """IdentityExtractor features are (state, action) pairs: keys of mixed types."""
    folder = _approximate_without_the_difference(tmp_path / "approx")
    test = os.path.join(ROOT, "test_cases", "q10", "01-bridge-identity.json")
    for flags in (["--no-pictures"], ["--feedback-dir", str(tmp_path / "fb")]):
        result = cli("--student-dir", folder, "-t", test, *flags, pictures=True)
        assert result.returncode == 1
        assert "no picture" not in result.stdout and "TypeError" not in result.stdout
        assert "expected" in result.stdout and "yours" in result.stdout
        assert "3 differences, in 1 cell: (0, 1)" in result.stdout
    assert os.listdir(tmp_path / "fb")


def test_cells_of_takes_states_and_features_of_any_type():
    from hypothesis import given
    from hypothesis import strategies as st

    from autograder.compare import Mismatch
    from autograder.pictures import cells_of

    atoms = st.one_of(st.integers(-3, 3), st.text(max_size=3), st.booleans(), st.none())
    keys = st.recursive(atoms, lambda inner: st.tuples(inner, inner), max_leaves=4)
    what = st.sampled_from(["value", "qvalue", "policy", "weight", "probability"])

    @given(st.lists(st.tuples(what, keys), max_size=12))
    def check(pairs):
        mismatches = [Mismatch(w, k, None, 0.0, 1.0) for w, k in pairs]
        cells = cells_of(mismatches)
        assert len(cells) == len(set(cells))
        for cell in cells:
            assert isinstance(cell, tuple) and len(cell) == 2
            assert all(type(v) is int for v in cell)
        grid = [k for w, k in pairs if w in ("value", "qvalue", "policy") and k in cells]
        assert cells == list(dict.fromkeys(grid))

    check()


def test_the_readme_maps_the_classic_years_to_our_questions():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as handle:
        readme = handle.read()
    section = readme[readme.index("## Solved files from the classic project") :]
    section = section[: section.index("\n## ", 1)]
    for year in ("2014", "2018", "2019", "2024", "2025"):
        assert year in section
    for name in ("question6()", "question7()", "question8()"):
        assert name in section
    rows = [line for line in section.splitlines() if line.startswith("| q")]
    ids = [row.split("|")[1].strip() for row in rows]
    assert ids[:10] == [f"q{n}" for n in range(1, 11)]
    assert all(row.count("|") == 6 for row in rows)  # a number (or none) for every year


@posix_only
@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_every_output_of_a_grading_run_gets_one_mode(vi_in_place, tmp_path, umask):
    """--html, --json, --junit, --gradescope and the failure picture: one mode, what the
    umask gives a new file (0600 as root, where agent code runs as another user). One
    picture (q1's first failure, drawn by default) is written as every other one is;
    --all-pictures would draw four more at a second of CPU time each."""
    import stat
    import subprocess
    import sys

    outputs = ["r.json", "r.xml", "r.html", "g.json"]
    flags = ["--json", "r.json", "--junit", "r.xml", "--html", "r.html", "--gradescope", "g.json"]
    subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", vi_in_place]
        + ["-q", "q1", "--feedback-dir", "fb", *flags],
        cwd=tmp_path,
        capture_output=True,
        timeout=120,
        preexec_fn=lambda: os.umask(umask),
    )
    pictures = [os.path.join("fb", name) for name in os.listdir(tmp_path / "fb")]
    assert pictures
    modes = {name: stat.S_IMODE(os.stat(tmp_path / name).st_mode) for name in outputs + pictures}
    root = hasattr(os, "geteuid") and os.geteuid() == 0
    wanted = 0o600 if root else 0o666 & ~umask
    assert set(modes.values()) == {wanted}, {k: oct(v) for k, v in modes.items()}


@posix_only
def test_a_root_grader_with_a_strict_umask_still_reads_the_submission(tmp_path):
    """As root the worker runs as another user on a copy of the submission: under umask
    077 that copy's folders must still be readable to it (a correct file scored 0 as
    "file not found")."""
    import subprocess
    import sys

    if not (hasattr(os, "geteuid") and os.geteuid() == 0):
        pytest.skip("the copy for another user is made only by a root grader")
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--no-pictures"]
        + ["--student-dir", os.path.join(ROOT, "reference"), "-q", "q1", "--json", "-"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=lambda: os.umask(0o077),
    )
    report = json.loads(result.stdout)
    assert report["score"] == report["max_score"] == 6, result.stdout
