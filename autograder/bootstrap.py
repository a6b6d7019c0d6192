"""Zero set-up: make the dependencies available, in ``.venv/`` beside the project if need be.

``python autograder.py`` on a machine with only Python finds numpy, pymunk or matplotlib
missing, creates ``.venv/``, installs the project there with pip, and runs itself again
inside it. Later runs go straight to ``.venv/``. Where the dependencies are already
importable (a ``pip install -e .``, Gradescope), nothing is created.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

from autograder.paths import ROOT

RUNTIME = ("numpy", "pymunk", "matplotlib")
DEV = ("pytest", "hypothesis", "ruff", "gymnasium")
VENV = os.path.join(ROOT, ".venv")
_GUARD = "RLGRADE_BOOTSTRAPPED"


class SetupFailed(Exception):
    pass


def missing(dev: bool = False) -> list[str]:
    wanted = RUNTIME + (DEV if dev else ())
    return [name for name in wanted if importlib.util.find_spec(name) is None]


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


def ensure(dev: bool = False) -> None:
    """Return when the dependencies import here; otherwise set up and run again.

    Outside ``.venv/``: create it when it does not exist, then run again inside it.
    Inside ``.venv/`` with something missing: install the project there (with the
    ``dev`` extra for the self-test), then run again once.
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
            _say(f"{', '.join(absent)} not installed for {sys.executable}.")
            _create_venv(dev)
        _rerun(venv_python(), "venv")
    _install(sys.executable, dev)
    _rerun(sys.executable, "installed")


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


def _install(python: str, dev: bool) -> None:
    target = f"{ROOT}[dev]" if dev else ROOT
    _say(
        f"installing rlgrade and its dependencies into {VENV} "
        "(needs the network once; later runs reuse it)"
    )
    command = [python, "-m", "pip", "install", "--disable-pip-version-check", "-e", target]
    _say("running: " + " ".join(command))
    result = subprocess.run(command, check=False)
    if result.returncode != 0:
        raise SetupFailed(
            f"pip could not install the dependencies (exit code {result.returncode}); "
            "are you offline?\n" + _manual_steps(dev)
        )
    _say("done; running again inside .venv")


def _rerun(python: str, state: str):
    env = dict(os.environ, **{_GUARD: state})
    argv = [python] + list(getattr(sys, "orig_argv", [sys.executable] + sys.argv)[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    if os.name == "nt":
        raise SystemExit(subprocess.run(argv, env=env, check=False).returncode)
    os.execve(python, argv, env)
