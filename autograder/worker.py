"""Agent code runs here, in a separate process, never in the grader's.

Grader side: :class:`Worker` starts a fresh interpreter (``python -I``: no user site, no
environment variables, no working folder on the path), sends it requests over one pipe
and reads responses from another; neither pipe is the worker's stdout. A response that
does not come within the timeout, or a worker that dies, becomes a failure of that test;
the next request gets a new worker.

Worker side: :func:`serve` loads agent files with :mod:`environments.loading` (the
support modules always the trusted ones), runs the kind's ``work`` function, captures
what agent code prints, and turns anything it raises into a structured error.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from dataclasses import asdict, dataclass

from autograder import isolation, protocol
from autograder.paths import REFERENCE_DIR, ROOT, TEST_DIR

OUTPUT_LIMIT = 8000  # characters of an agent's printed output kept per request

_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from autograder.worker import serve; "
    "serve(sys.argv[2], sys.argv[3])"
)

# Modules a worker imports before it gives up its privileges (as root), so that agent
# code can use them even when the interpreter lives in a folder other users cannot read.
PRELOAD = (
    "autograder.kinds._common",
    "autograder.kinds._passive",
    "environments.gridworld",
    "environments.crawler",
    "pymunk",
    "numpy",
    "environments.classic.util",
    "environments.classic.learningAgents",
    "environments.classic.featureExtractors",
    "collections",
    "itertools",
    "functools",
    "heapq",
    "math",
    "random",
    "copy",
    "fractions",
    "statistics",
    "operator",
    "bisect",
)


@dataclass
class Limits:
    """What a worker may use. ``cpu_s`` and ``timeout_s`` are per test (the CPU limit
    defaults to the time limit); memory is the address space of the worker; files, the
    largest file it may write; output, the characters of printed output kept per test."""

    memory_mb: int = 3072
    file_mb: int = 64
    output_chars: int = OUTPUT_LIMIT
    processes: int = 64  # only enforced for the unprivileged worker user
    drop_to_user: str | None = "nobody"  # when the grader runs as root

    def worker_user(self, platform: isolation.Platform | None = None):
        """``(uid, gid)`` the worker should run as, or None."""
        platform = platform or isolation.current()
        if platform.portable or os.name == "nt" or not hasattr(os, "geteuid"):
            return None
        if os.geteuid() != 0 or not self.drop_to_user:
            return None
        import pwd

        try:
            entry = pwd.getpwnam(self.drop_to_user)
        except KeyError:
            return None
        return entry.pw_uid, entry.pw_gid


def protect_instructor_files() -> None:
    """As root: make reference/ and test_cases/ readable by root alone, so that a worker
    running as another user cannot read the reference or stored expectations."""
    if os.name == "nt" or os.geteuid() != 0:
        return
    for folder in (REFERENCE_DIR, TEST_DIR):
        try:
            if os.path.isdir(folder) and os.stat(folder).st_uid == 0:
                os.chmod(folder, 0o700)
        except OSError:
            pass


def sandbox_copy(agent_dir: str) -> str:
    """A copy of the agent folder's files that another user can read (as root)."""
    base = tempfile.mkdtemp(prefix="rlgrade-")
    os.chmod(base, 0o755)
    target = os.path.join(base, os.path.basename(os.path.normpath(agent_dir)))
    shutil.copytree(
        agent_dir,
        target,
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
        symlinks=False,
        ignore_dangling_symlinks=True,
    )
    for folder, _dirs, files in os.walk(target):
        os.chmod(folder, 0o755)
        for name in files:
            os.chmod(os.path.join(folder, name), 0o644)
    return target


# ----------------------------------------------------------------------------------
# Grader side
# ----------------------------------------------------------------------------------
class Worker:
    """A worker process for one agent folder, restarted after it fails.

    Requests go to the worker's stdin and responses come from its stdout, both pipes
    that the worker moves to private descriptors before any agent code runs (its fds 0
    and 1 then point at the null device, and what agent code prints is captured), so the
    same channel works on every platform. As root, the worker works on a copy of the
    agent folder and gives up root for ``limits.drop_to_user`` once it has loaded the
    framework."""

    def __init__(self, agent_dir: str, limits: Limits | None = None):
        self.limits = limits or Limits()
        self.platform = isolation.current()
        self.user = self.limits.worker_user(self.platform)
        self.original_dir = os.path.abspath(agent_dir)
        self._sandbox = None
        if self.user is not None and os.path.isdir(self.original_dir):
            protect_instructor_files()
            self.agent_dir = sandbox_copy(self.original_dir)
            self._sandbox = os.path.dirname(self.agent_dir)
        else:
            self.agent_dir = self.original_dir
        self.process = None
        self._requests = None
        self._responses = None
        self._stderr = None
        self._cpu_limit = None
        self._job = None
        self._watch = None
        self.enforced: set[str] | None = None  # what the last worker said it enforces

    def _start(self) -> None:
        settings = asdict(self.limits)
        settings["user"] = self.user
        settings.update(self.platform.worker_settings)
        arguments = [sys.executable, "-I", "-c", _BOOT, ROOT, self.agent_dir, json.dumps(settings)]
        options = {}
        if self.platform.process_groups:
            options["start_new_session"] = True
        elif os.name == "nt":  # pragma: no cover - Windows only
            options["creationflags"] = subprocess.CREATE_NEW_PROCESS_GROUP
        self.process = subprocess.Popen(
            arguments,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            cwd=self.agent_dir,
            **options,
        )
        self._job = None
        if self.platform.job_objects:  # pragma: no cover - Windows only
            self._job = isolation.windows_job(
                self.process.pid, self.limits.memory_mb, self.limits.processes
            )
        self._watch = None
        self.enforced = None
        self._requests = self.process.stdin
        self._stderr = _Tail(self.process.stderr)
        self._responses = queue.Queue()
        threading.Thread(
            target=_pump, args=(self.process.stdout, self._responses), daemon=True
        ).start()

    def _granted(self, worker_says: list) -> None:
        """Record what the new worker enforces, add what the grader enforces from outside,
        and start watching memory where nothing else limits it."""
        enforced = set(worker_says)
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
        """What this platform could not enforce on the worker (empty: everything)."""
        return "" if self.enforced is None else isolation.note(self.enforced)

    def call(self, request: dict, timeout: float, cpu_s: float | None = None) -> dict:
        """Send one request; the worker's response, or an error response of our own."""
        if self.process is None or self.process.poll() is not None:
            self._start()
        self._cpu_limit = cpu_s if cpu_s is not None else timeout
        request = dict(request, cpu_s=self._cpu_limit)
        try:
            protocol.send(self._requests, request)
        except (BrokenPipeError, OSError, ValueError):
            return self._died()
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.stop()
                return _error(
                    "timeout",
                    f"no answer within the time limit of {timeout:g} s "
                    "(an endless loop, or far too slow)",
                )
            try:
                wait = remaining if self._watch is None else min(remaining, self._watch.every)
                response = self._responses.get(timeout=wait)
            except queue.Empty:
                if self._watch is not None and self._watch.over(self.limits.memory_mb << 20):
                    self.stop()
                    return _error(
                        "memory_limit",
                        f"the agent used more than the memory limit of {self.limits.memory_mb}"
                        " MB (the grader stopped it)",
                    )
                continue
            if response is None:
                return self._died()
            if "hello" in response:  # only a new worker's first message counts
                if self.enforced is None:
                    self._granted(response.get("enforced", []))
                continue
            self._end_of_test(response)
            return response

    def _end_of_test(self, response: dict) -> None:
        """Stop whatever agent code started during the test (POSIX); the test's output
        says so."""
        if not self.platform.process_groups or self.process is None:
            return
        if not isolation.CHEAP_PROCESS_TABLE and not response.get("children"):
            return  # macOS: listing processes costs a ps; orphans go when grading ends
        count = isolation.stop_strays(self.process.pid)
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
        detail = _exit_description(code)
        tail = self._stderr_tail()
        self.stop()
        name = _signal_name(code)
        if name == "SIGXCPU":
            return _error(
                "cpu_limit",
                f"the agent used more than the CPU time limit of {self._cpu_limit:g} s",
            )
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
            return _error("worker_start", message)
        message = f"the agent's process ended during the test ({detail})"
        if tail:
            message += f"; its last words: {tail[-300:]}"
        return _error("worker_died", message)

    def _stderr_tail(self) -> str:
        return "" if self._stderr is None else self._stderr.text()

    def stop(self) -> None:
        process, self.process = self.process, None
        if process is not None and process.poll() is None:
            if self.platform.process_groups:  # before the worker dies and they lose it
                isolation.stop_strays(process.pid)
            _kill(process, self.platform)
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
        """Stop the worker and remove its sandbox."""
        self.stop()
        if self._sandbox is not None:
            shutil.rmtree(self._sandbox, ignore_errors=True)
            self._sandbox = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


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


def _error(error_class: str, message: str) -> dict:
    return {"ok": False, "error": {"class": error_class, "message": message}}


def _pump(stream, sink: queue.Queue) -> None:
    try:
        while True:
            sink.put(protocol.receive(stream))
    except (protocol.ChannelClosed, OSError, ValueError):
        sink.put(None)
    finally:
        stream.close()


def _kill(process, platform: isolation.Platform) -> None:
    if platform.process_groups:
        import signal

        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            process.kill()
    else:
        process.kill()
    try:
        process.wait(timeout=5)
    except subprocess.TimeoutExpired:  # pragma: no cover
        pass


def _signal_name(code):
    if code is None or code >= 0:
        return None
    import signal

    try:
        return signal.Signals(-code).name
    except ValueError:
        return None


def _exit_description(code) -> str:
    if code is None:
        return "it did not exit"
    if code < 0:
        import signal

        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"killed by {name}"
    status = isolation.WINDOWS_EXIT_CODES.get(code & 0xFFFFFFFF)
    if status is not None:
        return f"exit code {code & 0xFFFFFFFF:#010x}: {status}"
    return f"exit code {code}"


# ----------------------------------------------------------------------------------
# Worker side
# ----------------------------------------------------------------------------------
class StudentError(Exception):
    """A problem with agent code found by the worker (not an exception it raised)."""

    def __init__(self, error_class: str, message: str):
        self.error_class = error_class
        super().__init__(message)


class _Capture:
    """Stands in for sys.stdout and sys.stderr: keeps the first OUTPUT_LIMIT characters."""

    def __init__(self):
        self.parts = []
        self.kept = 0
        self.dropped = 0

    def write(self, text):
        text = str(text)
        room = OUTPUT_LIMIT - self.kept
        if room > 0:
            self.parts.append(text[:room])
            self.kept += min(room, len(text))
        self.dropped += max(0, len(text) - max(room, 0))
        return len(text)

    def flush(self):
        pass

    def isatty(self):
        return False

    def text(self) -> str:
        out = "".join(self.parts)
        if self.dropped:
            out += (
                f"\n... (the first {OUTPUT_LIMIT} characters are kept; "
                f"{self.dropped} more characters of output dropped)"
            )
        return out


class Context:
    """What a kind's ``work`` function gets: agent loading and a note of what runs now."""

    def __init__(self, agent_dir: str):
        self.agent_dir = agent_dir
        self.doing = None

    def load_class(self, module_name: str, class_name: str):
        cls = self.load_attribute(module_name, class_name)
        if not isinstance(cls, type):
            shown = os.path.join(os.path.basename(self.agent_dir), f"{module_name}.py")
            raise StudentError("missing_class", f"{shown} defines no class {class_name}")
        return cls

    def load_function(self, module_name: str, name: str):
        function = self.load_attribute(module_name, name)
        if not callable(function):
            shown = os.path.join(os.path.basename(self.agent_dir), f"{module_name}.py")
            raise StudentError("missing_function", f"{shown} defines no function {name}()")
        return function

    def load_attribute(self, module_name: str, name: str):
        from environments import loading

        shown = os.path.join(os.path.basename(self.agent_dir), f"{module_name}.py")
        self.doing = f"loading {shown}"
        try:
            module = loading.load_agent_module(self.agent_dir, module_name)
        except loading.AgentFileMissing:
            raise StudentError("file_not_found", f"file not found: {shown}") from None
        except SyntaxError as error:
            line = f", line {error.lineno}" if error.lineno else ""
            text = f": {error.text.strip()}" if error.text else ""
            raise StudentError(
                "syntax_error", f"{shown}{line}: {type(error).__name__}: {error.msg}{text}"
            ) from None
        self.doing = None
        return getattr(module, name, None)

    def call(self, doing: str, function, *args):
        self.doing = doing
        result = function(*args)
        self.doing = None
        return result


_PORTABLE = False  # set by serve(): use only what Windows offers (no resource limits)


def _resource_module():
    if _PORTABLE:
        return None
    try:
        import resource
    except ImportError:
        return None
    return resource


def _apply_limits(settings: dict) -> list[str]:
    """Memory and file-size limits for the whole worker; then, as root, give up root.
    Returns the names of the limits that took (see :mod:`autograder.isolation`)."""
    enforced = []
    resource = _resource_module()
    if resource is not None:
        wanted = [(isolation.FILE_SIZE, "RLIMIT_FSIZE", settings["file_mb"])]
        if sys.platform != "darwin":  # macOS does not enforce an address-space limit
            wanted.append((isolation.ADDRESS_SPACE, "RLIMIT_AS", settings["memory_mb"]))
        for label, name, value in wanted:
            if hasattr(resource, name) and value:
                limit = int(value) * 1024 * 1024
                try:
                    resource.setrlimit(getattr(resource, name), (limit, limit))
                    enforced.append(label)
                except (ValueError, OSError):
                    pass
        if hasattr(resource, "RLIMIT_CPU"):
            enforced.append(isolation.CPU_TIME)
    user = settings.get("user")
    if user is not None:
        import importlib

        from autograder.kinds import KINDS
        from environments import classic

        classic.install()  # the project folder may be unreadable for the worker's user
        for module in PRELOAD + tuple(f"autograder.kinds.{kind}" for kind in KINDS):
            try:
                importlib.import_module(module)
            except ImportError:
                pass
        uid, gid = user
        os.setgroups([])
        os.setgid(gid)
        os.setuid(uid)
        enforced.append(isolation.OTHER_USER)
        if resource is not None and hasattr(resource, "RLIMIT_NPROC"):
            count = int(settings["processes"])
            resource.setrlimit(resource.RLIMIT_NPROC, (count, count))
            enforced.append(isolation.PROCESS_COUNT)
    return enforced


def _limit_cpu(seconds) -> None:
    """Allow ``seconds`` more CPU time from now (SIGXCPU ends the worker after that)."""
    resource = _resource_module()
    if not seconds or resource is None:
        return
    import math

    used = sum(os.times()[:2])
    soft = int(math.ceil(used + seconds))
    try:
        resource.setrlimit(resource.RLIMIT_CPU, (soft, soft + 2))
    except (ValueError, OSError):
        pass


def _reap() -> bool:
    """Collect the exit status of children that ended (the grader kills strays after a
    test); True when live children remain."""
    if not hasattr(os, "waitpid") or not hasattr(os, "WNOHANG"):
        return False
    while True:
        try:
            pid, _status = os.waitpid(-1, os.WNOHANG)
        except (ChildProcessError, OSError):
            return False
        if pid == 0:
            return True


def _take_channel():
    """The grader's pipes arrive as stdin and stdout. Move them to private descriptors
    (not inherited by processes agent code starts) and point fds 0 and 1 at the null
    device, so that nothing agent code prints or reads can touch the channel."""
    request_fd = os.dup(0)
    response_fd = os.dup(1)
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)
    os.dup2(null, 1)
    os.close(null)
    if os.name == "nt":  # pragma: no cover - no newline translation on the channel
        import msvcrt

        for fd in (request_fd, response_fd):
            msvcrt.setmode(fd, os.O_BINARY)
    sys.stdin = None
    return os.fdopen(request_fd, "rb"), os.fdopen(response_fd, "wb")


def serve(agent_dir: str, settings_json: str) -> None:
    requests, responses = _take_channel()
    settings = json.loads(settings_json)
    global OUTPUT_LIMIT, _PORTABLE
    OUTPUT_LIMIT = int(settings.get("output_chars", OUTPUT_LIMIT))
    _PORTABLE = bool(settings.get("portable"))
    if _PORTABLE:
        isolation.pretend_windows()
    enforced = _apply_limits(settings)
    if not _PORTABLE:
        isolation.become_subreaper()
    protocol.send(responses, {"hello": True, "enforced": enforced})
    context = Context(agent_dir)
    while True:
        try:
            request = protocol.receive(requests)
        except protocol.ChannelClosed:
            return
        _reap()
        _limit_cpu(request.get("cpu_s"))
        capture = _Capture()
        sys.stdout = sys.stderr = capture
        started = time.perf_counter()
        try:
            result = _run(request, context)
            response = {"ok": True, "result": result}
        except BaseException as error:  # agent code may raise anything, even SystemExit
            response = {"ok": False, "error": _describe_error(error, context)}
        finally:
            sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
        response["output"] = capture.text()
        response["duration_s"] = time.perf_counter() - started
        response["children"] = _reap()  # a hint for platforms where looking costs
        protocol.send(responses, response)


def _run(request: dict, context: Context):
    import importlib

    kind = importlib.import_module(f"autograder.kinds.{request['kind']}")
    context.doing = None
    return kind.work(request["payload"], context)


def _describe_error(error: BaseException, context: Context) -> dict:
    from environments.classic import util

    during = context.doing
    if isinstance(error, StudentError):
        return {"class": error.error_class, "message": str(error)}
    if isinstance(error, util.NotDefinedError):
        where = _student_where(error.filename, error.lineno, context.agent_dir)
        return {
            "class": "not_implemented",
            "method": error.method,
            "message": f"not implemented: {error.method} still calls "
            f"util.raiseNotDefined() ({where})",
        }
    frames = _student_frames(error, context.agent_dir)
    if isinstance(error, SystemExit):
        message = f"agent code called sys.exit({error.code!r})"
        error_class = "exit"
    elif isinstance(error, MemoryError):
        message = "agent code ran out of memory (MemoryError)"
        error_class = "memory"
    else:
        text = _safe_str(error)
        message = f"{type(error).__name__}: {text}" if text else type(error).__name__
        error_class = "exception"
    if during:
        message += f" (while {during})"
    return {"class": error_class, "message": message, "traceback": frames}


def _safe_str(error) -> str:
    try:
        text = str(error)
    except Exception:
        return ""
    return text if len(text) <= 300 else text[:297] + "..."


def _student_where(filename: str, lineno: int, agent_dir: str) -> str:
    name = os.path.join(os.path.basename(agent_dir), os.path.basename(filename))
    return f"{name}, line {lineno}"


def _student_frames(error: BaseException, agent_dir: str) -> str:
    """The traceback of ``error`` trimmed to the frames in the agent's own files."""
    lines = []
    prefix = os.path.normcase(os.path.abspath(agent_dir)) + os.sep
    for frame in traceback.extract_tb(error.__traceback__):
        if frame.filename.startswith("<"):
            continue
        if os.path.normcase(os.path.abspath(frame.filename)).startswith(prefix):
            where = _student_where(frame.filename, frame.lineno, agent_dir)
            lines.append(f"  {where}, in {frame.name}")
            if frame.line:
                lines.append(f"    {frame.line.strip()}")
    return "\n".join(lines[-12:])
