"""The worker's side: what runs in the worker process, around agent code.

:func:`serve` takes the channel off fds 0 and 1, sets the limits, gives up root (after
loading what agent code needs), then answers requests: it loads agent files with
:mod:`environments.loading` (the support modules always the trusted ones), runs the
kind's ``work`` function, captures what agent code prints and turns anything it raises
into a structured error. It imports nothing of the grader's side.
"""

from __future__ import annotations

import json
import os
import sys
import time

from autograder.errors import STUDENT_ERROR_CLASSES, StudentError
from autograder.sandbox import channel, isolation
from autograder.sandbox.limits import OUTPUT_CHARS

# Modules a root worker imports before it gives up its privileges where it cannot reach
# the interpreter's folders through descriptors afterwards (anywhere but Linux), so that
# agent code can use them even when the interpreter lives in a folder other users cannot
# read. On Linux nothing is preloaded: numpy is imported when agent code asks for it,
# pymunk when a crawler is built, each kind when a request first names it.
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


class _Capture:
    """Stands in for sys.stdout and sys.stderr: keeps the first ``limit`` characters."""

    def __init__(self, limit: int = OUTPUT_CHARS):
        self.limit = limit
        self.parts: list[str] = []
        self.kept = 0
        self.dropped = 0

    def write(self, text):
        text = str(text)
        room = self.limit - self.kept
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
                f"\n... (the first {self.limit} characters are kept; "
                f"{self.dropped} more characters of output dropped)"
            )
        return out


class Context:
    """What a kind's ``work`` function gets: agent loading, a note of what runs now, and
    :meth:`progress` to tell the grader how far a long test has come."""

    def __init__(self, agent_dir: str, notify=None):
        self.agent_dir = agent_dir
        self.doing: str | None = None
        self.agent_ran = False  # whether this request has loaded (run) agent code yet
        self.notify = notify or (lambda message: None)  # sends a message to the grader
        # agent files that did not load in time before: their limit
        self.skip_modules: dict[str, float] = {}
        self._progress_sent = 0.0

    def progress(self, done: int, total: int, unit: str) -> None:
        """``done`` of ``total`` units (``channel.PROGRESS_UNITS``) of the test's work are
        done; sent to the grader at most every ``channel.PROGRESS_EVERY_S``."""
        now = time.monotonic()
        if now - self._progress_sent < channel.PROGRESS_EVERY_S and done < total:
            return
        self._progress_sent = now
        self.notify({"progress": {"done": done, "total": total, "unit": unit}})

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
        if module_name in self.skip_modules:
            raise StudentError(
                "import_timeout",
                f"{shown} did not finish loading within the time limit of "
                f"{self.skip_modules[module_name]:g} s in an earlier test (an endless loop "
                "at import?), so it is not loaded again",
            )
        self.doing = f"loading {shown}"
        self.agent_ran = True
        self.notify({"progress": {"loading": module_name}})
        try:
            module = loading.load_agent_module(self.agent_dir, module_name)
        except loading.AgentFileMissing:
            message = f"file not found: {shown}"
            found = _look_alikes(self.agent_dir, f"{module_name}.py")
            if found:
                message += (
                    f"; the upload has {', '.join(found)}: upload {module_name}.py itself, "
                    "with that name, beside the other agent files"
                )
            raise StudentError("file_not_found", message) from None
        except SyntaxError as error:
            line = f", line {error.lineno}" if error.lineno else ""
            text = f": {error.text.strip()}" if error.text else ""
            raise StudentError(
                "syntax_error", f"{shown}{line}: {type(error).__name__}: {error.msg}{text}"
            ) from None
        self.notify({"progress": {"loaded": module_name}})
        self.doing = None
        return getattr(module, name, None)

    def call(self, doing: str, function, *args):
        self.doing = doing
        result = function(*args)
        self.doing = None
        return result


def _look_alikes(agent_dir: str, file_name: str, depth: int = 3, most: int = 5) -> list:
    """Files of the upload that look meant as ``file_name`` (another case, a copy's
    ``(1)``, an added ``.txt``, bytecode, the same name in a folder), as relative paths:
    at most ``most``, each bounded, from the folders ``depth`` levels down."""
    stem = file_name[: -len(".py")].casefold()
    found, level = [], [""]
    for _ in range(depth):
        below = []
        for relative in level:
            try:
                entries = sorted(os.scandir(os.path.join(agent_dir, relative)), key=_name)
            except OSError:
                continue
            for entry in entries:
                name = os.path.join(relative, entry.name)
                if entry.is_dir(follow_symlinks=False):
                    if not entry.name.startswith("."):
                        below.append(name)
                elif entry.name.casefold().startswith(stem) and name != file_name:
                    found.append(_bounded(name, 100))
                if len(found) >= most:
                    return found
        level = below
    return found


def _name(entry) -> str:
    return entry.name


def _resource_module(portable: bool):
    """The ``resource`` module, or None where there is none (or, in portable mode, where
    the worker must behave as on Windows)."""
    if portable:
        return None
    try:
        import resource
    except ImportError:
        return None
    return resource


def _apply_limits(settings: dict, resource) -> list[str]:
    """Memory and file-size limits for the whole worker; then, as root, give up root.
    Returns the names of the limits that took (see :mod:`autograder.sandbox.isolation`)."""
    enforced = []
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
        _give_up_root(user)
        enforced.append(isolation.OTHER_USER)
        if resource is not None and hasattr(resource, "RLIMIT_NPROC"):
            count = int(settings["processes"])
            resource.setrlimit(resource.RLIMIT_NPROC, (count, count))
            enforced.append(isolation.PROCESS_COUNT)
    elif resource is not None and hasattr(resource, "RLIMIT_NPROC") and os.geteuid() != 0:
        if _limit_own_users_processes(resource, int(settings["processes"])):
            enforced.append(isolation.PROCESS_COUNT)
    return enforced


def _limit_own_users_processes(resource, allowance: int) -> bool:
    """Not root, so agent code runs as the grader's own user, and the kernel counts every
    thread of that user, the grader's, its shell's, other grades', against RLIMIT_NPROC:
    the limit is the count now and as many more again (``allowance`` more at least),
    so that a fork bomb cannot fill the user's whole allowance (tens of thousands) until
    nothing of that user, on the whole machine, can start a process, while what else
    that user starts during the grade still has room. Linux (/proc) only, and not in a
    PID namespace of its own (a container), where the user's other processes are out
    of sight."""
    count = _threads_of_this_user()
    if count is None:
        return False
    soft, hard = resource.getrlimit(resource.RLIMIT_NPROC)
    limit = count + max(allowance, count)
    for bound in (soft, hard):
        if bound != resource.RLIM_INFINITY:
            limit = min(limit, bound)
    try:
        resource.setrlimit(resource.RLIMIT_NPROC, (limit, limit))
    except (ValueError, OSError):
        return False
    return True


def _threads_of_this_user() -> int | None:
    """Linux: the threads of this process's user (what RLIMIT_NPROC counts), from /proc;
    None elsewhere."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as status:
            nested = any(line.startswith("NSpid:") and len(line.split()) > 2 for line in status)
        names = os.listdir("/proc")
    except OSError:
        return None
    if nested:  # a PID namespace of its own: the user's processes outside it are unseen
        return None
    uid = os.getuid()
    count = 0
    for name in names:
        if not name.isdigit():
            continue
        try:
            if os.stat(f"/proc/{name}").st_uid != uid:
                continue
            # from the state on: state, ppid, ... num_threads is the 18th field
            count += int(isolation.proc_stat(name).split(None, 18)[17])
        except (OSError, ValueError, IndexError):
            continue  # it ended while we looked
    return count


def _give_up_root(user) -> None:
    """Become ``user`` (``(uid, gid)``) with everything agent code may import still in
    reach. The interpreter's libraries may live where that user cannot go (a Python
    under /root, a virtual environment in a project folder only root may enter): each
    folder on ``sys.path`` is opened now, as root, and reached afterwards through its
    descriptor (``/proc/self/fd/N``, Linux), which skips the folders above it. The
    framework itself comes from a copy the grader made for this worker. Where there are
    no such descriptors, modules agent code commonly uses are imported first."""
    from environments import classic

    reached = _reach_through_descriptors()
    classic.install(eager=not reached)  # reached: each is imported when agent code asks
    if not reached:
        import importlib

        from autograder import kinds

        for module in PRELOAD + kinds.module_names():
            try:
                importlib.import_module(module)
            except ImportError:
                pass
    uid, gid = user
    parent = os.getppid()
    os.setgroups([])
    os.setgid(gid)
    os.setuid(uid)
    if isolation.die_with_parent() and os.getppid() != parent:
        os._exit(1)  # the grader ended before the signal was asked for


def _reach_through_descriptors() -> bool:
    """Linux: replace every folder on ``sys.path`` (and in the ``__path__`` of packages
    already imported) by ``/proc/self/fd/N`` of a descriptor opened now. False where
    that cannot be done."""
    if not os.path.isdir("/proc/self/fd"):
        return False
    import importlib

    mapped: dict[str, str] = {}
    for entry in sys.path:
        folder = os.path.abspath(entry) if entry else os.getcwd()
        if folder in mapped or not os.path.isdir(folder):
            continue
        try:
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
        except OSError:
            continue
        mapped[folder] = f"/proc/self/fd/{fd}"
    if not mapped:
        return False

    def moved(path: str) -> str:
        for folder, reach in mapped.items():
            if path == folder or path.startswith(folder + os.sep):
                return reach + path[len(folder) :]
        return path

    sys.path[:] = [moved(os.path.abspath(entry)) if entry else entry for entry in sys.path]
    for module in list(sys.modules.values()):
        search = getattr(module, "__path__", None)
        if isinstance(search, list):
            search[:] = [moved(path) for path in search]
    sys.path_importer_cache.clear()
    importlib.invalidate_caches()
    return True


def _self_check() -> str:
    """After giving up root: what of the framework the worker cannot reach (empty when
    all is well). Agent code has not run yet, so any failure here is the grader's."""
    import importlib

    problems = []
    for entry in sys.path:
        if entry and os.path.isdir(entry):
            try:
                os.listdir(entry)
            except OSError as error:
                problems.append(f"{entry}: {error.strerror}")
    from autograder import kinds

    try:
        os.listdir(os.path.dirname(kinds.__file__))
    except OSError as error:
        problems.append(f"the framework's folder: {error.strerror}")
    for module in ("environments.loading", "environments.classic"):
        try:
            importlib.import_module(module)
        except Exception as error:  # any failure to load is the grader's
            problems.append(f"import {module}: {type(error).__name__}: {error}")
    import importlib.util

    # Found, not imported: each kind is imported when a request first names it.
    for module in kinds.module_names():
        try:
            found = importlib.util.find_spec(module) is not None
        except Exception as error:  # any failure to look is the grader's
            problems.append(f"find {module}: {type(error).__name__}: {error}")
            continue
        if not found:
            problems.append(f"find {module}: not reachable")
    return "; ".join(problems)


def _limit_cpu(seconds, resource) -> None:
    """Allow ``seconds`` more CPU time from now (SIGPROF, or SIGXCPU, ends the worker
    after that).

    Only the soft limit moves: a process other than root can lower its hard limit but
    never raise it again, so a hard limit set for one test would hold every later test
    of this worker to it (agent code that raises its own soft limit meets the grader's
    wall-clock guard instead)."""
    if not seconds or resource is None:
        return
    import math
    import signal

    # The limit itself: a CPU-time timer, to the kernel's tick, whose signal (SIGPROF,
    # left at its default action) ends the worker. RLIMIT_CPU counts whole seconds, so
    # alone it allowed up to a second more than the limit (an endless loop's every test
    # cost that much more); it stays as the backstop for agent code that catches SIGPROF
    # or rearms the timer.
    if hasattr(signal, "setitimer"):
        try:
            signal.signal(signal.SIGPROF, signal.SIG_DFL)
            signal.setitimer(signal.ITIMER_PROF, float(seconds))
        except (ValueError, OSError):
            pass
    used = sum(os.times()[:2])
    soft = int(math.ceil(used + seconds))
    try:
        _, hard = resource.getrlimit(resource.RLIMIT_CPU)
        if hard != resource.RLIM_INFINITY:
            soft = min(soft, hard)
        resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))
    except (ValueError, OSError):
        pass


def _stop_cpu_timer() -> None:
    """The request is answered: the framework's own work until the next one does not count."""
    import signal

    if hasattr(signal, "setitimer"):
        try:
            signal.setitimer(signal.ITIMER_PROF, 0)
        except (ValueError, OSError):
            pass


def _lowest_priority() -> None:
    """In a process that agent code forked: the lowest CPU priority. Its CPU time is not
    the test's, so a fork bomb's copies, sharing the cores with the worker, would keep its
    endless loop from reaching the CPU limit until the wall-clock guard (three times as
    long, both cores busy); at the lowest priority they take only what the worker leaves
    (C code that forks without Python's fork handlers still meets the guard)."""
    try:
        os.nice(19)
    except OSError:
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


def _site(folders) -> None:
    """What ``site`` would have done for an isolated interpreter, less what costs: the
    worker starts with ``-S``; the grader names the folders (site-packages, and those of
    ``.pth`` files), and agent code gets ``exit``, ``quit``, ``help`` as builtins."""
    import site

    for folder in folders or ():
        if isinstance(folder, str) and folder not in sys.path:
            sys.path.append(folder)
    site.setquit()
    site.setcopyright()
    site.sethelper()


def serve(agent_dir: str, settings_json: str) -> None:
    requests, responses = _take_channel()
    settings = json.loads(settings_json)
    _site(settings.get("site"))
    output_chars = int(settings.get("output_chars", OUTPUT_CHARS))
    portable = bool(settings.get("portable"))
    if portable:
        isolation.pretend_windows()
    resource = _resource_module(portable)
    enforced = _apply_limits(settings, resource)
    if not portable:
        isolation.become_subreaper()
        if hasattr(os, "register_at_fork"):
            os.register_at_fork(after_in_child=_lowest_priority)
    hello = {"hello": True, "enforced": enforced}
    if settings.get("user") is not None:
        hello["failed"] = _bounded(_self_check(), 2000)
    channel.send(responses, hello)
    context = Context(agent_dir, lambda message: channel.send(responses, message))
    while True:
        try:
            request = channel.receive(requests)
        except channel.ChannelClosed:
            return
        _reap()
        _limit_cpu(request.get("cpu_s"), resource)
        context.skip_modules = dict(request.get("skip_modules") or {})
        capture = _Capture(output_chars)
        sys.stdout = sys.stderr = capture
        started = time.perf_counter()
        cpu_started = _cpu_time()
        try:
            result = _run(request, context)
            response = {"ok": True, "result": result}
        except BaseException as error:  # agent code may raise anything, even SystemExit
            response = {"ok": False, "error": _described(error, context)}
        finally:
            _stop_cpu_timer()
            sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
        response["output"] = capture.text()
        response["duration_s"] = time.perf_counter() - started
        response["cpu_s"] = _cpu_time() - cpu_started  # what generate sizes limits by
        response["children"] = _reap()  # a hint for platforms where looking costs
        channel.send(responses, response)


def _cpu_time() -> float:
    """CPU time of this process and of the children it waited for, in seconds."""
    times = os.times()  # children in clock ticks; this process to the nanosecond
    return time.process_time() + times.children_user + times.children_system


def _run(request: dict, context: Context):
    from autograder import kinds

    context.doing = None
    context.agent_ran = False
    return kinds.run_work(request["kind"], request["payload"], context)


def _described(error: BaseException, context: Context) -> dict:
    """:func:`_describe_error`, or, when describing it fails (an exception whose text,
    attributes or traceback agent code made to raise), what can be said of it safely."""
    try:
        return _describe_error(error, context)
    except BaseException:
        try:
            name = _bounded(type(error).__name__, 100)
        except BaseException:
            name = "an exception"
        return {
            "class": "exception",
            "message": f"agent code raised {name}, an exception that cannot be described "
            "(reading its text or its traceback raised another)",
        }


def _describe_error(error: BaseException, context: Context) -> dict:
    """What went wrong, as the response's ``error``: every text in it bounded (agent code
    chooses exception texts, exit codes, class names and source lines)."""
    from environments.classic import util

    during = _note_text(context.doing)
    if isinstance(error, StudentError) and _plain_text(error.error_class) in STUDENT_ERROR_CLASSES:
        text = _safe_str(error, 2000) or _bounded(type(error).__name__, 100)
        return {"class": str(error.error_class), "message": text}
    if isinstance(error, util.NotDefinedError):
        method = _bounded(getattr(error, "method", "?"), 100)
        filename, lineno = getattr(error, "filename", None), getattr(error, "lineno", None)
        where = _student_where(filename, lineno, context.agent_dir)
        return {
            "class": "not_implemented",
            "method": method,
            "message": f"not implemented: {method} still calls util.raiseNotDefined() ({where})",
        }
    if not context.agent_ran and _framework_fault(error, context.agent_dir):
        return {"class": "framework", "message": _framework_message(error, during)}
    frames = _student_frames(error, context.agent_dir)
    if isinstance(error, SystemExit):
        message = f"agent code called sys.exit({_short_repr(error.code)})"
        error_class = "exit"
    elif isinstance(error, MemoryError):
        message = "agent code ran out of memory (MemoryError)"
        error_class = "memory"
    else:
        text = _safe_str(error)
        name = _bounded(type(error).__name__, 100)
        message = f"{name}: {text}" if text else name
        error_class = "exception"
    if during:
        message += f" (while {during})"
    return {"class": error_class, "message": message, "traceback": frames}


def _bounded(text: str, limit: int) -> str:
    text = str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _note_text(doing) -> str:
    """The note of the call that failed (a text, or a ``Doing`` made now), bounded; a
    note that cannot be made (agent code broke what it names) is said to be so."""
    try:
        return _bounded(doing or "", 300)
    except Exception:
        return "a call whose note could not be made (agent code changed what it names)"


def _safe_str(error, limit: int = 300) -> str:
    try:
        text = str(error)
    except Exception:
        return ""
    return _bounded(text, limit)


def _plain_text(value) -> str | None:
    """``value`` when it is a plain ``str`` (not a subclass whose comparisons agent code
    wrote), else None."""
    return value if type(value) is str else None


def _short_repr(value) -> str:
    try:
        return _bounded(repr(value), 300)
    except Exception:
        return f"<{_bounded(type(value).__name__, 100)}>"


# Exceptions that agent code causes even when no frame of its own is on the stack.
_AGENT_CAUSED = (MemoryError, RecursionError, StudentError)


def _framework_fault(error: BaseException | None, agent_dir: str) -> bool:
    """True when ``error``, raised before the request ran any agent code, is a failure of
    the framework's own code: an ordinary exception whose traceback (and whatever it was
    raised while handling) runs through the framework's and the interpreter's files only,
    never through agent code (left by an earlier request) or code of unknown origin.
    Once agent code ran, an exception in the framework's frames may be the agent's doing
    (a method it lacks, an answer of the wrong shape), so it is the agent's."""
    if not isinstance(error, Exception) or isinstance(error, _AGENT_CAUSED):
        return False
    import traceback

    agent = os.path.normcase(os.path.abspath(agent_dir)) + os.sep
    trusted = _trusted_folders(agent_dir)
    seen = 0
    while error is not None and seen < 8:
        for frame in traceback.extract_tb(error.__traceback__):
            name = frame.filename
            if name.startswith("<frozen "):
                continue
            if name.startswith("<"):
                return False  # exec'd or generated code: it may be the agent's
            path = os.path.normcase(os.path.abspath(name))
            if path.startswith(agent) or not path.startswith(trusted):
                return False
        error = error.__cause__ or error.__context__
        seen += 1
    return True


def _trusted_folders(agent_dir: str) -> tuple[str, ...]:
    """Where the framework's and the interpreter's own files live in this worker (the
    agent's folder is checked first, so a folder holding it may be among them)."""
    import autograder

    agent = os.path.abspath(agent_dir)
    folders = {os.path.dirname(os.path.dirname(os.path.abspath(autograder.__file__)))}
    folders |= {os.path.abspath(entry) for entry in sys.path if entry}
    folders.discard(agent)
    return tuple(os.path.normcase(folder).rstrip(os.sep) + os.sep for folder in folders)


def _framework_message(error: BaseException, during: str) -> str:
    import traceback

    frames = traceback.extract_tb(error.__traceback__)[-3:]
    where = "; ".join(f"{os.path.basename(f.filename)}:{f.lineno} in {f.name}" for f in frames)
    message = f"{_bounded(type(error).__name__, 100)}: {_safe_str(error)}"
    if during:
        message += f" (while {during})"
    return f"{message} (at {where})" if where else message


def _student_where(filename, lineno, agent_dir: str) -> str:
    if type(filename) is not str:
        filename = "?"  # a NotDefinedError made without raiseNotDefined
    name = os.path.join(os.path.basename(agent_dir), _bounded(os.path.basename(filename), 100))
    return f"{name}, line {lineno if type(lineno) is int else '?'}"


def _student_frames(error: BaseException, agent_dir: str) -> str:
    """The traceback of ``error`` trimmed to the frames in the agent's own files."""
    import traceback

    lines = []
    prefix = os.path.normcase(os.path.abspath(agent_dir)) + os.sep
    for frame in traceback.extract_tb(error.__traceback__):
        if frame.filename.startswith("<"):
            continue
        if os.path.normcase(os.path.abspath(frame.filename)).startswith(prefix):
            where = _student_where(frame.filename, frame.lineno, agent_dir)
            lines.append(f"  {where}, in {_bounded(frame.name, 100)}")
            if frame.line:
                lines.append(f"    {_bounded(frame.line.strip(), 200)}")
    return "\n".join(lines[-12:])
