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

from autograder import protocol
from autograder.paths import REFERENCE_DIR, ROOT, TEST_DIR

OUTPUT_LIMIT = 8000  # characters of an agent's printed output kept per request

_BOOT = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from autograder.worker import serve; "
    "serve(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5])"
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

    def worker_user(self):
        """``(uid, gid)`` the worker should run as, or None."""
        if os.name == "nt" or not hasattr(os, "geteuid") or os.geteuid() != 0:
            return None
        if not self.drop_to_user:
            return None
        import pwd

        try:
            entry = pwd.getpwnam(self.drop_to_user)
        except KeyError:
            return None
        return entry.pw_uid, entry.pw_gid


def platform_note() -> str:
    """What isolation this platform cannot give, in a sentence (empty when all is there)."""
    missing = []
    try:
        import resource  # noqa: F401
    except ImportError:
        missing.append("CPU, memory and file-size limits (no 'resource' module)")
    if os.name == "nt":
        missing.append("killing the processes agent code starts")
    if not missing:
        return ""
    return "this platform cannot enforce " + " or ".join(missing) + "; the time limit applies"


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

    As root, the worker works on a copy of the agent folder and gives up root for the
    ``limits.drop_to_user`` account once it has loaded the framework."""

    def __init__(self, agent_dir: str, limits: Limits | None = None):
        self.limits = limits or Limits()
        self.user = self.limits.worker_user()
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

    def _start(self) -> None:
        request_read, request_write = os.pipe()
        response_read, response_write = os.pipe()
        self._stderr = tempfile.TemporaryFile()
        settings = asdict(self.limits)
        settings["user"] = self.user
        arguments = [sys.executable, "-I", "-c", _BOOT, ROOT, self.agent_dir, json.dumps(settings)]
        options = {}
        if os.name == "nt":  # pragma: no cover - exercised on Windows only
            import msvcrt

            handles = []
            for fd in (request_read, response_write):
                os.set_inheritable(fd, True)
                handles.append(str(msvcrt.get_osfhandle(fd)))
            arguments += ["h" + handles[0], "h" + handles[1]]
            options["close_fds"] = False
            options["creationflags"] = subprocess.CREATE_NEW_PROCESS_GROUP
        else:
            arguments += [str(request_read), str(response_write)]
            options["pass_fds"] = (request_read, response_write)
            options["start_new_session"] = True
        self.process = subprocess.Popen(
            arguments,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            cwd=self.agent_dir,
            **options,
        )
        os.close(request_read)
        os.close(response_write)
        self._requests = os.fdopen(request_write, "wb")
        responses = os.fdopen(response_read, "rb")
        self._responses = queue.Queue()
        threading.Thread(target=_pump, args=(responses, self._responses), daemon=True).start()

    def call(self, request: dict, timeout: float, cpu_s: float | None = None) -> dict:
        """Send one request; the worker's response, or an error response of our own."""
        if self.process is None or self.process.poll() is not None:
            self._start()
        self._cpu_limit = cpu_s if cpu_s is not None else timeout
        request = dict(request, cpu_s=self._cpu_limit)
        try:
            protocol.send(self._requests, request)
        except (BrokenPipeError, OSError):
            return self._died()
        try:
            response = self._responses.get(timeout=timeout)
        except queue.Empty:
            self.stop()
            return {
                "ok": False,
                "error": {
                    "class": "timeout",
                    "message": f"no answer within the time limit of {timeout:g} s "
                    "(an endless loop, or far too slow)",
                },
            }
        if response is None:
            return self._died()
        return response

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
            return {
                "ok": False,
                "error": {
                    "class": "cpu_limit",
                    "message": "the agent used more than the CPU time limit of "
                    f"{self._cpu_limit:g} s",
                },
            }
        if name == "SIGXFSZ":
            return {
                "ok": False,
                "error": {
                    "class": "file_limit",
                    "message": f"the agent wrote more than the file size limit of "
                    f"{self.limits.file_mb} MB",
                },
            }
        message = f"the agent's process ended during the test ({detail})"
        if tail:
            message += f"; its last words: {tail[-300:]}"
        return {"ok": False, "error": {"class": "worker_died", "message": message}}

    def _stderr_tail(self) -> str:
        if self._stderr is None:
            return ""
        try:
            self._stderr.seek(0, os.SEEK_END)
            size = self._stderr.tell()
            self._stderr.seek(max(0, size - 400))
            return self._stderr.read().decode("utf-8", "replace").strip().replace("\n", " | ")
        except (OSError, ValueError):
            return ""

    def stop(self) -> None:
        process, self.process = self.process, None
        if process is not None and process.poll() is None:
            _kill(process)
        for stream in (self._requests, self._stderr):
            if stream is not None:
                try:
                    stream.close()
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


def _pump(stream, sink: queue.Queue) -> None:
    try:
        while True:
            sink.put(protocol.receive(stream))
    except (protocol.ChannelClosed, OSError, ValueError):
        sink.put(None)
    finally:
        stream.close()


def _kill(process) -> None:
    if os.name == "nt":  # pragma: no cover
        process.kill()
    else:
        import signal

        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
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
            out += f"\n... ({self.dropped} more characters of output dropped)"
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


def _apply_limits(settings: dict) -> None:
    """Memory and file-size limits for the whole worker; then, as root, give up root."""
    try:
        import resource
    except ImportError:
        resource = None
    if resource is not None:
        for name, value in (
            ("RLIMIT_AS", settings["memory_mb"]),
            ("RLIMIT_FSIZE", settings["file_mb"]),
        ):
            if hasattr(resource, name) and value:
                limit = int(value) * 1024 * 1024
                try:
                    resource.setrlimit(getattr(resource, name), (limit, limit))
                except (ValueError, OSError):
                    pass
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
        if resource is not None and hasattr(resource, "RLIMIT_NPROC"):
            count = int(settings["processes"])
            resource.setrlimit(resource.RLIMIT_NPROC, (count, count))


def _limit_cpu(seconds) -> None:
    """Allow ``seconds`` more CPU time from now (SIGXCPU ends the worker after that)."""
    if not seconds:
        return
    try:
        import math
        import resource
    except ImportError:
        return
    used = sum(os.times()[:2])
    soft = int(math.ceil(used + seconds))
    try:
        resource.setrlimit(resource.RLIMIT_CPU, (soft, soft + 2))
    except (ValueError, OSError):
        pass


def serve(agent_dir: str, settings_json: str, request_fd: str, response_fd: str) -> None:
    requests = _open_fd(request_fd, "rb")
    responses = _open_fd(response_fd, "wb")
    sys.stdin = None
    settings = json.loads(settings_json)
    global OUTPUT_LIMIT
    OUTPUT_LIMIT = int(settings.get("output_chars", OUTPUT_LIMIT))
    _apply_limits(settings)
    context = Context(agent_dir)
    while True:
        try:
            request = protocol.receive(requests)
        except protocol.ChannelClosed:
            return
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
        protocol.send(responses, response)


def _open_fd(text: str, mode: str):
    if text.startswith("h"):  # pragma: no cover - Windows handles
        import msvcrt

        return os.fdopen(msvcrt.open_osfhandle(int(text[1:]), 0), mode)
    return os.fdopen(int(text), mode)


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
    prefix = os.path.abspath(agent_dir) + os.sep
    for frame in traceback.extract_tb(error.__traceback__):
        if frame.filename.startswith("<"):
            continue
        if os.path.abspath(frame.filename).startswith(prefix):
            where = _student_where(frame.filename, frame.lineno, agent_dir)
            lines.append(f"  {where}, in {frame.name}")
            if frame.line:
                lines.append(f"    {frame.line.strip()}")
    return "\n".join(lines[-12:])
