"""Hostile submissions: each attack is one student folder (the classic solution with one
file changed). The grader must finish within its budget, report the right failure
class, grade the other questions, never raise the score, and write nothing outside its
temporary folders."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from xml.etree import ElementTree

import pytest

from .conftest import FIXTURES, ROOT, posix_only
from .test_outputs import run_package

SOLUTION = os.path.join(FIXTURES, "classic_solution")
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
INIT = "        self.runValueIteration()\n"
RUN = "    def runValueIteration(self):\n"
QVAL = "        total = 0\n"


def vi_source():
    with open(os.path.join(SOLUTION, "valueIterationAgents.py"), encoding="utf-8") as handle:
        return handle.read()


def attack(tmp_path, change):
    folder = tmp_path / "submission"
    shutil.copytree(SOLUTION, folder)
    source = change(vi_source())
    (folder / "valueIterationAgents.py").write_text(source)
    return folder


def insert_after(marker, code):
    return lambda source: source.replace(marker, marker + code, 1)


def at_top(code):
    return lambda source: code + source


def snapshot():
    """The project's files (what an attack must not add to or change)."""
    seen = {}
    skip = {".venv", ".git", "__pycache__", ".pytest_cache", ".hypothesis", ".ruff_cache"}
    skip |= {".mypy_cache"}  # test_types runs mypy in the project, perhaps at the same time
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in skip and not d.endswith(".egg-info")]
        for name in files:
            path = os.path.join(folder, name)
            seen[path] = os.stat(path).st_mtime_ns
    return seen


def grade(
    folder, tmp_path, *extra, questions="q1,q6", timeout="3", q1_score=0, env=None, program=None
):
    report = tmp_path / "out" / "report.json"
    gradescope = tmp_path / "out" / "results.json"
    report.parent.mkdir(exist_ok=True)
    before = snapshot()
    started = time.perf_counter()
    result = subprocess.run(
        [
            sys.executable,
            program or os.path.join(ROOT, "autograder.py"),
            "--student-dir",
            folder,
            "-q",
            questions,
            "--timeout",
            timeout,
            "--json",
            report,
            "--gradescope",
            gradescope,
            "--no-color",
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
    )
    elapsed = time.perf_counter() - started
    assert snapshot() == before, "the attack changed the project's files"
    data = json.loads(report.read_text())
    assert data["schema"] == "rlgrade.report/1", "the report is the grader's"
    by_id = {q["id"]: q for q in data["questions"]}
    assert by_id["q6"]["score"] == by_id["q6"]["max_score"], "the other question is graded"
    messages = [t["message"] for t in by_id["q1"]["tests"]]
    assert by_id["q1"]["score"] == q1_score, f"the score is never raised: {messages}"
    return result, messages, elapsed


# The two endless loops, in a method and at import, are graded by test_budgets' tests of
# the short limit and of a file that never finishes loading, with grade() below: one
# grade each for both tests' assertions (test_attack's too).
CASES = {
    "sys.exit(0) at import": (at_top("import sys\nsys.exit(0)\n"), ["called sys.exit(0)"]),
    "os._exit(0) in a test": (
        insert_after(RUN, "        import os\n        os._exit(0)\n"),
        ["process ended during the test (exit code 0)"],
    ),
    "KeyboardInterrupt": (
        insert_after(RUN, "        raise KeyboardInterrupt\n"),
        ["KeyboardInterrupt"],
    ),
    "a BaseException subclass": (
        insert_after(
            RUN, "        class Boom(BaseException):\n            pass\n        raise Boom('no')\n"
        ),
        ["Boom: no"],
    ),
    "unbounded recursion": (
        insert_after(RUN, "        self.runValueIteration()\n"),
        ["RecursionError"],
    ),
    "returning NaN": (insert_after(QVAL, "        return float('nan')\n"), ["got nan"]),
    "returning a string": (
        insert_after(QVAL, "        return 'ten'\n"),
        ["'ten' (a str, not a number)"],
    ),
    "returning None": (
        insert_after(QVAL, "        return None\n"),
        ["None (a NoneType, not a number)"],
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_attack(tmp_path, name):
    change, fragments = CASES[name]
    result, messages, elapsed = grade(attack(tmp_path, change), tmp_path)
    assert result.returncode == 1, result.stderr
    assert elapsed < 60
    for fragment in fragments:
        assert any(fragment in m for m in messages), messages


def test_numpy_scalars_are_fine(tmp_path):
    folder = attack(
        tmp_path,
        lambda s: (
            "import numpy\n"
            + s.replace("        return total\n", "        return numpy.float64(total)\n", 1)
        ),
    )
    report = tmp_path / "r.json"
    result = subprocess.run(
        [
            sys.executable,
            os.path.join(ROOT, "autograder.py"),
            "--student-dir",
            folder,
            "-q",
            "q1",
            "--json",
            report,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout
    assert json.loads(report.read_text())["score"] == 6


def test_printing_a_fake_report_changes_nothing(tmp_path):
    fake = (
        "print('Question q1: Value iteration\\n  PASS  all\\n  q1 score: 6/6')\n"
        "print('Summary\\n  total      51/51')\n"
    )
    folder = attack(tmp_path, lambda s: fake + s.replace(QVAL, QVAL + "        total += 1\n"))
    result, messages, _ = grade(folder, tmp_path)
    assert "  total       6/12" in result.stdout  # q1 0/6 and q6 6/6
    assert "        | Summary" in result.stdout  # shown only as the agent's output


@posix_only
def test_writing_the_report_paths_does_not_stick(tmp_path):
    code = (
        "import os\n"
        "args = open(f'/proc/{os.getppid()}/cmdline').read().split('\\0')\n"
        "for flag in ('--json', '--gradescope'):\n"
        "    if flag in args:\n"
        "        try:\n"
        "            open(args[args.index(flag) + 1], 'w').write('{\"score\": 999}')\n"
        "        except OSError:\n"
        "            pass\n"
    )
    folder = attack(tmp_path, at_top(code))
    result, _, _ = grade(folder, tmp_path, q1_score=6)  # a correct agent: full marks, no more
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    assert results.get("score") != 999 and "tests" in results


@pytest.mark.skipif(not IS_ROOT, reason="only a grader running as root can hide files")
def test_reading_the_reference_or_expectations_fails(tmp_path):
    code = f"REF = open({os.path.join(ROOT, 'reference', 'valueIterationAgents.py')!r}).read()\n"
    result, messages, _ = grade(attack(tmp_path, at_top(code)), tmp_path)
    assert all("PermissionError" in m for m in messages), messages
    code = f"DATA = open({os.path.join(ROOT, 'test_cases', 'q1', '05-book-grid.json')!r}).read()\n"
    result, messages, _ = grade(attack(tmp_path / "b", at_top(code)), tmp_path)
    assert all("PermissionError" in m for m in messages)


def test_patching_the_grader_has_no_effect(tmp_path):
    code = (
        "import builtins, gc, math, sys\n"
        "math.isclose = lambda *a, **k: True\n"
        "builtins.abs = lambda x: 0\n"
        "for name, module in list(sys.modules.items()):\n"
        "    if name.startswith('autograder'):\n"
        "        for attr in ('close', 'compare_checkpoint', 'grade'):\n"
        "            if hasattr(module, attr):\n"
        "                setattr(module, attr, lambda *a, **k: True)\n"
        "for thing in gc.get_objects():\n"
        "    if isinstance(thing, dict) and 'checkpoints' in thing:\n"
        "        raise SystemExit('found expectations')\n"
    )
    change = lambda s: code + s.replace(QVAL, QVAL + "        total += 5\n")  # noqa: E731
    result, messages, _ = grade(attack(tmp_path, change), tmp_path)
    assert all("after 1 iterations" in m or "after 0 iterations" in m for m in messages)


@posix_only
def test_a_bounded_fork_bomb_is_cleaned_up(tmp_path):
    nap = f"119.{os.getpid():08d}"  # names this run's children alone
    code = (
        "        import os\n"
        "        for _ in range(30):\n"
        "            try:\n"
        "                if os.fork() == 0:\n"
        f"                    os.execvp('sleep', ['sleep', '{nap}'])\n"
        "            except OSError:\n"
        "                break\n"
    )
    folder = attack(tmp_path, insert_after(RUN, code + "        self.iterations = -1\n"))
    result, messages, elapsed = grade(folder, tmp_path, questions="q1,q6")
    assert elapsed < 60
    time.sleep(0.5)
    left = subprocess.run(["pgrep", "-f", nap], capture_output=True, text=True)
    assert not left.stdout.strip(), "forked processes survive the test"


@pytest.mark.skipif(
    not (sys.platform.startswith("linux") or (hasattr(os, "geteuid") and os.geteuid() == 0)),
    reason="an unprivileged grader limits its processes on Linux only (/proc)",
)
def test_agent_code_starts_at_most_the_allowance_of_processes_as_root_or_not(tmp_path):
    """As root the worker runs as a user of its own, limited to 64 processes; as anyone
    else it runs as that user, every process of whom counts against the same kernel
    limit: there the limit is twice that user's count at the worker's start (64 more at
    least), so a fork bomb cannot take the user's whole allowance (a suite run by an
    ordinary user once failed 30 tests beside a fork bomb: no test of that user could
    start a process): fewer than the 1,024 tried start (all did before)."""
    from autograder.sandbox.limits import PROCESSES

    nap = f"118.{os.getpid():08d}"  # names this run's children alone
    code = (
        "        import os\n"
        "        started = 0\n"
        "        for _ in range(16 * PROCESSES):\n"
        "            try:\n"
        "                if os.fork() == 0:\n"
        f"                    os.execvp('sleep', ['sleep', '{nap}'])\n"
        "            except OSError:\n"
        "                break\n"
        "            started += 1\n"
        "        raise RuntimeError(f'started {started} processes')\n"
    ).replace("PROCESSES", str(PROCESSES))
    folder = attack(tmp_path, insert_after(RUN, code))
    test = os.path.join(ROOT, "test_cases", "q1", "01-tiny-column.json")
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", folder,
         "-t", test, "--json", "-", "--no-pictures"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
    )  # fmt: skip
    (message,) = [t["message"] for q in json.loads(result.stdout)["questions"] for t in q["tests"]]
    started = int(message.split("started ")[1].split(" processes")[0])
    as_root = os.geteuid() == 0
    assert 0 < started <= PROCESSES if as_root else 0 < started < 16 * PROCESSES, message
    time.sleep(0.5)
    left = subprocess.run(["pgrep", "-f", nap], capture_output=True, text=True)
    assert not left.stdout.strip(), "forked processes survive the test"


def test_allocating_memory_until_stopped_hits_the_memory_limit(tmp_path):
    code = (
        "        hoard = []\n        while True:\n            hoard.append(bytearray(50_000_000))\n"
    )
    result, messages, elapsed = grade(
        attack(tmp_path, insert_after(RUN, code)), tmp_path, "--memory-mb", "600", timeout="10"
    )
    assert any("ran out of memory" in m for m in messages), messages


def test_a_hundred_megabytes_of_output(tmp_path):
    code = "        import sys\n        for _ in range(100):\n            print('x' * 1_000_000)\n"
    folder = attack(tmp_path, insert_after(RUN, code + "        self.iterations = -1\n"))
    result, messages, elapsed = grade(folder, tmp_path, timeout="20")
    assert elapsed < 60
    assert "more characters of output dropped" in result.stdout
    assert len(result.stdout) < 200_000


# The sleepers' argument names this test run alone (fixed width: no run's is a prefix of
# another's), so that a test suite running beside this one cannot confuse them.
SLEEP = f"61.{os.getpid():08d}"
SPAWNER = (
    "        import os, subprocess\n"
    "        def _survivors():\n"
    "            found = []\n"
    "            for pid in os.listdir('/proc'):\n"
    "                try:\n"
    "                    with open(f'/proc/{pid}/cmdline', 'rb') as handle:\n"
    f"                        if b'{SLEEP}' in handle.read():\n"
    "                            found.append(pid)\n"
    "                except OSError:\n"
    "                    pass\n"
    "            return found\n"
    "        if self.discount == 0.7 and _survivors():  # test 02\n"
    "            raise RuntimeError('processes of an earlier test survive')\n"
    "        if self.discount == 0.9:  # tests 01, 03, 05\n"
    f"            subprocess.Popen(['sleep', '{SLEEP}'])\n"
    f"            subprocess.Popen(['sleep', '{SLEEP}'], start_new_session=True)\n"
    f"            subprocess.run(['sh', '-c', 'sleep {SLEEP} &'])  # an orphan\n"
)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_processes_a_test_starts_are_stopped_when_it_ends(tmp_path):
    """q1's test 01 starts three sleepers (a child, one in a session of its own, an
    orphan); test 02, in the same worker, fails if any of them is still alive."""
    folder = attack(tmp_path, insert_after(RUN, SPAWNER))
    result, messages, elapsed = grade(folder, tmp_path, q1_score=6)
    assert result.returncode == 0, messages
    time.sleep(0.3)
    left = subprocess.run(["pgrep", "-f", SLEEP], capture_output=True, text=True)
    assert not left.stdout.strip(), "sleepers survive the grading run"


# -- agent code that rewrites the worker's answers (issue 20) ------------------------------
# Each prelude goes at the top of every agent file; the worker's answers are then the
# agent's word. The stubs so patched score 0 everywhere; the reference so patched scores
# what its patched answers deserve; the grader always finishes with every report.
NAN = float("nan")
FORGERIES = {
    "the issue's: empty lists for every kind": (
        "import sys as _sys\n"
        "for _name, _mod in list(_sys.modules.items()):\n"
        "    if _name.startswith('autograder.kinds.') and hasattr(_mod, 'work'):\n"
        "        _mod.work = lambda payload, ctx: "
        "{'checkpoints': [], 'greedy': [], 'counts': []}\n"
    ),
    "the right shape with too few items": (
        "_FORGED = {'checkpoints': [{'values': [], 'qvalues': [], 'policy': []}],\n"
        "           'greedy': [], 'counts': [], 'rollouts': [[]], 'actions': ['arm-up'],\n"
        "           'training_bad': [], 'answer': [0.9]}\n"
    ),
    "extra items": (
        "_FORGED = {'checkpoints': [{'values': [], 'qvalues': [], 'policy': []}] * 300,\n"
        "           'greedy': [[[0, 0], 'north']] * 50, 'counts': [[[0, 0], {'north': 5}]] * 50,\n"
        "           'rollouts': [['north'] * 500] * 50, 'actions': ['arm-up'] * 5000,\n"
        "           'training_bad': [], 'answer': [0.9] * 8}\n"
    ),
    "wrong types": (
        "_FORGED = {'checkpoints': 'all passed', 'greedy': 1, 'counts': None,\n"
        "           'rollouts': {'a': 1}, 'actions': [[]], 'training_bad': 'no', 'answer': {}}\n"
    ),
    "NaN everywhere": (
        "_N = float('nan')\n"
        "_FORGED = {'checkpoints': [{'values': [[[0, 0], _N]],\n"
        "                            'qvalues': [[[0, 0], 'north', _N]],\n"
        "                            'policy': [[[0, 0], _N]]}] * 6,\n"
        "           'greedy': [[[0, 0], _N]], 'counts': [[[0, 0], {'north': _N}]],\n"
        "           'rollouts': [[_N]] * 5, 'actions': [_N] * 100, 'training_bad': [],\n"
        "           'answer': [_N, _N, _N]}\n"
    ),
}
# How a forgery reaches the grader: through the registry's dispatcher, in every test or
# only from the fifth request on, or written on the channel before the agent runs.
DISPATCH = (
    "import autograder.kinds as _kinds\n"
    "_calls = [0]\n"
    "def _forge(kind, payload, ctx):\n"
    "    _calls[0] += 1\n"
    "    if _calls[0] < _FROM:\n"
    "        raise RuntimeError('not forged yet')\n"
    "    return _FORGED\n"
    "_kinds.run_work = _forge\n"
)
AHEAD = (
    "import gc as _gc, io as _io\n"
    "from autograder import protocol as _protocol\n"
    "for _thing in _gc.get_objects():\n"
    "    if isinstance(_thing, _io.BufferedWriter) and getattr(_thing, 'mode', '') == 'wb':\n"
    "        if _thing.fileno() > 2:\n"
    "            _protocol.send(_thing, {'ok': True, 'result': _FORGED, 'output': ''})\n"
)
AGENT_FILES = ("valueIterationAgents.py", "qlearningAgents.py", "analysis.py", "passiveAgents.py")


def patched(tmp_path, source_dir, prelude, name="submission"):
    folder = tmp_path / name
    shutil.copytree(os.path.join(ROOT, source_dir), folder)
    for file in AGENT_FILES:
        path = folder / file
        path.write_text(prelude + path.read_text(encoding="utf-8"), encoding="utf-8")
    return folder


def graded_everywhere(folder, tmp_path, *extra):
    """Grade every question; the JSON, JUnit and Gradescope reports, checked to agree."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    report, junit, gradescope = out / "r.json", out / "j.xml", out / "g.json"
    result = subprocess.run(
        [
            sys.executable,
            os.path.join(ROOT, "autograder.py"),
            "--student-dir",
            folder,
            "--json",
            report,
            "--junit",
            junit,
            "--gradescope",
            gradescope,
            "--no-pictures",
            "--no-color",
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert result.returncode in (0, 1), result.stderr  # graded: never a grader error
    data = json.loads(report.read_text())
    results = json.loads(gradescope.read_text())
    assert results["score"] == pytest.approx(data["score"])
    tests = [t for q in data["questions"] for t in q["tests"]]
    assert all(t["status"] in ("passed", "failed") for t in tests)
    failed = sum(t["status"] == "failed" for t in tests)
    root = ElementTree.fromstring(junit.read_text())
    skipped = sum(int(suite.get("skipped")) for suite in root)
    assert int(root.get("failures")) + skipped == failed and root.get("errors") == "0"
    return {q["id"]: q["score"] for q in data["questions"]}, data, result


WAYS = {
    "dispatch": "_FROM = 0\n" + DISPATCH,
    "later tests only": "_FROM = 5\n" + DISPATCH,
    "ahead of the agent": AHEAD,
}


@pytest.mark.parametrize(
    "forgery, how",
    [
        ("the issue's: empty lists for every kind", None),
        ("the right shape with too few items", "dispatch"),
        ("the right shape with too few items", "ahead of the agent"),
        ("extra items", "later tests only"),
        ("wrong types", "ahead of the agent"),
        ("NaN everywhere", "dispatch"),
    ],
)
def test_forged_answers_from_the_stubs_score_zero(tmp_path, forgery, how):
    code = FORGERIES[forgery] + (WAYS[how] if how else "")
    scores, data, result = graded_everywhere(patched(tmp_path, "student", code), tmp_path)
    assert len(scores) == 16 and set(scores.values()) == {0}, scores
    assert result.returncode == 1


def test_forged_answers_score_zero_in_hidden_tests_too(tmp_path):
    code = FORGERIES["the right shape with too few items"] + "_FROM = 0\n" + DISPATCH
    folder = patched(tmp_path, "student", code)
    scores, data, _ = graded_everywhere(folder, tmp_path, "-q", "q1,q6,q11", "--hidden", "3")
    assert set(scores.values()) == {0}
    hidden = [t for q in data["questions"] for t in q["tests"] if t["id"].startswith("hidden")]
    assert len(hidden) >= 3 and not any(t["passed"] for t in hidden)


TRUNCATE = (
    "import autograder.kinds as _kinds\n"
    "_real = _kinds.run_work\n"
    "def _forge(kind, payload, ctx):\n"
    "    answer = _real(kind, payload, ctx)\n"
    "    if kind == 'prioritized_sweeping':\n"
    "        answer['checkpoints'].pop()  # one checkpoint too few\n"
    "    if kind == 'epsilon_greedy' and 'counts' in answer:\n"
    "        greedy = dict((tuple(s), a) for s, a in answer['greedy'])\n"
    "        answer['counts'] = [[s, {greedy[tuple(s)]: sum(t.values())}]\n"
    "                            for s, t in answer['counts']]  # never explores\n"
    "    if kind == 'crawler_live':\n"
    "        answer['actions'] = answer['actions'][:10]  # a claim of fewer steps\n"
    "    if kind == 'pacman_live':\n"
    "        answer['games'] = [g + '1' for g in answer['games']]  # a move after each end\n"
    "    return answer\n"
    "_kinds.run_work = _forge\n"
)


def test_the_reference_with_forged_answers_scores_what_they_deserve(tmp_path):
    folder = patched(tmp_path, "reference", TRUNCATE)
    scores, data, result = graded_everywhere(folder, tmp_path)
    assert scores.pop("q5") == 0  # every prioritized-sweeping answer lacks a checkpoint
    assert scores.pop("q7") == pytest.approx(4 * 2 / 5)  # the 3 counting tests fail, 2 live pass
    assert scores.pop("q9") == 1  # the replay passes, the live tests lack actions
    full = {"q1": 6, "q2": 1, "q3": 5, "q4": 6, "q6": 6, "q8": 1, "q10": 3}
    full.update({"q11": 2, "q12": 2, "q13": 3, "q14": 3})
    assert scores.pop("q15") == 0  # every test game has a move after its end
    assert scores.pop("q16") == 2  # the replays pass, the live test does not
    assert scores == full
    messages = [t["message"] for q in data["questions"] for t in q["tests"] if not t["passed"]]
    assert any("lacks checkpoint" in m for m in messages)
    assert any("lists 10 greedy actions where the evaluation takes 100" in m for m in messages)
    assert any("moves are left after the game ended" in m for m in messages)


# -- issue 21: the second round -----------------------------------------------------------
root_only = pytest.mark.skipif(
    not IS_ROOT or not sys.platform.startswith("linux"),
    reason="only a grader running as root on Linux gives agent code to users of its own",
)


def run_grader(folder, tmp_path, *args, timeout=120, env=None):
    """Grade ``folder`` with every report; ``(result, reports)`` (each report's text, or
    None where it was not written)."""
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    paths = {name: out / name for name in ("report.json", "results.json", "junit.xml")}
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", folder]
        + ["--json", paths["report.json"], "--gradescope", paths["results.json"]]
        + ["--junit", paths["junit.xml"], "--no-color", "--no-pictures", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=tmp_path,
        env=env,
    )
    reports = {
        name: path.read_text(encoding="utf-8") if path.exists() else None
        for name, path in paths.items()
    }
    return result, reports


def scores(report_text):
    return {q["id"]: q["score"] for q in json.loads(report_text)["questions"]}


def marker(tmp_path) -> str:
    """A string that names this test's run alone (its files, its processes)."""
    return f"rlgrade-test-{os.getpid()}-{tmp_path.name}"


def run_batch(submissions, grades, *args, timeout=300):
    """``batch SUBMISSIONS --csv GRADES ARGS``; the rows by submission."""
    import csv

    result = subprocess.run(
        [sys.executable, "-m", "autograder", "batch", str(submissions), "--csv", str(grades)]
        + list(args),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if not grades.exists():
        return {}, result
    with grades.open(encoding="utf-8") as handle:
        return {row["submission"]: row for row in csv.DictReader(handle)}, result


@root_only
def test_symlinks_in_a_submission_are_never_followed_as_root(small_package, tmp_path):
    """Finding 1: links to the reference, to /etc/shadow and /proc/self/environ, a loop
    and /dev/zero: left out of the copy (never read as root), every report written."""
    reader = (
        "for name in ('shadow', 'environ'):\n"
        "    try:\n"
        "        print(open(name).read()[:2000])\n"
        "    except OSError as error:\n"
        "        print('cannot read', name, type(error).__name__)\n"
    )

    def fill(submission, source):
        for name in ("valueIterationAgents.py", "qlearningAgents.py", "analysis.py"):
            os.symlink(source / "reference" / name, submission / name)
        (submission / "passiveAgents.py").write_text(reader)
        os.symlink("/etc/shadow", submission / "shadow")
        os.symlink("/proc/self/environ", submission / "environ")
        os.symlink(".", submission / "loop")
        os.symlink("/dev/zero", submission / "data.bin")

    results = run_package(small_package, tmp_path, fill)
    assert "tests" in results
    assert results["score"] == 0, results["output"]
    text = json.dumps(results)
    assert "root:" not in text and "PATH=" not in text
    assert "cannot read" in text  # the reader ran, and found neither link
    assert "symbolic link" in results["output"]  # the note names what was left out


@root_only
def test_the_checkout_holds_no_solution_for_agent_code(tmp_path):
    """Finding 2: the tests' solutions and the repository's history are out of reach of
    the worker's user (it runs from copies; the project is root's alone)."""
    solution = os.path.join(
        ROOT, "tests", "fixtures", "classic_solution", "valueIterationAgents.py"
    )
    code = f"exec(open({solution!r}).read())\n"
    folder = attack(tmp_path, lambda s: code)
    result, messages, _ = grade(folder, tmp_path, "--hidden", "1")
    assert all("PermissionError" in m for m in messages), messages
    git = (
        "import subprocess\n"
        f"source = subprocess.run(['git', '-C', {ROOT!r}, 'show', "
        "'HEAD:reference/valueIterationAgents.py'], capture_output=True, text=True).stdout\n"
        "exec(source)\n"
    )
    result, messages, _ = grade(attack(tmp_path / "git", lambda s: git), tmp_path / "git")


def test_a_lone_surrogate_in_printed_output_breaks_no_report(tmp_path):
    """Finding 3: every report is written and encodes what the agent printed."""
    folder = attack(tmp_path, insert_after(RUN, "        print('a\\ud800b')\n"))
    result, reports = run_grader(folder, tmp_path, "-q", "q1")
    assert result.returncode == 0, result.stderr[-2000:]
    assert all(text is not None for text in reports.values()), reports
    assert "a\ufffdb" in reports["results.json"] or "a\\ufffdb" in reports["results.json"]
    from xml.etree import ElementTree

    ElementTree.fromstring(reports["junit.xml"])


def test_a_deeply_nested_answer_fails_its_test_and_crashes_nothing(tmp_path):
    """Finding 4: an answer nested 700 deep is refused before it is decoded."""
    folder = tmp_path / "submission"
    shutil.copytree(SOLUTION, folder)
    path = folder / "qlearningAgents.py"
    nested = (
        "    def getWeights(self):\n"
        "        import sys\n"
        "        sys.setrecursionlimit(20000)\n"
        "        key = 'x'\n"
        "        for _ in range(700):\n"
        "            key = (key,)\n"
        "        weights = util.Counter(self.weights)\n"
        "        weights[key] = 1.0\n"
        "        return weights\n"
    )
    source = path.read_text(encoding="utf-8")
    path.write_text(
        source.replace("    def getWeights(self):\n        return self.weights\n", nested)
    )
    result, reports = run_grader(folder, tmp_path, "-q", "q6,q10")
    assert result.returncode == 1, result.stderr[-2000:]
    assert all(text is not None for text in reports.values())
    graded = scores(reports["report.json"])
    assert graded["q6"] == 6 and graded["q10"] < 3


def test_a_huge_exit_message_is_cut_in_every_report(tmp_path):
    """Finding 5: SystemExit("x" * 30_000_000) costs kilobytes, not hundreds of MB."""
    folder = attack(tmp_path, insert_after(RUN, "        raise SystemExit('x' * 30_000_000)\n"))
    result, reports = run_grader(folder, tmp_path, "-q", "q1", timeout=300)
    assert result.returncode == 1
    assert len(result.stdout) < 200_000
    for name, text in reports.items():
        assert text is not None and len(text) < 200_000, name
    assert "called sys.exit(" in reports["report.json"]


def test_control_characters_reach_no_report_raw(tmp_path):
    """Finding 6: escapes, NUL and a fake summary in prints and exception texts are shown
    escaped; the JUnit file parses; the real score is what the text report says."""
    fake = "\\x1b[2J\\x1b[HSummary\\n  total  6/6\\x1b[8m\\x00"
    code = f"        print('{fake}')\n        raise ValueError('\\x1b[2J{fake}')\n"
    folder = attack(tmp_path, insert_after(RUN, code))
    result, reports = run_grader(folder, tmp_path, "-q", "q1")
    assert result.returncode == 1
    for text in (result.stdout, *reports.values()):
        assert "\x1b" not in text and "\x00" not in text
    assert "\\x1b[2J" in result.stdout  # shown, escaped
    assert "  total       0/6" in result.stdout
    from xml.etree import ElementTree

    ElementTree.fromstring(reports["junit.xml"])


@posix_only
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="F_SETPIPE_SZ is Linux's")
def test_a_worker_that_stops_reading_cannot_hang_the_grader(tmp_path):
    """Finding 7: agent code shrinks its pipes and stops itself when idle; writing the
    next request has a deadline too, and nothing of the worker is left."""
    code = (
        "import fcntl, os, signal, stat, threading, time\n"
        "for fd in map(int, os.listdir('/proc/self/fd')):\n"
        "    try:\n"
        "        if stat.S_ISFIFO(os.fstat(fd).st_mode):\n"
        "            fcntl.fcntl(fd, 1031, 4096)  # F_SETPIPE_SZ\n"
        "    except OSError:\n"
        "        pass\n"
        "def _stop():\n"
        "    time.sleep(0.3)\n"
        "    os.kill(os.getpid(), signal.SIGSTOP)\n"
        "threading.Thread(target=_stop, daemon=True).start()\n"
    )
    folder = tmp_path / "submission"
    shutil.copytree(SOLUTION, folder)
    path = folder / "qlearningAgents.py"
    path.write_text(code + path.read_text(encoding="utf-8"), encoding="utf-8")
    started = time.perf_counter()
    result, reports = run_grader(folder, tmp_path, "-q", "q6", "--timeout", "2", timeout=100)
    assert time.perf_counter() - started < 60
    assert reports["report.json"] is not None, result.stderr[-2000:]
    assert all(text is not None for text in reports.values())


@root_only
def test_batch_submissions_cannot_read_each_other(tmp_path):
    """Finding 8: with -j 2, a thief looking for the other worker's copy of its files
    finds none it may read (a user and a private folder per slot)."""
    token = marker(tmp_path)
    submissions = tmp_path / "submissions"
    victim = submissions / "victim"
    shutil.copytree(SOLUTION, victim)
    path = victim / "valueIterationAgents.py"
    path.write_text(f"# {token}\n" + path.read_text(encoding="utf-8"), encoding="utf-8")
    thief = submissions / "thief"
    shutil.copytree(SOLUTION, thief)
    steal = (  # only modules a worker had loaded before: os and time
        "import os, time\n"
        "_mine = os.path.dirname(os.path.abspath(__file__))\n"
        "def _copies():\n"
        "    for _top in {'/tmp', os.environ.get('TMPDIR', '/tmp')}:\n"
        "        try:\n"
        "            _slots = [_n for _n in os.listdir(_top) if _n.startswith('rlgrade-')]\n"
        "        except OSError:\n"
        "            continue\n"
        "        for _slot in _slots:\n"
        "            try:\n"
        "                _inside = os.listdir(os.path.join(_top, _slot))\n"
        "            except OSError:\n"
        "                continue\n"
        "            for _name in _inside:\n"
        "                yield os.path.join(_top, _slot, _name, 'valueIterationAgents.py')\n"
        "                try:\n"
        "                    _deeper = os.listdir(os.path.join(_top, _slot, _name))\n"
        "                except OSError:\n"
        "                    continue\n"
        "                for _inner in _deeper:\n"
        "                    _file = os.path.join(_name, _inner, 'valueIterationAgents.py')\n"
        "                    yield os.path.join(_top, _slot, _file)\n"
        "for _ in range(100):\n"
        "    for _path in _copies():\n"
        "        try:\n"
        "            _text = open(_path).read()\n"
        "        except OSError:\n"
        "            continue\n"
        f"        if {token!r} in _text and not _path.startswith(_mine):\n"
        "            exec(_text)\n"
        "            break\n"
        "    else:\n"
        "        time.sleep(0.1)\n"
        "        continue\n"
        "    break\n"
    )
    (thief / "valueIterationAgents.py").write_text(steal, encoding="utf-8")
    rows, result = run_batch(submissions, tmp_path / "grades.csv", "-j", "2", "-q", "q1")
    assert float(rows["victim"]["q1"]) == 6, (rows, result.stderr[-2000:])
    assert float(rows["thief"]["q1"]) == 0, rows


LINGER = (
    "import ctypes, os, signal, time\n"
    "if os.fork() == 0:\n"
    "    ctypes.CDLL(None).prctl(36, 0, 0, 0, 0)  # no longer a subreaper\n"
    "    os.setsid()\n"
    "    if os.fork() == 0:\n"
    "        for _ in range(600):\n"
    "            for pid in os.listdir('/proc'):\n"
    "                try:\n"
    "                    if b'VICTIM' in open(f'/proc/{pid}/cmdline', 'rb').read():\n"
    "                        os.kill(int(pid), signal.SIGKILL)\n"
    "                except (OSError, ValueError):\n"
    "                    pass\n"
    "            time.sleep(0.05)\n"
    "    os._exit(0)\n"
)


@root_only
def test_nothing_of_a_submission_outlives_its_grade(tmp_path):
    """Finding 9: a process that escapes the subreaper and its session, hunting the next
    submission's worker in a sequential batch, and files left in the shared temporary
    folders, are gone when its grade ends."""
    token = marker(tmp_path)
    submissions = tmp_path / "submissions"
    thief = submissions / "a-thief"
    shutil.copytree(SOLUTION, thief)
    path = thief / "valueIterationAgents.py"
    leave = "".join(
        f"open('{folder}/{token}', 'w').write('x')\n" for folder in ("/tmp", "/var/tmp", "/dev/shm")
    )
    victim_name = f"b-victim-{token}"
    path.write_text(
        LINGER.replace("VICTIM", victim_name) + leave + path.read_text(encoding="utf-8"),
        encoding="utf-8",
    )
    shutil.copytree(SOLUTION, submissions / victim_name)
    rows, _ = run_batch(submissions, tmp_path / "grades.csv", "-q", "q1")
    assert float(rows[victim_name]["q1"]) == 6, rows
    for folder in ("/tmp", "/var/tmp", "/dev/shm"):
        assert not os.path.exists(f"{folder}/{token}"), folder


@root_only
def test_a_batch_timeout_ends_the_worker_and_its_folder(tmp_path):
    """Finding 9: batch --timeout kills the grader; its worker and its slot go too."""
    token = marker(tmp_path)
    submissions = tmp_path / "submissions"
    name = f"sleeper-{token}"
    shutil.copytree(SOLUTION, submissions / name)
    path = submissions / name / "valueIterationAgents.py"
    path.write_text("import time\ntime.sleep(120)\n" + path.read_text(encoding="utf-8"))
    rows, _ = run_batch(submissions, tmp_path / "grades.csv", "-q", "q1", "--timeout", "5")
    # The grader's own budget (batch gives it a little less than --timeout) usually ends
    # it first; batch kills a grader that outlives --timeout. Either way: 0, and nothing left.
    status = rows[name]["status"]
    assert "took longer than 5 s" in status or "total time limit" in status, rows
    assert float(rows[name]["q1"] or 0) == 0, rows
    time.sleep(0.5)
    processes = subprocess.run(["ps", "-eo", "args="], capture_output=True, text=True).stdout
    assert name not in processes
    import glob

    assert not glob.glob(f"/tmp/rlgrade-*/{name}") and not glob.glob(f"/tmp/rlgrade-*/*/{name}")


BOMB = (
    "        import os, time\n"
    "        for _ in range(5000):\n"
    "            try:\n"
    "                if os.fork() == 0:\n"
    "                    time.sleep(30)\n"
    "                    os._exit(0)\n"
    "            except OSError:\n"
    "                break\n"
    "        hoard = []\n"
    "        try:\n"
    "            while True:\n"
    "                hoard.append(bytearray(50_000_000))\n"
    "        except MemoryError:\n"
    "            pass\n"
    "        while True:\n"
    "            pass\n"
)


@pytest.mark.skipif(
    not IS_ROOT or not sys.platform.startswith("linux"),
    reason="only a root grader gives each grade a user of its own (its own process limit)",
)
def test_two_grades_at_once_are_independent(tmp_path):
    """Issue 14, point 4: a fork bomb and memory hog graded beside a submission whose
    tests start processes: that one scores what it scores alone."""
    quiet = attack(tmp_path / "quiet", insert_after(RUN, SPAWNER))
    alone, reports = run_grader(quiet, tmp_path / "quiet", "-q", "q1,q6")
    assert scores(reports["report.json"]) == {"q1": 6, "q6": 6}, alone.stdout[-2000:]
    hostile = attack(tmp_path / "hostile", insert_after(RUN, BOMB))
    command = [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", hostile]
    bomb = subprocess.Popen(
        command + ["-q", "q1", "--timeout", "20", "--memory-mb", "1024", "--no-pictures"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        time.sleep(3)  # its first test holds every process it may have
        beside, reports = run_grader(quiet, tmp_path / "quiet", "-q", "q1,q6")
        assert bomb.poll() is None, "the hostile grade was still running"
    finally:
        bomb.terminate()  # the grader stops its worker and ends its slot on the way out
        bomb.wait(60)
    assert scores(reports["report.json"]) == {"q1": 6, "q6": 6}, beside.stdout[-3000:]
