"""Command lines run in forks of a warm interpreter: what the write-ups' commands cost.

``verify`` runs every command a write-up shows and ``handout`` draws its pictures the
same way; most of a picture command's CPU time was Python importing numpy, matplotlib
and pymunk again (0.9 of its 1.3 s). Where ``os.fork`` is safe to use (Linux), each of
:func:`pool`'s jobs starts one interpreter (``python -m autograder.instructor.warm``)
that imports those libraries once; for every command it forks, and the fork runs the
command's script or module as ``python`` would (in the folder the command runs in, with
its own ``sys.argv`` and ``sys.path[0]``, stdin from ``/dev/null``, stdout and stderr
into files, Ctrl-C as a new process gets it, the exit code as ``python`` gives it). Only third-party
libraries are imported ahead: every module of the project (the command's own, and
what it imports) runs fresh in the fork, and the project imports those libraries
where it uses them (``from matplotlib.figure import Figure``), so a command that
forgot an import fails here as it would alone. Elsewhere, or when an interpreter
fails, a command runs in a new process (:func:`subprocess.run`), as before.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager

# The libraries the runners import where they draw or simulate (with what they load
# lazily): imported once per interpreter, not once per command.
PRELOAD = (
    "numpy",
    "pymunk",
    "matplotlib.figure",
    "matplotlib.backends.backend_agg",
    "matplotlib.colors",
    "matplotlib.patches",
    "matplotlib.lines",
    "matplotlib.animation",
    "PIL.Image",
    "PIL.PngImagePlugin",
    "PIL.GifImagePlugin",
)


def available() -> bool:
    """Forking an interpreter that imported those libraries is safe here (Linux)."""
    return sys.platform.startswith("linux") and hasattr(os, "fork")


class Interpreter:
    """A warm interpreter: runs one command line at a time, each in a fork of itself."""

    def __init__(self):
        self.process = subprocess.Popen(
            [sys.executable, "-m", __name__],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
        )

    def run(self, args: list, cwd: str, timeout: float) -> subprocess.CompletedProcess:
        """``args`` (``[python, script, ...]`` or ``[python, -m, module, ...]``) run in
        ``cwd``; TimeoutExpired after ``timeout`` seconds, OSError when the interpreter
        itself failed."""
        with tempfile.TemporaryDirectory() as spare:
            out, err = os.path.join(spare, "stdout"), os.path.join(spare, "stderr")
            request = {"args": args, "cwd": cwd, "out": out, "err": err, "timeout": timeout}
            try:
                self.process.stdin.write(json.dumps(request).encode() + b"\n")
                self.process.stdin.flush()
                response = json.loads(self.process.stdout.readline() or b"null")
            except (OSError, ValueError) as error:
                raise OSError(f"the warm interpreter failed: {error}") from None
            if not isinstance(response, dict):
                raise OSError("the warm interpreter ended")
            if response.get("timed_out"):
                raise subprocess.TimeoutExpired(args, timeout)
            return subprocess.CompletedProcess(
                args, int(response["code"]), _text_of(out), _text_of(err)
            )

    def close(self) -> None:
        try:
            self.process.stdin.close()
            self.process.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()


def _text_of(path: str) -> str:
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            return handle.read()
    except OSError:
        return ""


def cold(args: list, cwd: str, timeout: float) -> subprocess.CompletedProcess:
    """``args`` run in a new process, in ``cwd`` (stdin from ``/dev/null``, as warm)."""
    return subprocess.run(
        args,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@contextmanager
def pool(jobs: int):
    """A ``run(args, cwd, timeout) -> CompletedProcess`` for up to ``jobs`` threads at
    once: warm interpreters where :func:`available`, started as they are first needed."""
    free: queue.Queue = queue.Queue()
    started: list[Interpreter] = []

    def run(args, cwd, timeout):
        if not available():
            return cold(args, cwd, timeout)
        try:
            interpreter = free.get_nowait()
        except queue.Empty:
            if len(started) >= jobs:
                interpreter = free.get()
            else:
                interpreter = Interpreter()
                started.append(interpreter)
        try:
            result = interpreter.run(args, cwd, timeout)
        except OSError:
            return cold(args, cwd, timeout)  # that interpreter is not put back
        free.put(interpreter)
        return result

    try:
        yield run
    finally:
        for interpreter in started:
            interpreter.close()


# -- inside the warm interpreter ---------------------------------------------------------
def serve() -> None:
    """Import :data:`PRELOAD`, then answer each request line with the command's end."""
    import gc
    import importlib
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the command running
    for name in PRELOAD:
        try:
            importlib.import_module(name)
        except Exception:  # a library missing here is imported (or missed) by the fork
            pass
    gc.freeze()  # the forks' collections leave these objects (and their pages) alone
    for line in sys.stdin.buffer:  # one request at a time: the caller waits for each
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            _end(_command(request))
        response = _wait(pid, float(request["timeout"]))
        sys.stdout.write(json.dumps(response) + "\n")
        sys.stdout.flush()


def _wait(pid: int, timeout: float) -> dict:
    import select
    import signal

    deadline = time.monotonic() + timeout
    try:
        watch = os.pidfd_open(pid)  # Linux 5.3 and later
    except (AttributeError, OSError):
        watch = None
    try:
        while True:
            done, status, usage = os.wait4(pid, os.WNOHANG)
            if done:
                cpu = usage.ru_utime + usage.ru_stime
                return {"code": os.waitstatus_to_exitcode(status), "cpu_s": cpu}
            left = deadline - time.monotonic()
            if left <= 0:
                os.kill(pid, signal.SIGKILL)  # as subprocess.run's timeout does
                os.waitpid(pid, 0)
                return {"timed_out": True}
            if watch is not None:
                select.select([watch], [], [], left)
            else:
                time.sleep(min(left, 0.02))
    finally:
        if watch is not None:
            os.close(watch)


def _end(code) -> None:
    """End the fork as ``python`` ends with ``sys.exit(code)``: its threads joined, its
    exit functions run, its output flushed; not the interpreter's tear-down of every
    module (as costly as the command itself, for nothing)."""
    import atexit
    import threading

    for thread in threading.enumerate():
        if thread is not threading.current_thread() and not thread.daemon:
            thread.join()
    try:
        atexit._run_exitfuncs()
    except BaseException:
        pass
    if code is None:
        status = 0
    elif isinstance(code, int):
        status = code & 0xFF
    else:
        print(code, file=sys.stderr)
        status = 1
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def _command(request: dict):
    """In the fork: run the command line; what ``python`` would exit with."""
    import random
    import runpy
    import signal
    import traceback

    args, cwd = request["args"], request["cwd"]
    signal.signal(signal.SIGINT, signal.default_int_handler)
    os.chdir(cwd)
    for fd, path, flags in (
        (0, os.devnull, os.O_RDONLY),
        (1, request["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
        (2, request["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
    ):
        opened = os.open(path, flags, 0o600)
        os.dup2(opened, fd)
        os.close(opened)
    random.seed()  # a fresh interpreter's draws, not the parent's
    if "numpy.random" in sys.modules:
        sys.modules["numpy.random"].seed()
    try:
        if args[1] == "-m":
            sys.argv = [args[2], *args[3:]]
            sys.path[0] = os.getcwd()
            runpy.run_module(args[2], run_name="__main__", alter_sys=True)
        else:
            sys.argv = list(args[1:])
            sys.path[0] = os.path.dirname(os.path.abspath(args[1]))
            runpy.run_path(args[1], run_name="__main__")
    except SystemExit as end:
        return end.code
    except BaseException:
        traceback.print_exc()
        return 1
    return 0


if __name__ == "__main__":
    serve()
