"""The worker on a platform without ``resource``, process groups or another user, as on
Windows. ``RLGRADE_PORTABLE_WORKER=1`` makes this Linux grader take that path (the same
channel, kill and limits code Windows runs, less the job object), so these tests grade
the way a Windows laptop would and check that the report says what was not enforced.
The job object itself is checked against a stand-in for kernel32 and the documented
structure sizes."""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys

import pytest

from autograder.sandbox import grader, isolation
from autograder.sandbox.limits import Limits

from .conftest import ROOT, run_cli
from .test_hostile import QVAL, RUN, at_top, attack, grade, insert_after

# This module makes Linux grade as Windows would; on Windows itself it has no subject.
pytestmark = pytest.mark.skipif(os.name == "nt", reason="simulates Windows on POSIX")

PORTABLE = dict(os.environ, **{isolation.PORTABLE_ENV: "1"})
# Runs autograder.py in a grader that lacks resource, pwd, fork, killpg, setsid, setuid.
WINDOWS_LIKE = os.path.join(ROOT, "tests", "fixtures", "windows_like.py")
MISSING = "this platform cannot enforce a CPU-time limit, a file-size limit or stopping"


def test_the_reference_gets_full_marks_and_the_report_says_what_is_missing(tmp_path):
    report, gradescope = tmp_path / "r.json", tmp_path / "results.json"
    command = [sys.executable, WINDOWS_LIKE, "--student-dir"]
    result = subprocess.run(
        command
        + [os.path.join(ROOT, "reference"), "--no-pictures", "--no-color"]
        + ["--json", str(report), "--gradescope", str(gradescope)],
        capture_output=True,
        text=True,
        timeout=300,
        env=PORTABLE,
    )
    assert result.returncode == 0, result.stdout[-2000:]
    data = json.loads(report.read_text(encoding="utf-8"))
    assert data["score"] == data["max_score"] == 55
    assert len(data["notes"]) == 1 and data["notes"][0].startswith(MISSING)
    assert "watches the worker's memory" in data["notes"][0]
    assert f"note: {data['notes'][0]}" in result.stdout
    results = json.loads(gradescope.read_text(encoding="utf-8"))
    assert data["notes"][0] in results["output"]


def test_a_posix_grader_enforces_everything_and_says_nothing(tmp_path):
    result = run_cli("--student-dir", os.path.join(ROOT, "reference"), "-q", "q1", "--json", "-")
    assert result.returncode == 0
    assert json.loads(result.stdout)["notes"] == []
    assert "note:" not in result.stderr


PORTABLE_CASES = {
    "endless loop in a method": (
        insert_after(RUN, "        while True:\n            pass\n"),
        "no answer within the time limit of 1 s",
    ),
    "sys.exit(0) at import": (at_top("import sys\nsys.exit(0)\n"), "called sys.exit(0)"),
    "os._exit(0) in a test": (
        insert_after(RUN, "        import os\n        os._exit(0)\n"),
        "process ended during the test (exit code 0)",
    ),
    "a BaseException subclass": (
        insert_after(
            RUN, "        class Boom(BaseException):\n            pass\n        raise Boom('no')\n"
        ),
        "Boom: no",
    ),
    "returning NaN": (insert_after(QVAL, "        return float('nan')\n"), "got nan"),
    "forking, which Windows cannot": (
        insert_after(RUN, "        import os\n        os.fork()\n"),
        "AttributeError: module 'os' has no attribute 'fork'",
    ),
}


@pytest.mark.parametrize("name", sorted(PORTABLE_CASES))
def test_attacks_fail_their_tests_and_grading_goes_on(tmp_path, name):
    change, fragment = PORTABLE_CASES[name]
    timeout = "1" if "loop" in name else "3"
    result, messages, elapsed = grade(
        attack(tmp_path, change), tmp_path, timeout=timeout, env=PORTABLE, program=WINDOWS_LIKE
    )
    assert result.returncode == 1
    assert elapsed < 60
    assert all(fragment in m for m in messages), messages
    assert f"note: {MISSING}" in result.stdout


def test_the_memory_watchdog_stops_a_hoarder(tmp_path):
    code = (
        "        hoard = []\n        while True:\n            hoard.append(bytearray(20_000_000))\n"
    )
    result, messages, elapsed = grade(
        attack(tmp_path, insert_after(RUN, code)),
        tmp_path,
        "--memory-mb",
        "400",
        timeout="20",
        env=PORTABLE,
        program=WINDOWS_LIKE,
    )
    assert elapsed < 60
    assert any("more than the memory limit of 400 MB" in m for m in messages), messages


def test_a_hundred_megabytes_of_output(tmp_path):
    code = "        for _ in range(100):\n            print('x' * 1_000_000)\n"
    folder = attack(tmp_path, insert_after(RUN, code + "        self.iterations = -1\n"))
    result, messages, elapsed = grade(
        folder, tmp_path, timeout="20", env=PORTABLE, program=WINDOWS_LIKE
    )
    assert "more characters of output dropped" in result.stdout
    assert len(result.stdout) < 200_000


GARBAGE = (
    "import os, sys\n"
    "os.write(1, b'\\x00\\x00\\x00\\x05{bad}')\n"
    "sys.__stdout__.write('\\x00\\x00\\x00\\x02{}')\n"
    "sys.__stdout__.flush()\n"
)


@pytest.mark.parametrize("env", [None, PORTABLE], ids=["posix", "portable"])
def test_writing_to_the_real_stdout_cannot_reach_the_channel(tmp_path, env):
    """The channel starts as the worker's stdout; agent code that writes frames to fd 1 or
    sys.__stdout__, at import and during a test, writes to the null device instead."""
    inside = "        import os\n        os.write(1, b'\\x00\\x00\\x00\\x09not json!')\n"
    change = lambda s: GARBAGE + insert_after(RUN, inside)(s)  # noqa: E731
    result, messages, _ = grade(attack(tmp_path, change), tmp_path, q1_score=6, env=env)
    assert result.returncode == 0, messages


def test_the_worker_runs_in_the_graders_session_without_process_groups(monkeypatch):
    with grader.Worker(os.path.join(ROOT, "reference")) as posix:
        posix._start()
        assert os.getsid(posix.process.pid) == posix.process.pid
    monkeypatch.setenv(isolation.PORTABLE_ENV, "1")
    with grader.Worker(os.path.join(ROOT, "reference")) as portable:
        portable._start()
        assert os.getsid(portable.process.pid) == os.getsid(0)


# -- the note --------------------------------------------------------------------------
def test_the_note_lists_what_is_missing():
    every = {
        isolation.ADDRESS_SPACE,
        isolation.CPU_TIME,
        isolation.FILE_SIZE,
        isolation.GROUP_KILL,
    }
    assert isolation.note(every) == ""
    assert isolation.note(every - {isolation.ADDRESS_SPACE} | {isolation.JOB_MEMORY}) == ""
    windows = {isolation.JOB_MEMORY, isolation.GROUP_KILL, isolation.PROCESS_COUNT}
    assert isolation.note(windows) == (
        "this platform cannot enforce a CPU-time limit or a file-size limit; "
        "the wall-clock time limit applies"
    )
    assert isolation.note(set()) == (
        "this platform cannot enforce a memory limit, a CPU-time limit, a file-size limit "
        "or stopping the processes agent code starts; the wall-clock time limit applies"
    )


# -- Windows: exit codes and the job object ----------------------------------------------
def test_windows_exit_codes_are_named():
    assert isolation.exit_description(0xC00000FD) == "exit code 0xc00000fd: a stack overflow"
    assert isolation.exit_description(3221225477).endswith("an access violation")
    assert isolation.exit_description(3) == "exit code 3"


@pytest.mark.skipif(ctypes.sizeof(ctypes.c_void_p) != 8, reason="64-bit layouts")
def test_job_structures_have_the_documented_64_bit_sizes():
    # JOBOBJECT_BASIC_LIMIT_INFORMATION, IO_COUNTERS, JOBOBJECT_EXTENDED_LIMIT_INFORMATION
    assert ctypes.sizeof(isolation._BasicLimits) == 64
    assert ctypes.sizeof(isolation._IoCounters) == 48
    assert ctypes.sizeof(isolation._ExtendedLimits) == 144
    assert isolation._ExtendedLimits.ProcessMemoryLimit.offset == 112


class FakeKernel32:
    """Records the job-object calls and answers them as kernel32 would (or refuses one)."""

    def __init__(self, refuse=None):
        self.refuse = refuse
        self.calls = []
        self.limits = None

    def _answer(self, name, value):
        self.calls.append(name)
        return 0 if name == self.refuse else value

    def CreateJobObjectW(self, attributes, name):
        return self._answer("CreateJobObjectW", 101)

    def SetInformationJobObject(self, job, info_class, pointer, size):
        assert (job, info_class) == (101, 9)
        assert size == ctypes.sizeof(isolation._ExtendedLimits)
        self.limits = ctypes.cast(pointer, ctypes.POINTER(isolation._ExtendedLimits)).contents
        return self._answer("SetInformationJobObject", 1)

    def OpenProcess(self, access, inherit, pid):
        assert access & isolation.PROCESS_SET_QUOTA and access & isolation.PROCESS_TERMINATE
        assert pid == 4242
        return self._answer("OpenProcess", 202)

    def AssignProcessToJobObject(self, job, process):
        assert (job, process) == (101, 202)
        return self._answer("AssignProcessToJobObject", 1)

    def TerminateJobObject(self, job, code):
        return self._answer("TerminateJobObject", 1)

    def CloseHandle(self, handle):
        self.calls.append(f"CloseHandle({handle})")
        return 1


def test_a_job_object_kills_on_close_and_caps_memory_and_processes():
    kernel32 = FakeKernel32()
    job = isolation.windows_job(4242, 512, 16, kernel32=kernel32)
    assert job is not None and job.enforced >= {isolation.GROUP_KILL, isolation.JOB_MEMORY}
    basic = kernel32.limits.BasicLimitInformation
    assert basic.LimitFlags == (
        isolation.JOB_OBJECT_LIMIT_KILL_ON_JOB_CLOSE
        | isolation.JOB_OBJECT_LIMIT_PROCESS_MEMORY
        | isolation.JOB_OBJECT_LIMIT_ACTIVE_PROCESS
    )
    assert basic.ActiveProcessLimit == 16
    assert kernel32.limits.ProcessMemoryLimit == 512 * 1024 * 1024
    assert "CloseHandle(202)" in kernel32.calls  # the process handle is not kept
    job.close()
    assert kernel32.calls[-2:] == ["TerminateJobObject", "CloseHandle(101)"]


@pytest.mark.parametrize(
    "refused",
    ["CreateJobObjectW", "SetInformationJobObject", "OpenProcess", "AssignProcessToJobObject"],
)
def test_a_refused_job_object_falls_back_without_leaking_handles(refused):
    kernel32 = FakeKernel32(refuse=refused)
    assert isolation.windows_job(4242, 512, 16, kernel32=kernel32) is None
    if refused != "CreateJobObjectW":
        assert kernel32.calls[-1] == "CloseHandle(101)"


def test_output_the_console_cannot_encode_is_escaped_not_fatal(tmp_path):
    """A Windows console redirected to a file encodes cp1252: a snowman printed by agent
    code must not crash the report."""
    change = insert_after(QVAL, "        print('\\u2603 snow')\n        total += 1\n")
    folder = attack(tmp_path, change)
    result = subprocess.run(
        [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir", str(folder)]
        + ["-q", "q1", "--no-pictures", "--no-color"],
        capture_output=True,
        timeout=120,
        env=dict(os.environ, PYTHONIOENCODING="cp1252"),
    )
    assert result.returncode == 1, result.stderr.decode("cp1252")
    assert b"| \\u2603 snow" in result.stdout
    assert b"Traceback" not in result.stderr


def test_strays_are_found_by_parent_links_and_by_process_group():
    table = {
        10: ("S", 1, 10),  # the worker, leading its group
        11: ("S", 10, 10),  # its child
        12: ("R", 11, 12),  # a grandchild in a session of its own
        13: ("S", 1, 10),  # an orphan that kept the group
        14: ("Z", 10, 10),  # a zombie: already dead
        20: ("S", 1, 20),  # somebody else
        21: ("S", 20, 20),
    }
    assert isolation.strays(10, table=table) == [11, 12, 13]
    assert isolation.strays(10, group=False, table=table) == [11, 12]
    assert isolation.strays(21, table=table) == []


def test_a_job_object_call_that_ctypes_rejects_falls_back():
    class Rejecting(FakeKernel32):
        def SetInformationJobObject(self, *args):
            raise ctypes.ArgumentError("argument 3: wrong type")

    kernel32 = Rejecting()
    assert isolation.windows_job(4242, 512, 16, kernel32=kernel32) is None
    assert kernel32.calls[-1] == "CloseHandle(101)"


@pytest.mark.parametrize("env", [None, PORTABLE], ids=["posix", "portable"])
def test_stderr_is_a_pipe_whose_tail_becomes_the_last_words(tmp_path, env):
    """50 MB written straight to fd 2 fill no file; the tail is kept for the message."""
    code = (
        "        import os\n"
        "        for _ in range(50):\n"
        "            os.write(2, b'e' * 1_000_000)\n"
        "        os.write(2, b'\\nLAST WORDS\\n')\n"
        "        os._exit(3)\n"
    )
    result, messages, elapsed = grade(
        attack(tmp_path, insert_after(RUN, code)), tmp_path, timeout="20", env=env
    )
    assert elapsed < 60
    assert all("exit code 3" in m and "LAST WORDS" in m for m in messages), messages


def test_a_worker_that_dies_before_it_is_ready_blames_the_limit_not_the_agent():
    """No hello yet means no agent code ran: a death then (numpy failing to load under
    a memory limit, say) is the set-up's fault, and the message says which limit."""
    dying = subprocess.Popen(
        [sys.executable, "-c", "import sys; sys.stderr.write('MemoryError'); sys.exit(1)"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    starved = grader.Worker(os.path.join(ROOT, "reference"), Limits(memory_mb=300))
    starved.process, starved._requests = dying, dying.stdin
    starved._stderr = grader._Tail(dying.stderr)
    try:
        error = starved._died()["error"]
    finally:
        starved.close()
        dying.stdout.close()
    assert error["class"] == "framework"  # a grader error: no agent code ran yet
    assert error["message"].startswith("the grader's worker process could not start (exit code 1)")
    assert "the memory limit of 300 MB is too low" in error["message"]
