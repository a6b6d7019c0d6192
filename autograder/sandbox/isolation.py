"""What the operating system lets the grader enforce on a worker, platform by platform.

POSIX (Linux, macOS): the worker sets resource limits on itself (address space, CPU
time, file size and processes: as another user, or on Linux relative to its own
user's), runs in a session of its own that is killed as one group, and as root
becomes an unprivileged user. Windows has none of these: there a job object holds the
worker and everything it starts, kills them together, and caps memory and processes.
Where the address space cannot be limited (macOS ignores it, and a Windows job may be
refused) the grader watches the worker's resident memory from outside. The worker says
at start-up which limits it set, so the note a report carries says what was enforced,
not what was hoped for.

``RLGRADE_PORTABLE_WORKER=1`` makes a POSIX grader use only what Windows offers without
a job object: no resource limits, no process group, no other user, the memory watchdog.
The test suite grades through that path on Linux, so the code Windows runs is the code
the suite runs, except a few Windows-only calls: the job object's (checked against a
stand-in for kernel32), ``msvcrt.setmode`` and ``CREATE_NEW_PROCESS_GROUP``.
"""

from __future__ import annotations

import os
import sys
import time

# ctypes (Windows' job objects, Linux's prctl) and subprocess (macOS's ps) are imported
# where they are used: a worker and a grader on Linux start faster without them.

PORTABLE_ENV = "RLGRADE_PORTABLE_WORKER"

# The names of limits, as the worker reports them and notes show them.
ADDRESS_SPACE = "address space"
CPU_TIME = "CPU time"
FILE_SIZE = "file size"
PROCESS_COUNT = "process count"
OTHER_USER = "another user"
GROUP_KILL = "killing what agent code starts"
JOB_MEMORY = "job memory"
NO_MEMORY_LIMIT = "no memory limit asked for"
WATCHED_MEMORY = "watched memory"


class Platform:
    """What the grader may try here (the worker reports what actually took). (A plain
    class: a dataclass would cost a worker's start the import of inspect.)"""

    __slots__ = ("portable", "process_groups", "job_objects")

    def __init__(self, portable: bool, process_groups: bool, job_objects: bool):
        self.portable = portable  # behave as on Windows without a job object (for tests)
        self.process_groups = process_groups  # a session of its own; kill the group
        self.job_objects = job_objects  # Windows: a job object per worker

    def __eq__(self, other) -> bool:
        if not isinstance(other, Platform):
            return NotImplemented
        return all(getattr(self, name) == getattr(other, name) for name in self.__slots__)

    def __hash__(self) -> int:
        return hash(tuple(getattr(self, name) for name in self.__slots__))

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__slots__)
        return f"Platform({fields})"

    @property
    def worker_settings(self) -> dict:
        return {"portable": self.portable}


def current() -> Platform:
    portable = os.environ.get(PORTABLE_ENV, "") not in ("", "0")
    posix = os.name == "posix" and not portable
    return Platform(
        portable=portable,
        process_groups=posix and hasattr(os, "killpg") and hasattr(os, "setsid"),
        job_objects=os.name == "nt" and not portable,
    )


# What a POSIX interpreter has and Windows lacks: hidden in portable mode, in the grader
# (tests start it through :func:`pretend_windows`) and in the worker, so that a use of
# any of them outside a platform check fails on Linux as it would on Windows.
POSIX_ONLY_MODULES = ("resource", "pwd", "grp", "fcntl", "termios")
POSIX_ONLY_FUNCTIONS = ("fork", "forkpty", "killpg", "setsid", "setuid", "setgid", "setgroups")


def pretend_windows() -> None:
    """Make this interpreter lack what Windows lacks (portable mode only)."""
    for name in POSIX_ONLY_MODULES:
        sys.modules[name] = None  # type: ignore[assignment]  # a later import raises ImportError
    for name in POSIX_ONLY_FUNCTIONS:
        if hasattr(os, name):
            delattr(os, name)


def note(enforced: set[str]) -> str:
    """One sentence on what could not be enforced (empty when nothing is missing)."""
    missing = []
    if not enforced & {ADDRESS_SPACE, JOB_MEMORY, WATCHED_MEMORY, NO_MEMORY_LIMIT}:
        missing.append("a memory limit")
    if CPU_TIME not in enforced:
        missing.append("a CPU-time limit")
    if FILE_SIZE not in enforced:
        missing.append("a file-size limit")
    if GROUP_KILL not in enforced:
        missing.append("stopping the processes agent code starts")
    if not missing:
        return ""
    text = "this platform cannot enforce " + ", ".join(missing[:-1])
    text += (" or " if len(missing) > 1 else "") + missing[-1]
    text += "; the wall-clock time limit applies"
    if WATCHED_MEMORY in enforced:
        text += ", and the grader watches the worker's memory"
    return text


# ----------------------------------------------------------------------------------
# Processes agent code started: found after every test and stopped (POSIX).
# ----------------------------------------------------------------------------------
def become_subreaper() -> bool:
    """Linux: orphaned descendants of this process become its children (instead of
    init's), so the grader finds them below the worker even after a double fork."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(36, 1, 0, 0, 0) == 0  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        return False


def die_with_parent() -> bool:
    """Linux: be killed when the grader ends, however it ends (asked after giving up
    root, which clears the request)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(1, 9, 0, 0, 0) == 0  # PR_SET_PDEATHSIG, SIGKILL
    except (OSError, AttributeError):
        return False


# Linux lists processes from /proc in half a millisecond; elsewhere it takes a ps.
CHEAP_PROCESS_TABLE = sys.platform.startswith("linux")


def proc_stat(pid: str) -> bytes:
    """Linux: ``/proc/PID/stat`` after its ``pid (name) ``: the fields from the state on
    (OSError when the process ended; ValueError when the file is cut short)."""
    fd = os.open(f"/proc/{pid}/stat", os.O_RDONLY)  # half the cost of open() and a buffer
    try:
        data = os.read(fd, 4096)
    finally:
        os.close(fd)
    return data[data.rindex(b")") + 2 :]


def _process_table(cpu: dict[int, tuple[int, int, int]] | None = None):
    """``{pid: (state, ppid, pgid)}`` of every process, or None where unknown. A zombie
    whose other threads still run (its first thread ended alone) is shown running. Given
    ``cpu`` (Linux), it also gets each process's CPU time in clock ticks, user and
    system (its own, and that of the children it waited for) and its start time."""
    if sys.platform.startswith("linux") and os.path.isdir("/proc/self"):
        table = {}
        for name in os.listdir("/proc"):
            if not name.isdigit():
                continue
            try:
                fields = proc_stat(name).split(None, 3 if cpu is None else 20)
                state = fields[0].decode("ascii")
                if state == "Z" and int(b" ".join(fields[3:]).split()[14]) > 1:
                    state = "R"  # num_threads: a zombie leader whose threads live on
                table[int(name)] = (state, int(fields[1]), int(fields[2]))
                if cpu is not None:
                    own = _ticks(fields, waited=False)
                    cpu[int(name)] = (own, _ticks(fields) - own, int(fields[19]))
            except (OSError, ValueError, IndexError):
                continue  # it ended while we looked
        return table
    if sys.platform == "darwin":  # pragma: no cover - macOS
        import subprocess

        try:
            out = subprocess.run(
                ["ps", "-axo", "pid=,ppid=,pgid=,stat="],
                capture_output=True,
                text=True,
                timeout=5,
            ).stdout
        except (OSError, subprocess.SubprocessError):
            return None
        table = {}
        for line in out.splitlines():
            parts = line.split()
            if len(parts) >= 4 and parts[0].isdigit():
                table[int(parts[0])] = (parts[3][:1], int(parts[1]), int(parts[2]))
        return table
    return None


def strays(root: int, group: bool = True, table=None) -> list[int] | None:
    """Live processes below ``root`` (by parent links) or, with ``group``, in the process
    group ``root`` leads; ``root`` itself excluded. None where this platform cannot tell."""
    table = _process_table() if table is None else table
    if table is None:
        return None
    children: dict[int, list[int]] = {}
    for pid, (_state, ppid, _pgid) in table.items():
        children.setdefault(ppid, []).append(pid)
    found, stack = set(), [root]
    while stack:
        for child in children.get(stack.pop(), ()):
            if child not in found:
                found.add(child)
                stack.append(child)
    if group:
        found |= {pid for pid, (_s, _pp, pgid) in table.items() if pgid == root}
    found.discard(root)
    return sorted(pid for pid in found if table[pid][0] not in ("Z", "X"))


def _ticks(fields: list[bytes], waited: bool = True) -> int:
    """utime + stime (+ cutime + cstime, the children it waited for) of a stat line's
    fields (from the state on)."""
    return sum(int(tick) for tick in fields[11 : 15 if waited else 13])


def process_cpu(pid: int) -> float | None:
    """Linux: the CPU seconds of ``pid`` itself (every thread of it; not the children it
    waited for); None elsewhere, or when it has ended."""
    if not CHEAP_PROCESS_TABLE:
        return None
    try:
        return _ticks(proc_stat(str(pid)).split(None, 13), False) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def tree_cpu(root: int) -> tuple[float, dict[tuple[int, int], float]] | None:
    """Linux: the CPU seconds of ``root`` itself, and ``{(pid, start time): CPU seconds}``
    of its live strays (as :func:`strays` finds them), each with the children it waited
    for; None elsewhere, or when ``root`` has ended. The strays' time is what a CPU-time
    limit on ``root`` alone misses. A process that has ended counts no more (its time
    goes to its parent's children, never counted for ``root``)."""
    if not CHEAP_PROCESS_TABLE:
        return None
    cpu: dict[int, tuple[int, int, int]] = {}
    table = _process_table(cpu)
    if table is None or root not in cpu:
        return None
    tick = os.sysconf("SC_CLK_TCK")
    others = {}
    for pid in strays(root, table=table) or ():
        if pid in cpu:
            own, waited, started = cpu[pid]
            others[(pid, started)] = (own + waited) / tick
    return cpu[root][0] / tick, others


def stop_strays(root: int, group: bool = True, rounds: int = 50) -> int:
    """Stop every stray of ``root``: freeze them (so none forks again), look once more
    for any forked just before, kill them all; repeat until none is left. The number of
    processes killed."""
    import signal

    killed: set[int] = set()
    for _ in range(rounds):
        pids = strays(root, group)
        if not pids:
            break
        _send(pids, signal.SIGSTOP)
        late = [pid for pid in strays(root, group) or [] if pid not in pids]
        _send(late, signal.SIGSTOP)
        killed |= _send(pids + late, signal.SIGKILL)
    return len(killed)


def process_users() -> dict[int, frozenset[int]]:
    """``{pid: its user ids}`` (real, effective, saved, file system) of every live process
    (Linux; empty elsewhere). A process that changed its user is not dumpable and /proc
    shows it as root's, so the status file is read, not the folder's owner."""
    users: dict[int, frozenset[int]] = {}
    if not os.path.isdir("/proc/self"):
        return users
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/status", "rb") as handle:
                text = handle.read()
            state = text.split(b"\nState:", 1)[1].split()[0]
            ids = text.split(b"\nUid:", 1)[1].split(b"\n", 1)[0].split()
            if state == b"Z" and int(text.split(b"\nThreads:", 1)[1].split()[0]) > 1:
                state = b"R"  # a zombie leader whose threads live on
        except (OSError, IndexError, ValueError):
            continue  # it ended while we looked
        if state not in (b"Z", b"X"):
            users[int(name)] = frozenset(int(i) for i in ids)
    return users


def stop_user(uid: int, spare=(), rounds: int = 50) -> int:
    """Stop every process running as ``uid`` (any of its ids) but ``spare``: freeze them,
    look again for any forked meanwhile, kill them all; repeat until none is left. The
    number of processes killed."""
    import signal

    killed: set[int] = set()
    for _ in range(rounds):
        pids = [pid for pid, ids in process_users().items() if uid in ids and pid not in spare]
        if not pids:
            break
        _send(pids, signal.SIGSTOP)
        late = [
            pid
            for pid, ids in process_users().items()
            if uid in ids and pid not in spare and pid not in pids
        ]
        _send(late, signal.SIGSTOP)
        killed |= _send(pids + late, signal.SIGKILL)
    return len(killed)


def _send(pids, sig) -> set[int]:
    sent = set()
    for pid in pids:
        try:
            os.kill(pid, sig)
            sent.add(pid)
        except (ProcessLookupError, PermissionError):
            pass
    return sent


# ----------------------------------------------------------------------------------
# The memory watchdog: the worker's resident memory, read from outside.
# ----------------------------------------------------------------------------------
class MemoryWatch:
    """Reads a process's resident memory in bytes, no more often than ``every`` seconds."""

    def __init__(self, pid: int, every: float = 0.05):
        self.pid = pid
        self._last = 0.0
        self._reader = _reader()
        self.every = every if self._reader is not _ps_resident else max(every, 0.25)

    @property
    def available(self) -> bool:
        return self._reader is not None

    def over(self, limit_bytes: int) -> bool:
        now = time.monotonic()
        if self._reader is None or now - self._last < self.every:
            return False
        self._last = now
        used = self._reader(self.pid)
        return used is not None and used > limit_bytes


def _reader():
    if sys.platform.startswith("linux") and os.path.isdir("/proc/self"):
        return _linux_resident
    if sys.platform == "darwin":
        return _ps_resident
    return None


def _linux_resident(pid: int):
    try:
        with open(f"/proc/{pid}/statm", encoding="ascii") as handle:
            return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def _ps_resident(pid: int):  # pragma: no cover - macOS
    import subprocess

    try:
        out = subprocess.run(
            ["ps", "-o", "rss=", "-p", str(pid)], capture_output=True, text=True, timeout=2
        ).stdout
        return int(out.strip()) * 1024
    except (OSError, ValueError, subprocess.SubprocessError):
        return None


# ----------------------------------------------------------------------------------
# Windows job objects (ctypes; the layouts are checked against the documented sizes).
# The structures are made at first use (``_BasicLimits`` and the others are module
# attributes all the same, through ``__getattr__``).
# ----------------------------------------------------------------------------------
_STRUCTURES: dict = {}


def _structures() -> dict:
    if not _STRUCTURES:
        import ctypes

        class _BasicLimits(ctypes.Structure):
            _fields_ = [
                ("PerProcessUserTimeLimit", ctypes.c_int64),
                ("PerJobUserTimeLimit", ctypes.c_int64),
                ("LimitFlags", ctypes.c_uint32),
                ("MinimumWorkingSetSize", ctypes.c_size_t),
                ("MaximumWorkingSetSize", ctypes.c_size_t),
                ("ActiveProcessLimit", ctypes.c_uint32),
                ("Affinity", ctypes.c_size_t),
                ("PriorityClass", ctypes.c_uint32),
                ("SchedulingClass", ctypes.c_uint32),
            ]

        class _IoCounters(ctypes.Structure):
            _fields_ = [
                (name, ctypes.c_uint64)
                for name in (
                    "ReadOperationCount",
                    "WriteOperationCount",
                    "OtherOperationCount",
                    "ReadTransferCount",
                    "WriteTransferCount",
                    "OtherTransferCount",
                )
            ]

        class _ExtendedLimits(ctypes.Structure):
            _fields_ = [
                ("BasicLimitInformation", _BasicLimits),
                ("IoInfo", _IoCounters),
                ("ProcessMemoryLimit", ctypes.c_size_t),
                ("JobMemoryLimit", ctypes.c_size_t),
                ("PeakProcessMemoryUsed", ctypes.c_size_t),
                ("PeakJobMemoryUsed", ctypes.c_size_t),
            ]

        _STRUCTURES.update(
            _BasicLimits=_BasicLimits, _IoCounters=_IoCounters, _ExtendedLimits=_ExtendedLimits
        )
    return _STRUCTURES


def __getattr__(name: str):
    if name in ("_BasicLimits", "_IoCounters", "_ExtendedLimits"):
        return _structures()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


JOB_OBJECT_LIMIT_ACTIVE_PROCESS = 0x0008
JOB_OBJECT_LIMIT_PROCESS_MEMORY = 0x0100
JOB_OBJECT_LIMIT_KILL_ON_JOB_CLOSE = 0x2000
JOB_OBJECT_EXTENDED_LIMIT_INFORMATION = 9  # JOBOBJECTINFOCLASS
PROCESS_SET_QUOTA = 0x0100
PROCESS_TERMINATE = 0x0001


class Job:
    """A Windows job object holding one worker: closing it ends every process in it."""

    def __init__(self, kernel32, handle):
        self._kernel32 = kernel32
        self.handle = handle
        self.enforced = {GROUP_KILL, JOB_MEMORY, PROCESS_COUNT}

    def close(self) -> None:
        handle, self.handle = self.handle, None
        if handle:
            self._kernel32.TerminateJobObject(handle, 1)
            self._kernel32.CloseHandle(handle)


def windows_job(pid: int, memory_mb: int, processes: int, kernel32=None):
    """Put process ``pid`` into a new job object that kills everything in it when closed
    and caps each process's committed memory and the number of processes; None when any
    step is refused (grading goes on with what the platform has)."""
    job = None
    try:
        if kernel32 is None:  # pragma: no cover - Windows only
            kernel32 = _kernel32()
        job = kernel32.CreateJobObjectW(None, None)
        if job and _limit_and_assign(kernel32, job, pid, memory_mb, processes):
            job, made = None, Job(kernel32, job)
            return made
        return None
    except Exception:  # ctypes.ArgumentError and the like: go on without a job
        return None
    finally:
        if job:
            kernel32.CloseHandle(job)


def _limit_and_assign(kernel32, job, pid: int, memory_mb: int, processes: int) -> bool:
    import ctypes

    limits = _structures()["_ExtendedLimits"]()
    flags = JOB_OBJECT_LIMIT_KILL_ON_JOB_CLOSE
    if processes:
        flags |= JOB_OBJECT_LIMIT_ACTIVE_PROCESS
        limits.BasicLimitInformation.ActiveProcessLimit = int(processes)
    if memory_mb:
        flags |= JOB_OBJECT_LIMIT_PROCESS_MEMORY
        limits.ProcessMemoryLimit = int(memory_mb) * 1024 * 1024
    limits.BasicLimitInformation.LimitFlags = flags
    if not kernel32.SetInformationJobObject(
        job, JOB_OBJECT_EXTENDED_LIMIT_INFORMATION, ctypes.byref(limits), ctypes.sizeof(limits)
    ):
        return False
    process = kernel32.OpenProcess(PROCESS_SET_QUOTA | PROCESS_TERMINATE, False, pid)
    if not process:
        return False
    try:
        return bool(kernel32.AssignProcessToJobObject(job, process))
    finally:
        kernel32.CloseHandle(process)


def _kernel32():  # pragma: no cover - Windows only
    import ctypes
    from ctypes import wintypes

    kernel32 = ctypes.WinDLL("kernel32", use_last_error=True)
    kernel32.CreateJobObjectW.argtypes = (ctypes.c_void_p, wintypes.LPCWSTR)
    kernel32.CreateJobObjectW.restype = wintypes.HANDLE
    kernel32.SetInformationJobObject.argtypes = (
        wintypes.HANDLE,
        ctypes.c_int,
        ctypes.c_void_p,
        wintypes.DWORD,
    )
    kernel32.SetInformationJobObject.restype = wintypes.BOOL
    kernel32.OpenProcess.argtypes = (wintypes.DWORD, wintypes.BOOL, wintypes.DWORD)
    kernel32.OpenProcess.restype = wintypes.HANDLE
    kernel32.AssignProcessToJobObject.argtypes = (wintypes.HANDLE, wintypes.HANDLE)
    kernel32.AssignProcessToJobObject.restype = wintypes.BOOL
    kernel32.TerminateJobObject.argtypes = (wintypes.HANDLE, wintypes.UINT)
    kernel32.TerminateJobObject.restype = wintypes.BOOL
    kernel32.CloseHandle.argtypes = (wintypes.HANDLE,)
    kernel32.CloseHandle.restype = wintypes.BOOL
    return kernel32


# Windows ends processes with NTSTATUS codes rather than signals.
WINDOWS_EXIT_CODES = {
    0xC0000005: "an access violation",
    0xC00000FD: "a stack overflow",
    0xC0000017: "running out of memory",
    0xC0000409: "a fast-fail abort",
    0xC000013A: "Ctrl+C",
}


def signal_name(code) -> str | None:
    """``SIGKILL`` for a process that a signal ended (a negative return code), else None."""
    if code is None or code >= 0:
        return None
    import signal

    try:
        return signal.Signals(-code).name
    except ValueError:
        return None


def exit_description(code) -> str:
    """How a process ended, in words: a signal's name, or its exit code (with the name of
    a Windows status code)."""
    if code is None:
        return "it did not exit"
    if code < 0:
        return f"killed by {signal_name(code) or f'signal {-code}'}"
    status = WINDOWS_EXIT_CODES.get(code & 0xFFFFFFFF)
    if status is not None:
        return f"exit code {code & 0xFFFFFFFF:#010x}: {status}"
    return f"exit code {code}"
