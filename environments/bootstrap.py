"""Zero set-up: make the dependencies available, in ``.venv/`` beside the project if need be.

Every command the README shows (``python autograder.py``, ``python -m autograder VERB``,
``python -m environments.gridworld``, ``python -m environments.crawler``) calls
:func:`ensure` before it needs numpy, pymunk or matplotlib. On a machine with only Python
it finds them missing, creates ``.venv/``, installs the project there with pip, and runs
the same command again inside it; later runs go straight to ``.venv/``. Where the
dependencies are already importable (a ``pip install -e .``, Gradescope) nothing happens.

It lives in ``environments/`` (standard library only) so that the runners can use it
without importing the grader; the grader's CLI imports it from here. What it says goes
to stderr, a line per step, so that a report on stdout (``--json -``) stays a valid
document; pip's own output is shown only when it fails, or with ``verbose``.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNTIME = ("numpy", "pymunk", "matplotlib")
# The dev extra of pyproject.toml by import name (a test keeps the two in step): a .venv
# made before a package joined the extra is completed, not left to fail the suite.
DEV = (
    "pytest",
    "xdist",
    "hypothesis",
    "ruff",
    "jsonschema",
    "selenium",
    "gymnasium",
    "yaml",
    "mypy",
)
VENV = os.path.join(ROOT, ".venv")
_GUARD = "RLGRADE_BOOTSTRAPPED"
_PIP_TAIL = 40  # lines of pip's output shown when it fails


class SetupFailed(Exception):
    pass


def missing(dev: bool = False) -> list[str]:
    wanted = RUNTIME + (DEV if dev else ())
    return [name for name in wanted if importlib.util.find_spec(name) is None]


def missing_dependency(error: BaseException) -> str | None:
    """The dependency (numpy, pymunk, matplotlib) whose absence raised ``error``, if that
    is what happened: a set-up problem to explain, never agent code to blame."""
    if isinstance(error, ModuleNotFoundError) and error.name:
        top = error.name.partition(".")[0]
        if top in RUNTIME:
            return top
    return None


def not_installed(name: str, error: BaseException) -> str:
    """One paragraph for a dependency that cannot be imported although set-up passed."""
    return (
        f"{name} cannot be imported by {sys.executable} ({type(error).__name__}: {error}); "
        "this is the set-up, not your code: run 'python -m pip install -e .' in the project "
        f"folder with this Python, or remove {VENV} and run the command again to set it up"
    )


def venv_python() -> str:
    if os.name == "nt":
        return os.path.join(VENV, "Scripts", "python.exe")
    return os.path.join(VENV, "bin", "python")


def _inside_our_venv() -> bool:
    return os.path.normcase(os.path.abspath(sys.prefix)) == os.path.normcase(VENV)


def _say(text: str) -> None:
    print(f"[rlgrade setup] {text}", file=sys.stderr, flush=True)


def _manual_steps(dev: bool) -> str:
    extra = '".[dev]"' if dev else "."
    activate = r".venv\Scripts\activate" if os.name == "nt" else "source .venv/bin/activate"
    return (
        "To set up by hand, run in the project folder:\n"
        f"    {sys.executable} -m venv .venv\n"
        f"    {activate}\n"
        f"    python -m pip install -e {extra}\n"
        "or install into an environment of your own with "
        f"'python -m pip install -e {extra}'."
    )


def ensure(dev: bool = False, verbose: bool = False) -> None:
    """Return when the dependencies import here; otherwise set up and run again.

    Outside ``.venv/``: create it when it does not exist, then run again inside it.
    Inside ``.venv/`` with something missing: install the project there (with the
    ``dev`` extra for the self-test), then run again once. ``verbose`` shows pip's output
    as it runs (on stderr).
    """
    absent = missing(dev)
    if not absent:
        return
    if os.environ.get(_GUARD) == "installed":
        raise SetupFailed(
            f"the set-up finished but {', '.join(absent)} still cannot be imported.\n"
            + _manual_steps(dev)
        )
    if not _inside_our_venv():
        if not os.path.exists(venv_python()):
            _say(f"{', '.join(absent)} not installed for {sys.executable}; setting up .venv/")
            _create_venv(dev)
        _rerun(venv_python(), "venv")
    _install(sys.executable, dev, verbose)
    _rerun(sys.executable, "installed")


def set_up(program: str, dev: bool = False, verbose: bool = False) -> bool:
    """:func:`ensure`, for a command line: False, with the reason on stderr, when setting
    up failed (the command then exits 2)."""
    try:
        ensure(dev=dev, verbose=verbose)
    except SetupFailed as error:
        print(f"{program}: setting up failed: {error}", file=sys.stderr)
        return False
    return True


def _create_venv(dev: bool) -> None:
    _say(f"creating a virtual environment in {VENV}")
    try:
        import venv
    except ImportError:
        raise SetupFailed("this Python has no 'venv' module.\n" + _manual_steps(dev)) from None
    try:
        venv.EnvBuilder(with_pip=True).create(VENV)
    except (subprocess.CalledProcessError, OSError) as error:
        raise SetupFailed(
            f"could not create {VENV} ({error}). On Debian or Ubuntu, "
            "'sudo apt install python3-venv' provides what is missing.\n" + _manual_steps(dev)
        ) from None


def _install(python: str, dev: bool, verbose: bool = False) -> None:
    target = f"{ROOT}[dev]" if dev else ROOT
    _say(
        f"installing rlgrade and its dependencies into {VENV} "
        "(needs the network once; later runs reuse it)"
    )
    command = [python, "-m", "pip", "install", "--disable-pip-version-check", "-e", target]
    if verbose:
        _say("running: " + " ".join(command))
    started = time.perf_counter()
    # pip's output never reaches stdout (a report may be going there): with verbose it
    # streams to stderr, otherwise it is kept and shown only if pip fails.
    result = subprocess.run(
        command,
        check=False,
        stdin=subprocess.DEVNULL,
        stdout=sys.stderr if verbose else subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        errors="replace",
    )
    if result.returncode != 0:
        if result.stdout:
            lines = result.stdout.rstrip().splitlines()
            sys.stderr.write("".join(f"  | {line}\n" for line in lines[-_PIP_TAIL:]))
        raise SetupFailed(
            f"pip could not install the dependencies (exit code {result.returncode}); "
            "are you offline?\n" + _manual_steps(dev)
        )
    _say(f"installed in {time.perf_counter() - started:.0f} s; running again inside .venv")


def _rerun(python: str, state: str):
    env = dict(os.environ, **{_GUARD: state})
    argv = [python] + list(getattr(sys, "orig_argv", [sys.executable] + sys.argv)[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    if os.name == "nt":
        raise SystemExit(subprocess.run(argv, env=env, check=False).returncode)
    os.execve(python, argv, env)
