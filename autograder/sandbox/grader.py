"""The grader's side of a worker: start it, talk to it, stop it.

:class:`Worker` starts a fresh interpreter (``python -I``: no user site, no environment
variables, no working folder on the path) that runs :func:`autograder.sandbox.child.serve`,
sends it requests over one pipe and reads responses from another; neither pipe is the
worker's stdout. A response that does not come within the timeout, or a worker that
dies, becomes a failure of that test; the next request gets a new worker.
"""

from __future__ import annotations

import functools
import json
import os
import queue
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time

from autograder.errors import GraderError, WorkerStartError
from autograder.paths import REFERENCE_DIR, ROOT, TEST_DIR, shown
from autograder.sandbox import channel, isolation
from autograder.sandbox.limits import Limits
from autograder.sandbox.slot import Slot, copy_submission, readable_folder
from autograder.sandbox.slot import take as take_slot

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing before the worker starts
if TYPE_CHECKING:
    from typing import IO, Any

START_TIMEOUT_S = 60.0  # for a new worker to say hello (outside any test's time limit)
# How often the grader adds up the CPU time of a test's processes (Linux), for the
# processes agent code starts, whose time the worker's own CPU-time limit does not count.
TREE_WATCH_EVERY_S = 0.25

_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from autograder.sandbox.child import serve; "
    "serve(sys.argv[2], sys.argv[3])"
)


@functools.lru_cache(maxsize=1)
def site_folders() -> tuple[str, ...]:
    """The folders ``site`` gives an isolated interpreter (``-I``): site-packages (with
    the system's, where a venv includes them) and the folders their ``.pth`` files name.

    A worker starts without ``site`` (``-S``) and puts these on its path itself: running
    ``site`` costs a worker more than the rest of its start-up (the ``import`` lines of
    ``.pth`` files: an editable install's finder imports pathlib, re and more), and
    agent code needs only the folders. The lines of ``.pth`` files that run code are
    not run in the worker (nor ``sitecustomize``). A folder that holds the framework
    (a checkout of the project, which an editable install names) is left out: the worker
    imports the framework from the folder it is given, and a project's folder is not for
    the worker's user (a root grader closes its own to other users)."""
    import site

    folders: list[str] = []
    for folder in site.getsitepackages():
        if not os.path.isdir(folder) or folder in folders:
            continue
        folders.append(folder)
        try:
            names = sorted(name for name in os.listdir(folder) if name.endswith(".pth"))
        except OSError:
            continue
        for name in names:
            try:
                with open(os.path.join(folder, name), encoding="utf-8") as handle:
                    lines = handle.read().splitlines()
            except (OSError, UnicodeDecodeError):
                continue
            for line in lines:
                line = line.rstrip()
                if not line or line.startswith(("#", "import ", "import\t")):
                    continue
                named = os.path.abspath(os.path.join(folder, line))
                if os.path.exists(os.path.join(named, "autograder", "sandbox", "child.py")):
                    continue
                if os.path.isdir(named) and named not in folders:
                    folders.append(named)
    return tuple(folders)


def gives_up_root(limits: Limits, platform: isolation.Platform | None = None) -> bool:
    """Whether the worker should run as another user: the grader is root (on POSIX,
    outside portable mode) and ``limits.drop_to_user`` is set."""
    platform = platform or isolation.current()
    if platform.portable or os.name == "nt" or not hasattr(os, "geteuid"):
        return False
    return os.geteuid() == 0 and bool(limits.drop_to_user)


def hide_from_others(folder: str) -> None:
    """As root: take the access of users other than the owner and its group away from
    ``folder`` (a worker's user is neither)."""
    if os.name == "nt" or not hasattr(os, "geteuid") or os.geteuid() != 0:
        return
    try:
        mode = os.stat(folder).st_mode
        if mode & 0o007:
            os.chmod(folder, mode & ~0o007 & 0o7777)
    except OSError:
        pass


def hide_project() -> None:
    """As root: nothing of the project is for the worker's user (it runs from copies),
    so take other users' access to the project folder away (the checkout's .git, the
    tests' solutions), and make reference/ and test_cases/ root's alone."""
    hide_from_others(ROOT)
    for folder in (REFERENCE_DIR, TEST_DIR):
        try:
            if os.path.isdir(folder) and os.stat(folder).st_uid == 0:
                os.chmod(folder, 0o700)
        except OSError:
            pass


RUNTIME = "runtime"  # the framework's copy beside the agent's, in the slot's folder
FRAMEWORK_PACKAGES = ("autograder", "environments")
SHARED_RUNTIME = "runtime-"  # + the framework's key: the copy private slots share
SHARED_RUNTIME_KEPT_S = 3600.0  # a shared copy of another version unused this long goes


def framework_copy(target: str) -> str:
    """The packages a worker imports, copied to ``target`` where the worker's user can
    read them, wherever the project lives (a folder only root may enter, say)."""
    os.makedirs(target)
    for package in FRAMEWORK_PACKAGES:
        shutil.copytree(os.path.join(ROOT, package), os.path.join(target, package), symlinks=True)
    for parent, _dirs, files in os.walk(target):
        os.chmod(parent, 0o755)
        for name in files:
            os.chmod(os.path.join(parent, name), 0o644)
    return target


def framework_key() -> str:
    """A digest of the framework's files as they are now: every path, size, mode, inode
    and change time (a file edited or replaced since gives another key, and so does
    another checkout or copy of the project)."""
    from autograder.manifest import sha256

    digest = sha256()
    for package in FRAMEWORK_PACKAGES:
        for parent, dirs, files in os.walk(os.path.join(ROOT, package)):
            # bytecode written since is not another version (and would make a copy a run)
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                path = os.path.join(parent, name)
                info = os.lstat(path)
                line = f"{path}\0{info.st_size}\0{info.st_mode}\0{info.st_dev}\0{info.st_ino}"
                line += f"\0{info.st_mtime_ns}\0{info.st_ctime_ns}\n"
                digest.update(line.encode("utf-8", "surrogateescape"))
    return digest.hexdigest()[:32]


def shared_framework(folder: str) -> str:
    """The framework's copy for private slots' workers, in ``folder`` (root's alone: the
    lock folder), made once per version of the framework's files and kept.

    Root owns every file and folder of it (0644, 0755) and nobody else can write in
    ``folder``, so no worker can change what another imports; a worker reaches it only
    through the descriptor it opens as root for its path (``folder`` itself stays
    closed to it). Copying the framework and removing the copy cost a grade about a
    tenth of a second of wall time on this machine's disk. A copy of another version
    that no grade used for an hour is removed."""
    key = framework_key()
    target = os.path.join(folder, SHARED_RUNTIME + key)
    with _runtime_lock(folder, exclusive=False):  # no copy is pruned while it is chosen
        if not _root_folder(target):
            scratch = tempfile.mkdtemp(prefix=f"{SHARED_RUNTIME}{key}.", dir=folder)
            try:
                made = framework_copy(os.path.join(scratch, "copy"))
                try:
                    os.rename(made, target)
                except OSError:  # another grader made it first
                    if not _root_folder(target):
                        raise
            finally:
                shutil.rmtree(scratch, ignore_errors=True)
        os.utime(target)  # in use: kept
    _prune_shared(folder, keep=target)
    return target


class _runtime_lock:
    """``flock`` on the lock folder's ``runtime.lock``: shared while a grader chooses
    (and marks) its copy, exclusive while another prunes; so a copy chosen is marked in
    use before any pruner looks at its age. ``held`` is False when a non-blocking
    exclusive lock was not had (pruning waits for the next grade)."""

    def __init__(self, folder: str, exclusive: bool, wait: bool = True):
        self.path = os.path.join(folder, "runtime.lock")
        self.exclusive, self.wait = exclusive, wait
        self.fd: int | None = None
        self.held = False

    def __enter__(self) -> _runtime_lock:
        import fcntl

        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o600)
        mode = fcntl.LOCK_EX if self.exclusive else fcntl.LOCK_SH
        try:
            fcntl.flock(self.fd, mode if self.wait else mode | fcntl.LOCK_NB)
            self.held = True
        except BlockingIOError:
            self.held = False
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.close(self.fd)  # releases the lock
            self.fd = None


def _root_folder(path: str) -> bool:
    """Whether ``path`` is a folder (not a link) of root's that only root may write."""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISDIR(info.st_mode) and info.st_uid == 0 and not info.st_mode & 0o022


def _prune_shared(folder: str, keep: str) -> None:
    now = time.time()
    try:
        names = [name for name in os.listdir(folder) if name.startswith(SHARED_RUNTIME)]
    except OSError:
        return
    stale = []
    for name in names:
        path = os.path.join(folder, name)
        try:
            if path != keep and now - os.lstat(path).st_mtime > SHARED_RUNTIME_KEPT_S:
                stale.append(path)
        except OSError:
            continue
    if not stale:
        return
    with _runtime_lock(folder, exclusive=True, wait=False) as lock:
        if not lock.held:
            return  # a grader is choosing its copy: prune at a later grade
        for path in stale:
            try:  # looked at again under the lock: chosen since, it is kept
                unused = time.time() - os.lstat(path).st_mtime
            except OSError:
                continue
            if unused > SHARED_RUNTIME_KEPT_S:
                shutil.rmtree(path, ignore_errors=True)


# numpy's linear algebra starts a thread per core when numpy is imported, which a worker
# does after its process limit is set (64 for a user of its own, design note 101 for the
# grader's own user): one thread, whatever the machine.
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _worker_environment(slot: Slot) -> dict:
    """What a worker of another user inherits: a path, a locale, and a home and a
    temporary folder in its slot (none of the grader's variables), and one thread for
    numpy's linear algebra."""
    environment = {"PATH": os.environ.get("PATH", os.defpath), "HOME": slot.tmp}
    environment["TMPDIR"] = slot.tmp
    for name in ("LANG", "LC_ALL", "LC_CTYPE"):
        if name in os.environ:
            environment[name] = os.environ[name]
    environment.update(SINGLE_THREADED)
    return environment


class Worker:
    """A worker process for one agent folder, restarted after it fails.

    Requests go to the worker's stdin and responses come from its stdout, both pipes
    that the worker moves to private descriptors before any agent code runs (its fds 0
    and 1 then point at the null device, and what agent code prints is captured), so the
    same channel works on every platform. As root, the worker takes a slot (a user of
    its own and a private folder, :mod:`autograder.sandbox.slot`), works on copies of
    the agent folder and of the framework there, and gives up root for the slot's user
    once it has loaded what it needs."""

    def __init__(self, agent_dir: str, limits: Limits | None = None):
        self.limits = limits or Limits()
        self.platform = isolation.current()
        self.original_dir = os.path.abspath(agent_dir)
        self.agent_dir = self.original_dir
        self.framework = ROOT  # where the worker imports the framework from
        self.user = None  # (uid, gid) the worker runs as; None: the grader's
        self.slot: Slot | None = None
        user = self.limits.drop_to_user
        if user and gives_up_root(self.limits, self.platform) and os.path.isdir(self.original_dir):
            hide_project()
            self.slot = take_slot(user)
        if self.slot is not None:
            try:
                name = os.path.basename(os.path.normpath(self.original_dir)) or "submission"
                readable_folder(os.path.join(self.slot.folder, "agent"))
                self.agent_dir = os.path.join(self.slot.folder, "agent", name)
                self.slot.skipped = copy_submission(self.original_dir, self.agent_dir)
                self.framework = self._framework_for(self.slot)
            except BaseException as error:
                self.slot.close()
                if isinstance(error, OSError):  # a full disk, say: the grader's fault
                    raise GraderError(
                        "the grader could not prepare its worker's folder (the submission's "
                        f"and the framework's copies): {error}; nothing was graded",
                        shown(self.original_dir),
                    ) from None
                raise
            self.user = (self.slot.uid, self.slot.gid)
        self.process: subprocess.Popen[bytes] | None = None
        self._requests: IO[bytes] | None = None
        # (kind, message, when it came): a new queue per worker
        self._responses: queue.Queue[tuple[str, Any, float]] = queue.Queue()
        self._stderr: _Tail | None = None
        self._cpu_limit: float | None = None
        # While the grader adds up the time of the test's processes (None: it does not):
        # the worker's own CPU seconds when the request was sent, and the time of any
        # stray then (the last test's, stopped but perhaps still ending).
        self._cpu_base: tuple[float, dict] | None = None
        self._stopped_strays = False  # whether the last test's end stopped any
        self._tree_next = 0.0  # when the grader adds them up next (time.monotonic())
        self._job: Any = None  # isolation.windows_job's (Windows)
        self._watch: isolation.MemoryWatch | None = None
        self.enforced: set[str] | None = None  # what the last worker said it enforces
        self.loading = None  # the agent file the worker said it is loading, if any
        self._ahead: _Ahead | None = None  # a request sent before it was asked for
        # suspect: whether agent code may have run in the worker before the answer the
        # last call returned (a request sent to that process before it, or agent code
        # loading during it): a claim in that answer is then the agent's word, not the
        # framework's. The worker's own answers only; the grader's errors are its own.
        self._requests_sent = 0
        self._agent_loaded = False
        self.suspect = False

    @staticmethod
    def _framework_for(slot: Slot) -> str:
        """Where the slot's worker imports the framework from: the shared copy for a
        private slot on Linux (reached through a descriptor), else a copy of its own
        in the slot's folder."""
        if slot.private and slot.lock_folder and os.path.isdir("/proc/self/fd"):
            return shared_framework(slot.lock_folder)
        return framework_copy(os.path.join(slot.folder, RUNTIME))

    def _start(self) -> None:
        self._stopped_strays = False  # a new worker: no stray of its own yet
        self._requests_sent, self._agent_loaded = 0, False
        if os.path.basename(self.framework).startswith(SHARED_RUNTIME):
            try:
                os.utime(self.framework)  # still in use, at every (re)start: not pruned
            except OSError:
                pass
        settings = self.limits.settings()
        settings["user"] = self.user
        settings["site"] = list(site_folders())
        settings.update(self.platform.worker_settings)
        arguments = [sys.executable, "-I", "-S", "-c", _BOOT, self.framework, self.agent_dir]
        arguments.append(json.dumps(settings))
        options: dict[str, Any] = {}
        if self.platform.process_groups:
            options["start_new_session"] = True
        elif sys.platform == "win32":  # pragma: no cover - Windows only
            options["creationflags"] = subprocess.CREATE_NEW_PROCESS_GROUP
        if self.slot is not None:
            options["env"] = _worker_environment(self.slot)
        else:
            options["env"] = {**os.environ, **SINGLE_THREADED}
        try:
            self.process = process = subprocess.Popen(
                arguments,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                cwd=self.agent_dir,
                **options,
            )
        except OSError as error:  # the grader's trouble, never the submission's
            why = f"could not start a worker process ({error})"
            if isinstance(error, BlockingIOError):
                why += ": this user or the machine is at its limit of processes; try again"
            raise WorkerStartError(why) from None
        self._job = None
        self._ahead = None
        if self.platform.job_objects:  # pragma: no cover - Windows only
            self._job = isolation.windows_job(
                process.pid, self.limits.memory_mb, self.limits.processes
            )
        self._watch = None
        self.enforced = None
        self._requests = process.stdin
        self._stderr = _Tail(process.stderr)
        self._responses = queue.Queue()
        threading.Thread(target=_pump, args=(process.stdout, self._responses), daemon=True).start()
        if self.slot is not None:  # while the worker boots, before any request is sent
            self.slot.remove_files_left()

    def _granted(self, worker_says: object) -> None:
        """Record what the new worker enforces, add what the grader enforces from outside,
        and start watching memory where nothing else limits it."""
        assert self.process is not None  # a started worker's hello
        said = worker_says if isinstance(worker_says, list) else []
        enforced = {name for name in said if isinstance(name, str)}
        if self.platform.process_groups:
            enforced.add(isolation.GROUP_KILL)
        if self._job is not None:
            enforced |= self._job.enforced
        if not self.limits.memory_mb:
            enforced.add(isolation.NO_MEMORY_LIMIT)
        elif not enforced & {isolation.ADDRESS_SPACE, isolation.JOB_MEMORY}:
            watch = isolation.MemoryWatch(self.process.pid)
            if watch.available:
                self._watch = watch
                enforced.add(isolation.WATCHED_MEMORY)
        self.enforced = enforced

    def note(self) -> str:
        """What this platform could not enforce on the worker, and what the copy of the
        submission left out (empty: nothing to say)."""
        notes = [] if self.enforced is None else [isolation.note(self.enforced)]
        if self.slot is not None and self.slot.skipped:
            left = [_one_line(entry) for entry in self.slot.skipped]  # names are the upload's
            shown = ", ".join(left[:10]) + (f" and {len(left) - 10} more" if len(left) > 10 else "")
            notes.append(f"the grader left out of the submission's copy: {shown}")
        return "; ".join(note for note in notes if note)

    def call(
        self,
        request: dict,
        timeout: float,
        cpu_s: float | None = None,
        on_progress=None,
        start_timeout: float = START_TIMEOUT_S,
        ahead=None,
    ) -> dict:
        """Send one request; the worker's response, or an error response of our own.

        The time limit starts when the worker is ready (a new one first says hello,
        within ``start_timeout``). ``on_progress(progress, elapsed_s)`` is called with
        each checked progress message (see :func:`channel.read_progress`) and at least
        every ``channel.PROGRESS_EVERY_S`` with None while the test runs. A request
        :meth:`send_ahead` sent is not sent again: its answer is awaited (by the clock of
        its sending). ``ahead()``, once the answer has come and the test's strays are
        stopped, may send the next test's request ahead, while the grader judges."""
        self.suspect = False
        sent_ahead, self._ahead = self._ahead, None
        if sent_ahead is not None and sent_ahead.request == request and self.process is not None:
            started = sent_ahead.started
            deadline = min(sent_ahead.deadline, time.monotonic() + timeout)
            self._cpu_limit = sent_ahead.cpu_s
            self._cpu_base = sent_ahead.cpu_base
            self._tree_next = started + TREE_WATCH_EVERY_S
        else:
            if sent_ahead is not None:
                self._drop(sent_ahead)
            failed = self.ready(start_timeout)
            if failed is not None:
                return failed
            self._cpu_limit = cpu_s if cpu_s is not None else timeout
            self.loading = None
            self._cpu_base = self._tree_base()
            started = time.monotonic()
            self._tree_next = started + TREE_WATCH_EVERY_S
            deadline = started + timeout  # writing the request counts too
            sent = self._send(dict(request, cpu_s=self._cpu_limit), deadline, timeout)
            if sent is not None:
                return sent
        while True:
            try:  # what came before the deadline counts, however late the grader looks
                kind, response, came = self._responses.get_nowait()
            except queue.Empty:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    self.stop()
                    return self._timed_out(timeout)
                wait = remaining
                if self._watch is not None:
                    wait = min(wait, self._watch.every)
                if self._cpu_base is not None:
                    wait = min(wait, TREE_WATCH_EVERY_S)
                if on_progress is not None:
                    wait = min(wait, channel.PROGRESS_EVERY_S)
                try:
                    kind, response, came = self._responses.get(timeout=wait)
                except queue.Empty:
                    over = self._over_a_watch()
                    if over is not None:
                        return over
                    if on_progress is not None:
                        on_progress(None, time.monotonic() - started)
                    continue
            if came > deadline:
                self.stop()
                return self._timed_out(timeout)
            if kind == "closed":
                return self._died()
            if kind == "malformed" or not isinstance(response, dict):
                self.stop()
                return _error("malformed", f"the worker's answer cannot be read ({response})")
            if "hello" in response:  # only a new worker's first message counts
                continue
            if channel.is_progress(response):  # the agent's word: checked, never scored
                over = self._over_a_watch()  # however often progress comes
                if over is not None:
                    return over
                progress = channel.read_progress(response)
                if progress is not None:
                    if "loading" in progress:
                        self.loading = progress["loading"]
                        self._agent_loaded = True
                    elif "loaded" in progress:
                        self.loading = None
                    if on_progress is not None:
                        on_progress(progress, time.monotonic() - started)
                continue
            try:
                response = answer_bounds(response, self.limits.output_chars)
            except ValueError as error:
                return _error("malformed", f"the answer of agent code is {error}")
            self._end_of_test(response)
            # The worker's own answer: one that agent code may have written, if any ran
            # in this process before it (the framework's own failures are told before
            # the first agent file of a request loads).
            self.suspect = self._requests_sent > 1 or self._agent_loaded
            if ahead is not None and response.get("ok") is True:
                ahead()
            return response

    def send_ahead(self, request: dict, timeout: float, cpu_s: float | None = None) -> None:
        """Send ``request`` now, before :meth:`call` asks for it, to a worker that is
        ready and idle: it runs while the grader judges the last answer. The worker sees
        the requests in the same order either way; its time limits start now. Nothing is
        sent where the grader watches the worker's memory (it watches only in
        :meth:`call`), or when the request cannot be written (the next call starts a new
        worker, as it would have)."""
        process = self.process
        if self._ahead is not None or self._watch is not None or self.enforced is None:
            return
        if process is None or process.poll() is not None:
            return
        cpu = cpu_s if cpu_s is not None else timeout
        base = self._tree_base()
        started = time.monotonic()
        deadline = started + timeout
        self.loading = None
        if self._send(dict(request, cpu_s=cpu), deadline, timeout) is None:
            self._ahead = _Ahead(request, started, deadline, cpu, base)
        else:
            self.stop()

    def _drop(self, sent: _Ahead) -> None:
        """Wait for the answer to a request sent ahead that no call asked for, and drop
        it (stopping the test's strays); a worker that does not answer in time, or whose
        test's processes pass its CPU limit (the watch of :meth:`call`), is stopped."""
        self._cpu_limit, self._cpu_base = sent.cpu_s, sent.cpu_base
        self._tree_next = sent.started + TREE_WATCH_EVERY_S
        while True:
            wait = max(0.0, sent.deadline - time.monotonic())
            if self._cpu_base is not None:
                wait = min(wait, TREE_WATCH_EVERY_S)
            try:
                kind, message, came = self._responses.get(timeout=wait)
            except queue.Empty:
                if time.monotonic() >= sent.deadline:
                    self.stop()
                    return
                if self._over_a_watch() is not None:  # it stopped the worker
                    return
                continue
            if came > sent.deadline or kind != "message" or not isinstance(message, dict):
                self.stop()
                return
            if "hello" in message or channel.is_progress(message):
                if self._over_a_watch() is not None:
                    return
                continue
            self._end_of_test({})
            return

    def start(self) -> None:
        """Start a worker process now, if none runs, without waiting for it: it boots
        while the grader does other work (reads the test files); the first request
        waits for its hello (:meth:`ready`)."""
        if self.process is None or self.process.poll() is not None:
            self._start()

    def ready(self, start_timeout: float = START_TIMEOUT_S) -> dict | None:
        """Start a worker if none runs and wait for its hello: None when it is ready,
        else the error response that says why not."""
        if self.process is not None and self.enforced is None:
            return self._await_hello(start_timeout)  # started early: no hello read yet
        if self.process is not None and self.process.poll() is None:
            return None
        self._start()
        return self._await_hello(start_timeout)

    @property
    def limits_cpu_time(self) -> bool:
        """Whether the running worker enforces a CPU-time limit per test."""
        return self.enforced is not None and isolation.CPU_TIME in self.enforced

    def _over_a_watch(self) -> dict | None:
        """The error of a test past a limit the grader watches from outside (the memory
        of a portable worker, the CPU time of the test's processes), the worker stopped;
        else None. Each watch looks at most as often as it is meant to."""
        if self._watch is not None and self._watch.over(self.limits.memory_mb << 20):
            self.stop()
            return _error(
                "memory_limit",
                f"the agent used more than the memory limit of {self.limits.memory_mb} MB "
                "(the grader stopped it)",
            )
        now = time.monotonic()
        if self._cpu_base is None or now < self._tree_next:
            return None
        self._tree_next = now + TREE_WATCH_EVERY_S
        if not self._tree_over():
            return None
        limit = self._cpu_limit
        self.stop()
        message = (
            f"the agent used more than the CPU time limit of {limit:g} s, counting the "
            "processes it started (the grader stopped them all)"
        )
        if self.loading:
            message += f" while loading {self.loading}.py"
        return _error("cpu_limit", message, loading=self.loading)

    def _tree_base(self) -> tuple[float, dict] | None:
        """Where the grader adds up the CPU time of a test's processes (a worker that
        limits its own CPU time, on Linux): the worker's own CPU seconds now, and the
        time of its strays (none but after a test whose strays were stopped: a killed
        process may still be ending, its time growing, when the next request goes).
        Else None."""
        if self.process is None or not self.limits_cpu_time or not self.platform.process_groups:
            return None
        if not self._stopped_strays:
            own = isolation.process_cpu(self.process.pid)
            return None if own is None else (own, {})
        return isolation.tree_cpu(self.process.pid)

    def _tree_over(self) -> bool:
        """Whether the processes agent code started during the test, with the worker,
        used more CPU time than the test's limit. The worker's own limit counts only its
        own time, so a fork bomb's children took the CPU until the wall clock's guard.
        Counted: the worker's own time since the request, and that of its strays while
        they live (the processes of earlier tests were stopped when those ended)."""
        process = self.process
        if self._cpu_base is None or self._cpu_limit is None or process is None:
            return False
        found = isolation.tree_cpu(process.pid)
        if found is None:
            return False
        own, strays = found
        own_before, before = self._cpu_base
        others = sum(max(0.0, used - before.get(key, 0.0)) for key, used in strays.items())
        return others > 0 and own - own_before + others > self._cpu_limit

    def _await_hello(self, limit: float) -> dict | None:
        """Wait for a new worker's hello (None), or say why it did not come (an error)."""
        deadline = time.monotonic() + limit
        while True:
            try:
                kind, message, _came = self._responses.get(
                    timeout=max(0.0, deadline - time.monotonic())
                )
            except queue.Empty:
                self.stop()
                return _error(
                    "framework", f"the grader's worker process did not start within {limit:g} s"
                )
            if kind == "closed":
                return self._died()
            if kind == "malformed" or not isinstance(message, dict) or "hello" not in message:
                self.stop()
                return _error("framework", f"the worker did not start as it should ({message})")
            self._granted(message.get("enforced"))
            if message.get("failed"):
                self.stop()
                return _error("framework", _cannot_run(str(message["failed"])))
            return None

    def _timed_out(self, timeout: float) -> dict:
        """The error of a test that ran out of time on the clock."""
        cpu_limit = timeout if self._cpu_limit is None else self._cpu_limit
        cpu_only = cpu_limit < timeout  # CPU time limits, the clock guards
        if cpu_only:
            message = (
                f"no answer within {timeout:g} s on the clock (the time limit of "
                f"{cpu_limit:g} s is CPU time)"
            )
        else:
            message = f"no answer within the time limit of {timeout:g} s"
        if self.loading:
            message += f" while loading {self.loading}.py (an endless loop at import?)"
        elif cpu_only:
            message += ": waiting for what never comes, or an endless loop on a busy machine"
        else:
            message += " (an endless loop, or far too slow)"
        return _error("timeout", message, loading=self.loading)

    def _send(self, request: dict, deadline: float, timeout: float) -> dict | None:
        """Write the request before ``deadline`` (a worker that stopped reading, with its
        pipe made small, would block a plain write forever): None once written, else the
        error response."""
        self._requests_sent += 1
        if os.name == "posix":
            return self._send_without_thread(request, deadline, timeout)
        done, failed = threading.Event(), []

        def write():
            try:
                channel.send(self._requests, request)
            except (OSError, ValueError) as error:  # a closed pipe: the worker died
                failed.append(error)
            finally:
                done.set()

        threading.Thread(target=write, daemon=True).start()
        if not done.wait(max(0.0, deadline - time.monotonic())):
            self.stop()  # closing the pipe ends the write
            return self._timed_out(timeout)
        return self._died() if failed else None

    def _send_without_thread(self, request: dict, deadline: float, timeout: float):
        """POSIX: :meth:`_send` with the pipe's end made non-blocking, waiting in select
        for room, without a thread per request."""
        import select

        assert self._requests is not None  # a started worker's pipe
        data = memoryview(channel.encode(request))
        try:
            fd = self._requests.fileno()
            os.set_blocking(fd, False)
            while data:
                try:
                    data = data[os.write(fd, data) :]
                except BlockingIOError:
                    remaining = deadline - time.monotonic()
                    if remaining <= 0 or not select.select([], [fd], [], remaining)[1]:
                        self.stop()  # a worker that stopped reading
                        return self._timed_out(timeout)
        except (OSError, ValueError):  # a closed pipe: the worker died
            return self._died()
        return None

    def _end_of_test(self, response: dict) -> None:
        """Stop whatever agent code started during the test (POSIX); the test's output
        says so."""
        if not self.platform.process_groups or self.process is None:
            return
        if not isolation.CHEAP_PROCESS_TABLE and not response.get("children"):
            return  # macOS: listing processes costs a ps; orphans go when grading ends
        count = isolation.stop_strays(self.process.pid)
        self._stopped_strays = count > 0
        if count:
            were = (
                "processes your code started were" if count > 1 else "process your code started was"
            )
            note = f"({count} {were} stopped when the test ended)"
            output = response.get("output") or ""
            response["output"] = (output + "\n" if output else "") + note

    def _died(self) -> dict:
        code = None
        if self.process is not None:
            try:
                code = self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        detail = isolation.exit_description(code)
        tail = self._stderr_tail()
        self.stop()
        name = isolation.signal_name(code)
        if name in ("SIGXCPU", "SIGPROF"):  # the CPU-time rlimit, or the timer to the tick
            message = f"the agent used more than the CPU time limit of {self._cpu_limit:g} s"
            if self.loading:
                message += f" while loading {self.loading}.py (an endless loop at import?)"
            else:
                message += " (an endless loop, or far too slow)"
            return _error("cpu_limit", message, loading=self.loading)
        if name == "SIGXFSZ":
            return _error(
                "file_limit",
                f"the agent wrote more than the file size limit of {self.limits.file_mb} MB",
            )
        if self.enforced is None:  # no hello: it died before any agent code ran
            message = f"the grader's worker process could not start ({detail})"
            if "memory" in tail.lower() or "failed to map segment" in tail:
                message += f"; the memory limit of {self.limits.memory_mb} MB is too low"
            if tail:
                message += f"; its last words: {tail[-300:]}"
            return _error("framework", message)
        message = f"the agent's process ended during the test ({detail})"
        if tail:
            message += f"; its last words: {tail[-300:]}"
        return _error("worker_died", message)

    def _stderr_tail(self) -> str:
        return "" if self._stderr is None else self._stderr.text()

    def stop(self) -> None:
        process, self.process = self.process, None
        self._ahead = None
        private = self.slot is not None and self.slot.private
        if process is not None and process.poll() is None:
            if self.platform.process_groups and not private:  # before they are lost
                isolation.stop_strays(process.pid)
            _kill(process, self.platform)
        if private:  # all of its user's processes, wherever they are (strays included)
            assert self.slot is not None
            isolation.stop_user(self.slot.uid)
        job, self._job = self._job, None
        if job is not None:  # pragma: no cover - Windows only
            job.close()
        self._watch = None
        if self._requests is not None:
            try:
                self._requests.close()
            except OSError:
                pass
        self._requests = None
        self._stderr = None

    def close(self) -> None:
        """Stop the worker and end its slot (processes, files, folder, user id)."""
        self.stop()  # a private slot's processes too, all of them
        slot, self.slot = self.slot, None
        if slot is not None:
            slot.close(stopped=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _one_line(text: str) -> str:
    """A file name in a note: on one line, whatever characters the upload gave it."""
    return text.replace("\n", "\\n").replace("\t", "\\t")


class _Ahead:
    """A request :meth:`Worker.send_ahead` sent: what, when, its deadline, its CPU limit,
    the worker's CPU time then (or None)."""

    __slots__ = ("request", "started", "deadline", "cpu_s", "cpu_base")

    def __init__(
        self,
        request: dict,
        started: float,
        deadline: float,
        cpu_s: float,
        cpu_base: tuple[float, dict] | None,
    ):
        self.request = request
        self.started = started
        self.deadline = deadline
        self.cpu_s = cpu_s
        self.cpu_base = cpu_base


class _Tail:
    """The last bytes the worker wrote to its stderr (a pipe read in a thread, so that
    nothing agent code writes there can fill a disk); read when the worker dies."""

    def __init__(self, stream, keep: int = 4096):
        self.keep = keep
        self.data = bytearray()
        self.ended = threading.Event()
        threading.Thread(target=self._read, args=(stream,), daemon=True).start()

    def _read(self, stream) -> None:
        try:
            while True:
                chunk = stream.read1(65536)
                if not chunk:
                    break
                self.data += chunk
                if len(self.data) > self.keep:
                    del self.data[: -self.keep]
        except (OSError, ValueError):
            pass
        finally:
            self.ended.set()
            stream.close()

    def text(self, wait: float = 0.5) -> str:
        self.ended.wait(wait)  # a process the agent started may hold the pipe open
        tail = bytes(self.data[-400:]).decode("utf-8", "replace")
        return tail.strip().replace("\n", " | ")


def _cannot_run(problem: str) -> str:
    return (
        "the grader's worker cannot reach what it needs as the unprivileged user it runs "
        f"as ({problem[:1500]}); grade as a user other than root, or install Python and "
        "the project where every user may read them"
    )


def _error(error_class: str, message: str, **more) -> dict:
    error = {"class": error_class, "message": message}
    error.update({key: value for key, value in more.items() if value is not None})
    return {"ok": False, "error": error}


def _pump(stream, sink: queue.Queue) -> None:
    """Read the worker's messages into ``sink`` as ``(kind, message, when it came)``:
    ``"message"``, then ``"malformed"`` (with the reason) or ``"closed"`` when reading
    ends."""
    try:
        while True:
            message = channel.receive(stream)
            sink.put(("message", message, time.monotonic()))
    except (channel.ChannelClosed, OSError):
        sink.put(("closed", None, time.monotonic()))
    except Exception as error:  # not JSON, too large, nested past the decoder's depth
        sink.put(("malformed", f"{type(error).__name__}: {str(error)[:200]}", time.monotonic()))
    finally:
        stream.close()


# The shape of an answer the grader reads at all (the kinds check the rest).
ANSWER_DEPTH = 24  # lists and objects inside one another
ANSWER_ITEMS = 1_000_000
TEXT_CHARS = 10_000  # any string but the output
MESSAGE_CHARS = 4_000  # an error's message or traceback


def answer_bounds(message: dict, output_chars: int) -> dict:
    """``message`` with every string made safe for every report (a lone surrogate, which
    no report could encode, becomes U+FFFD) and cut to its bound; ValueError when it is
    nested too deep or holds too much. Walks without recursion, changing it in place."""
    if not _within_bounds(message, output_chars):
        _bound_walk(message, output_chars)
    return _bound_error_texts(message)


def _bound_walk(message: dict, output_chars: int) -> None:
    """:func:`answer_bounds`'s changes to every string of ``message``, and its errors."""
    stack = [(message, 1)]
    count = 0
    while stack:
        container, depth = stack.pop()
        if depth > ANSWER_DEPTH:
            raise ValueError(f"nested deeper than {ANSWER_DEPTH} levels")
        count += len(container)
        if count > ANSWER_ITEMS:
            raise ValueError(f"larger than {ANSWER_ITEMS} items")
        if isinstance(container, dict):
            if any(len(name) > 200 or not name.isascii() for name in container):
                cleaned = {clean_text(name, 200): item for name, item in container.items()}
                container.clear()
                container.update(cleaned)
            pairs = container.items()
        else:
            pairs = enumerate(container)
        changed = []
        for key, value in pairs:
            kind = type(value)
            if kind is str:
                limit = (
                    output_chars + 1000 if container is message and key == "output" else TEXT_CHARS
                )
                if len(value) > limit or not value.isascii():
                    changed.append((key, clean_text(value, limit)))
            elif kind is list or kind is dict:
                stack.append((value, depth + 1))
        for key, value in changed:
            container[key] = value


def _bound_error_texts(message: dict) -> dict:
    error = message.get("error")
    if isinstance(error, dict):
        for name in ("message", "traceback"):
            if isinstance(error.get(name), str):
                error[name] = clean_text(error[name], MESSAGE_CHARS)
    return message


def _within_bounds(message: dict, output_chars: int) -> bool:
    """Whether :func:`answer_bounds`'s walk would neither change ``message`` nor refuse
    it: nesting and size within bounds, every name and string ASCII and within its
    bound. The usual answer, looked at level by level at half the cost of that walk
    (which makes the changes, and the error, when this says no)."""
    count = len(message)
    below = []
    for name, value in message.items():
        if len(name) > 200 or not name.isascii():
            return False
        kind = type(value)
        if kind is str:
            limit = output_chars + 1000 if name == "output" else TEXT_CHARS
            if len(value) > limit or not value.isascii():
                return False
        elif kind is list or kind is dict:
            below.append(value)
    depth = 2
    while below:
        if depth > ANSWER_DEPTH:
            return False
        level, below = below, []
        for container in level:
            count += len(container)
            if type(container) is dict:
                for name in container:
                    if len(name) > 200 or not name.isascii():
                        return False
                container = container.values()
            for value in container:
                kind = type(value)
                if kind is list or kind is dict:
                    below.append(value)
                elif kind is str and (len(value) > TEXT_CHARS or not value.isascii()):
                    return False
        if count > ANSWER_ITEMS:
            return False
        depth += 1
    return True


def clean_text(text: str, limit: int) -> str:
    """``text`` cut to ``limit`` characters (saying how much was dropped), with lone
    surrogates replaced: every report can then encode it."""
    if len(text) > limit:
        text = text[:limit] + f"... ({len(text) - limit} more characters dropped)"
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        text = text.encode("utf-16", "surrogatepass").decode("utf-16", "replace")
    return text


def _kill(process, platform: isolation.Platform) -> None:
    if platform.process_groups:
        import signal

        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            process.kill()
    else:
        process.kill()
    wait_for_end(process, 5.0)


def wait_for_end(process, timeout: float) -> None:
    """Wait until ``process`` has ended and is reaped, at most ``timeout`` seconds. Where a
    process descriptor can say when it ends (Linux), that is the moment; Popen.wait with
    a timeout polls with sleeps that double (0.5 ms, 1, 2, 4...), which cost a grade's
    end a few milliseconds more than the worker takes to die (design note 94)."""
    if process.poll() is None and hasattr(os, "pidfd_open"):
        try:
            descriptor = os.pidfd_open(process.pid)
        except OSError:  # ended and reaped already, or no such call in this kernel
            descriptor = None
        if descriptor is not None:
            import select

            try:
                select.select([descriptor], [], [], timeout)
            finally:
                os.close(descriptor)
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:  # pragma: no cover
        pass
