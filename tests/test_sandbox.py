"""The sandbox package's shape: each side loads only what it uses."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .conftest import ROOT


def modules_after(code: str) -> set[str]:
    """The module names loaded by a fresh isolated interpreter after running ``code``."""
    script = (
        f"import sys; sys.path.insert(0, {ROOT!r})\n{code}\n"
        "print('\\n'.join(sorted(sys.modules)))\n"
    )
    result = subprocess.run(
        [sys.executable, "-I", "-c", script], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return set(result.stdout.split())


def test_the_worker_side_never_loads_the_grader_side():
    loaded = modules_after(
        "from autograder.sandbox import child\n"
        "from autograder import kinds\n"
        "for name in kinds.KINDS:\n    kinds.get(name)\n"
    )
    assert "autograder.sandbox.child" in loaded
    assert not loaded & {"autograder.sandbox.grader", "queue", "autograder.grading"}


def test_the_limits_are_light_enough_for_the_command_line():
    loaded = modules_after(
        "import sys, runpy; sys.argv = ['autograder.py', '--help']\n"
        "try:\n    runpy.run_path('autograder.py', run_name='__main__')\n"
        "except SystemExit:\n    pass\n"
    )
    assert "autograder.sandbox.limits" in loaded
    assert not loaded & {"autograder.sandbox.grader", "autograder.sandbox.isolation", "ctypes"}


def test_the_command_line_shows_the_limits_defaults(cli):
    from autograder.sandbox import limits

    text = " ".join(cli("--help").stdout.split())
    assert f"({limits.MEMORY_MB}; 0: none)" in text
    assert f"({limits.OUTPUT_CHARS})" in text


IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
PROJECT_PARTS = ("autograder", "environments", "reference", "test_cases", "autograder.py")


def test_a_failure_of_the_framework_in_the_worker_is_a_grader_error():
    """Before any agent code runs, an exception in the framework's own code (here: a
    kind the worker does not know) is the grader's fault, never the student's."""
    from autograder.sandbox.grader import Worker

    with Worker(os.path.join(ROOT, "reference")) as worker:
        response = worker.call({"kind": "no_such_kind", "payload": {}}, timeout=60)
    assert not response["ok"]
    assert response["error"]["class"] == "framework"
    assert "KeyError: 'no_such_kind'" in response["error"]["message"]


@pytest.mark.skipif(
    not IS_ROOT or not sys.platform.startswith("linux"),
    reason="only a grader running as root (on Linux) gives the worker to another user",
)
def test_the_reference_gets_full_marks_from_a_folder_only_root_can_enter():
    """The project, and the Python that runs it, in a folder of mode 0700 (a mktemp -d
    folder, root's home): the worker, another user, still has all it needs."""
    folder = tempfile.mkdtemp()  # mode 0700
    try:
        project = os.path.join(folder, "rl")
        os.makedirs(project)
        for part in PROJECT_PARTS:
            source, target = os.path.join(ROOT, part), os.path.join(project, part)
            if os.path.isdir(source):
                shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__"))
            else:
                shutil.copy(source, target)
        # A virtual environment in the same folder that reaches numpy and pymunk but not
        # this checkout (no editable install to fall back on).
        venv = os.path.join(folder, "venv")
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", venv], check=True)
        python = os.path.join(venv, "bin", "python")
        site = subprocess.run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        with open(os.path.join(site, "rlgrade-deps.pth"), "w", encoding="utf-8") as handle:
            handle.write(sysconfig.get_paths()["purelib"] + "\n")
        result = subprocess.run(
            [python, "autograder.py", "--student-dir", "reference", "-q", "q1", "-q", "q6"]
            + ["--json", "-", "--no-pictures"],
            cwd=project,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert result.returncode == 0, result.stderr[-3000:]
        report = json.loads(result.stdout)
        assert report["score"] == report["max_score"] == 12
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.skipif(not IS_ROOT, reason="only a grader running as root gives up root")
def test_agent_code_may_import_any_module_after_the_worker_gives_up_root(tmp_path):
    """Modules nobody imported before the worker became another user still load (from a
    Python under /root, here) and the framework is reached from its copy. A worker loads
    neither numpy nor the physics before something asks for them (the crawler of q9
    imports pymunk after the switch)."""
    folder = tmp_path / "agent"
    shutil.copytree(os.path.join(ROOT, "tests", "fixtures", "classic_solution"), folder)
    path = folder / "valueIterationAgents.py"
    imports = (
        "import sys as _sys\n"
        "print('HEAVY', sorted(m for m in ('numpy', 'pymunk') if m in _sys.modules))\n"
        "import decimal, fractions, xml.dom.minidom, sqlite3, csv, numpy\n"
    )
    path.write_text(imports + path.read_text(encoding="utf-8"), encoding="utf-8")
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", str(folder)]
        + ["-q", "q1,q9", "--json", "-", "--no-pictures"]
        + ["--gradescope", str(tmp_path / "results.json")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout[-3000:]
    report = json.loads(result.stdout)
    assert report["score"] == 9
    outputs = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))["tests"]
    assert "HEAVY []" in outputs[0]["output"]


@given(st.text(alphabet=st.characters(codec=None, exclude_categories=())))
def test_printable_text_hides_nothing_and_encodes(text):
    from autograder.display import printable

    shown = printable(text)
    shown.encode("utf-8")  # lone surrogates are gone
    assert not any(
        ord(c) < 32 and c not in "\n\t" or 0x7F <= ord(c) <= 0x9F or 0x202A <= ord(c) <= 0x202E
        for c in shown
    )
    if text.isprintable() and text.isascii():
        assert shown == text


def test_answers_are_bounded_before_anything_reads_them():
    from autograder.sandbox.grader import ANSWER_DEPTH, answer_bounds

    deep = "x"
    for _ in range(ANSWER_DEPTH + 5):
        deep = [deep]
    with pytest.raises(ValueError, match="nested deeper"):
        answer_bounds({"ok": True, "result": deep}, 100)
    answer = answer_bounds(
        {"ok": True, "output": "o" * 5000 + "\ud800", "result": {"k\ud800": ["v" * 20_000]}}, 100
    )
    assert answer["output"].startswith("o" * 1100) and len(answer["output"]) < 1200
    assert answer["result"] == {"k\ufffd": ["v" * 10_000 + "... (10000 more characters dropped)"]}


def test_a_worker_started_early_reads_its_hello_before_the_first_answer():
    """The grader starts its worker before it reads the test files; the first request
    then finds the worker's hello first, as if that request had started it."""
    from autograder.sandbox.grader import Worker

    with Worker(os.path.join(ROOT, "reference")) as worker:
        worker.start()
        worker.start()  # a running worker is not started again
        first = worker.process
        response = worker.call({"kind": "no_such_kind", "payload": {}}, timeout=60)
        assert worker.process is first and worker.enforced is not None
    assert response["error"]["class"] == "framework"


@pytest.mark.skipif(not (IS_ROOT and sys.platform.startswith("linux")), reason="root on Linux")
def test_a_user_id_new_to_the_lock_folder_still_has_its_files_removed(monkeypatch):
    """The lock folder is on /run, which a reboot empties, while /tmp and /var/tmp keep
    what a killed grader's worker left: an id whose lock file is new skips only the
    process scan, and its files are left for its slot to remove once the worker has
    started, before agent code runs (tests/test_startup.py checks that they go)."""
    from autograder.sandbox import slot

    cleaned = []
    monkeypatch.setattr(slot, "_create_new", lambda path: True)
    monkeypatch.setattr(
        slot, "clean_user", lambda uid, stopped=False, keep="": cleaned.append(stopped)
    )
    taken = slot._take_private()
    assert taken is not None
    uid, path, lock, files_left = taken
    slot._unlock(path, lock)
    assert cleaned == [] and files_left


def q1_request() -> dict:
    from autograder import kinds

    with open(os.path.join(ROOT, "test_cases", "q1", "01-tiny-column.json"), encoding="utf-8") as f:
        data = json.load(f)
    return {"kind": data["kind"], "payload": kinds.get(data["kind"]).payload(data)}


def agent_with(tmp_path, code: str) -> str:
    """The classic solution with ``code`` at the top of valueIterationAgents.py."""
    folder = tmp_path / "agent"
    shutil.copytree(os.path.join(ROOT, "tests", "fixtures", "classic_solution"), folder)
    path = folder / "valueIterationAgents.py"
    path.write_text(code + path.read_text(encoding="utf-8"), encoding="utf-8")
    return str(folder)


@pytest.mark.skipif(not hasattr(__import__("signal"), "setitimer"), reason="no CPU-time timer")
def test_an_endless_loop_costs_its_cpu_limit_and_not_a_second_more(tmp_path):
    """The CPU limit holds to the kernel's tick (a CPU-time timer), not to the whole
    second RLIMIT_CPU counts in: a request limited to 1.05 s of CPU time ends after its
    worker's start and about that, where the rlimit alone allowed it 2 s in all."""
    import resource

    from autograder.sandbox.grader import Worker

    folder = agent_with(tmp_path, "while True:\n    pass\n")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with Worker(folder) as worker:
        response = worker.call(q1_request(), timeout=30, cpu_s=1.05)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert response["error"]["class"] == "cpu_limit", response
    assert "CPU time limit of 1.05 s" in response["error"]["message"]
    used = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    assert 1.0 < used < 1.65, used


HELPER = """

# -- for a test: each test starts a helper that works 0.6 s, then waits --
import os as _os
import select as _select
import time as _time

_helper = [0]


def _start_helper():
    try:
        if _helper[0]:
            _os.kill(_helper[0], 0)  # this test's helper still lives
            return
    except OSError:  # gone (or its number another user's since)
        pass
    read, write = _os.pipe()
    child = _os.fork()
    if child == 0:
        started = _time.process_time()
        while _time.process_time() - started < 0.6:
            pass
        _os.write(write, b"done")
        _time.sleep(60)
        _os._exit(0)
    _helper[0] = child
    _select.select([read], [], [], 2.0)  # at the lowest priority it may not get its turn


_plain_init = ValueIterationAgent.__init__


def _init(self, *args, **kwargs):
    _start_helper()
    _plain_init(self, *args, **kwargs)


ValueIterationAgent.__init__ = _init
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_a_helper_process_of_an_earlier_test_never_counts_in_the_next(tmp_path):
    """Each test starts a helper that works 0.6 s of a 1 s limit: every test passes, the
    request sent ahead too. The grader stops each test's helper when it ends and the
    worker waits for it in the next; its time, then the worker's, is not the next
    test's (design note 102; the first form of the watch failed every second test)."""
    from autograder.sandbox.grader import Worker

    folder = tmp_path / "agent"
    shutil.copytree(os.path.join(ROOT, "tests", "fixtures", "classic_solution"), folder)
    with open(folder / "valueIterationAgents.py", "a", encoding="utf-8") as handle:
        handle.write(HELPER)
    request = q1_request()
    with Worker(str(folder)) as worker:
        answers = [worker.call(request, timeout=30, cpu_s=1.0) for _ in range(3)]
        answers.append(
            worker.call(
                request, timeout=30, cpu_s=1.0, ahead=lambda: worker.send_ahead(request, 30, 1.0)
            )
        )
        answers.append(worker.call(request, timeout=30, cpu_s=1.0))
    assert [answer.get("ok") for answer in answers] == [True] * 5, answers


@pytest.mark.skipif(not hasattr(os, "register_at_fork"), reason="no fork")
def test_processes_agent_code_forks_run_at_the_lowest_priority(tmp_path):
    """A fork bomb's copies share the cores with the worker, whose own CPU time is the
    limit: at the lowest priority they cannot hold it back until the wall-clock guard."""
    from autograder.sandbox.grader import Worker

    code = (
        "import os as _os\n"
        "_read, _write = _os.pipe()\n"
        "_child = _os.fork()\n"
        "if _child == 0:\n"
        "    _os.write(_write, str(_os.nice(0)).encode())\n"
        "    _os._exit(0)\n"
        "_os.waitpid(_child, 0)\n"
        "raise RuntimeError('the child ran at nice ' + _os.read(_read, 10).decode())\n"
    )
    with Worker(agent_with(tmp_path, code)) as worker:
        response = worker.call(q1_request(), timeout=30, cpu_s=10)
    assert "the child ran at nice 19" in response["error"]["message"], response


def test_a_worker_that_cannot_start_is_a_grader_error_in_a_sentence(monkeypatch, capsys):
    """No process can be started (this user at its process limit: a fork bomb of another
    grade as the same user, say): verify says so in a sentence, exit 2, no traceback."""
    import subprocess

    from autograder import instructor

    def refused(*args, **kwargs):
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(subprocess, "Popen", refused)
    assert instructor.main(["verify", "q12"]) == 2
    said = capsys.readouterr().err
    assert "could not start a worker process ([Errno 11] Resource temporarily unavailable)" in said
    assert "at its limit of processes" in said and "Traceback" not in said


def test_an_unprivileged_workers_process_limit_is_twice_its_users_count(monkeypatch):
    """At least 64 more than the user's threads, twice them when more, and never above
    the user's own soft or hard limit; no limit where the count is unknown."""
    from autograder.sandbox import child

    class Resource:
        RLIMIT_NPROC, RLIM_INFINITY = 6, -1

        def __init__(self, soft, hard):
            self.limits, self.set = (soft, hard), None

        def getrlimit(self, which):
            return self.limits

        def setrlimit(self, which, limits):
            self.set = limits

    for count, soft, hard, wanted in (
        (10, -1, -1, 74),
        (300, -1, -1, 600),
        (300, 450, -1, 450),
        (300, -1, 400, 400),
    ):
        monkeypatch.setattr(child, "_threads_of_this_user", lambda count=count: count)
        fake = Resource(soft, hard)
        assert child._limit_own_users_processes(fake, 64)
        assert fake.set == (wanted, wanted)
    monkeypatch.setattr(child, "_threads_of_this_user", lambda: None)
    fake = Resource(-1, -1)
    assert not child._limit_own_users_processes(fake, 64) and fake.set is None
