"""Shared fixtures. Hypothesis: a derandomized profile under CI, a quicker one locally."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    max_examples=60,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=40)
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE", "dev"))

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURES = os.path.join(ROOT, "tests", "fixtures")

# Tests of POSIX machinery (fork, /proc, process groups, bash). The suite has not been run
# on Windows; these at least say why they cannot pass there.
posix_only = pytest.mark.skipif(os.name == "nt", reason="POSIX processes, /proc or bash")


def run_cli(*args, cwd=ROOT, timeout=120, module=None, pictures=False):
    """Run ``python autograder.py ARGS`` (or ``python -m MODULE ARGS``); a CompletedProcess.

    Grading runs draw no failure pictures unless ``pictures`` (they cost time, and only
    the picture tests look at them)."""
    command = [sys.executable]
    command += ["-m", module] if module else [os.path.join(ROOT, "autograder.py")]
    if not module and not pictures and "--no-pictures" not in args:
        args = (*args, "--no-pictures")
    env = dict(os.environ, NO_COLOR="1")
    return subprocess.run(
        command + [str(a) for a in args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def loaded_by_a_grade(student_dir, questions: str, modules) -> tuple[list, object]:
    """Which of ``modules`` a whole grade of ``questions`` imported, run as students run
    it (``autograder.py`` in this process's interpreter), and the grade's exit code."""
    argv = ["autograder.py", "--student-dir", str(student_dir), "-q", questions]
    code = (
        "import json, runpy, sys\n"
        f"sys.argv = {argv!r}\n"
        "try:\n    runpy.run_path('autograder.py', run_name='__main__')\n"
        "except SystemExit as e:\n    code = e.code\n"
        f"print('LOADED', json.dumps([[m for m in {list(modules)!r} if m in sys.modules], code]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    line = next((ln for ln in done.stdout.splitlines() if ln.startswith("LOADED ")), None)
    assert line is not None, done.stdout[-300:] + done.stderr[-300:]
    loaded, exit_code = json.loads(line[len("LOADED ") :])
    return loaded, exit_code


def variant_folder(family: str, name: str, folder, with_reference=()) -> str:
    """A student folder holding one buggy variant (``tests/fixtures/FAMILY/make.py``),
    and copies of the reference files named in ``with_reference``."""
    import shutil

    from .fixtures.variants import variant

    file, source = variant(family, name)
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, file), "w", encoding="utf-8") as handle:
        handle.write(source)
    for other in with_reference:
        shutil.copy(os.path.join(ROOT, "reference", other), folder)
    return str(folder)


@pytest.fixture(scope="session")
def vi_in_place(tmp_path_factory):
    """A value iteration that updates in place: fails most of q1."""
    return variant_folder("vi_buggy", "in_place", tmp_path_factory.mktemp("vi") / "vi_in_place")


@pytest.fixture(scope="session")
def vi_wrong_one_state(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vi") / "vi_wrong_one_state"
    return variant_folder("vi_buggy", "wrong_one_state", folder)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture(scope="session", autouse=True)
def bytecode():
    """The framework's bytecode, written once before the first test. Where
    PYTHONDONTWRITEBYTECODE is set (this machine sets it) Python never writes it, so every
    grader and worker the tests start would compile the modules it imports again; the
    files written are the ones Python would write itself."""
    import compileall

    for folder in ("autograder", "environments"):
        compileall.compile_dir(os.path.join(ROOT, folder), quiet=1)


@pytest.fixture(scope="session")
def reference_vi():
    """The reference ValueIterationAgent class, loaded the way agent code is loaded."""
    from environments.loading import load_agent_module

    return load_agent_module(
        os.path.join(ROOT, "reference"), "valueIterationAgents"
    ).ValueIterationAgent


def _gradescope_package(tmp_path_factory, *args):
    folder = tmp_path_factory.mktemp("gradescope")
    archive = folder / "autograder.zip"
    result = subprocess.run(
        [sys.executable, "-m", "autograder", "gradescope", str(archive), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    return archive


@pytest.fixture(scope="session")
def package(tmp_path_factory):
    """The Gradescope package (``gradescope autograder.zip``), built once."""
    return _gradescope_package(tmp_path_factory)


@pytest.fixture(scope="session")
def small_package(tmp_path_factory):
    """A Gradescope package of q1 and q12 (8 points): value iteration and a passive
    question, neither built on another, so both agent files are loaded whatever they do.
    For submissions that score 0: each grade makes hidden tests of two questions, not
    of all sixteen (5 s of CPU time)."""
    return _gradescope_package(tmp_path_factory, "-q", "q1,q12")


# -- the long tests first -----------------------------------------------------------------
# pytest-xdist's worksteal (what --self-test runs) hands each of N workers a contiguous
# 1/N of the tests, and idle workers later steal from the end of the others' queues. A
# test of a minute at the end of a queue is run last, alone, while the other cores wait;
# so the tests marked ``long`` are spread over the N shares, at the start of each (with
# --dist load, which hands tests out from the front, they come early too).


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "long: a test of tens of seconds; started first, so that no core waits"
    )


def pytest_collection_modifyitems(config, items):
    workers = getattr(config, "workerinput", {}).get("workercount", 1)
    long = [item for item in items if item.get_closest_marker("long")]
    if workers < 2 or not long:
        return
    rest = [item for item in items if not item.get_closest_marker("long")]
    ordered, left = [], len(items)
    for share in range(workers):
        size = left // (workers - share)  # as worksteal splits: the rest over who is left
        left -= size
        mine = long[share::workers]
        ordered += mine
        ordered += rest[: max(0, size - len(mine))]
        del rest[: max(0, size - len(mine))]
    items[:] = ordered + rest


# -- CPU time per test (--cpu-durations=N) --------------------------------------------------
# Wall-clock durations on a shared machine measure the load as much as the test; the CPU
# time of the test's process and of the processes it waited for (graders, workers, pip)
# does not. Under pytest-xdist each worker measures its own tests.


def pytest_addoption(parser):
    parser.addoption(
        "--cpu-durations",
        type=int,
        default=None,
        metavar="N",
        help="list the N tests that used the most CPU time (0: all), and the total",
    )


def _cpu_seconds() -> float:
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    waited = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + waited.ru_utime + waited.ru_stime


def _measuring(config) -> bool:
    return os.name != "nt" and config.getoption("--cpu-durations") is not None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    if _measuring(item.config):
        item.stash[_CPU_MARK] = _cpu_seconds()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if _measuring(item.config) and _CPU_MARK in item.stash:
        now = _cpu_seconds()
        spent, item.stash[_CPU_MARK] = now - item.stash[_CPU_MARK], now
        outcome.get_result().user_properties.append(("cpu_s", spent))


_CPU_MARK = pytest.StashKey[float]()
_CPU_SPENT: dict[str, float] = {}


def pytest_runtest_logreport(report):
    for name, value in report.user_properties:
        if name == "cpu_s":
            _CPU_SPENT[report.nodeid] = _CPU_SPENT.get(report.nodeid, 0.0) + value


def pytest_terminal_summary(terminalreporter, config):
    count = config.getoption("--cpu-durations")
    if count is None or not _CPU_SPENT:
        return
    files: dict[str, float] = {}
    for nodeid, seconds in _CPU_SPENT.items():
        files[nodeid.split("::")[0]] = files.get(nodeid.split("::")[0], 0.0) + seconds
    terminalreporter.write_sep("=", f"CPU time of the tests: {sum(_CPU_SPENT.values()):.1f} s")
    for name, seconds in sorted(files.items(), key=lambda item: -item[1]):
        terminalreporter.write_line(f"{seconds:8.2f}s  {name}")
    terminalreporter.write_sep("-", "the tests that used the most")
    for nodeid, seconds in sorted(_CPU_SPENT.items(), key=lambda item: -item[1])[: count or None]:
        terminalreporter.write_line(f"{seconds:8.2f}s  {nodeid}")
