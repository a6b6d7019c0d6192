"""Loading agent files (a student's or the reference's) by their classic module names.

Agent files import each other and the support modules by short names
(``import util``, ``from learningAgents import ReinforcementAgent``,
``from valueIterationAgents import ValueIterationAgent``). :func:`load_agent_module`
makes both kinds resolve: the support modules always to the trusted copies in
:mod:`environments.classic` (registered in ``sys.modules`` first, so a file of the same
name in the agent folder cannot shadow them), and the agent files to the given folder.
"""

from __future__ import annotations

import importlib.util
import os
import sys

from environments import classic

AGENT_FILES = ("valueIterationAgents", "qlearningAgents", "analysis", "passiveAgents")

# The modules of Python and of the installed libraries that the framework imports
# (tests/test_uploads.py checks that every one its source imports is here). An agent
# folder comes first on sys.path, as the classic project's folder did, so that a helper
# beside the agent files imports by its name even where Python has a module of that
# name (a student's test.py); but one of these names in the folder (heapq.py,
# traceback.py) would replace the module for the framework too, so such a module is
# imported before the folder is put on the path. So would a module they import in
# turn (pymunk imports logging and platform when a crawler is first built): when a
# file of the folder is named after any module found elsewhere, these are all imported
# first, but for those a worker never imports (:data:`_NOT_IN_A_WORKER`), and the file
# replaces only a module none of them imports.
FRAMEWORK_IMPORTS = frozenset(
    """argparse atexit base64 collections concurrent contextlib copy csv ctypes
    dataclasses fcntl functools gc glob grp gymnasium hashlib heapq html importlib
    inspect io itertools json jsonschema_rs linecache math matplotlib msvcrt numbers
    numpy os pwd pymunk queue random re resource runpy select selectors shlex shutil
    signal site stat string struct subprocess sys tempfile textwrap threading time
    tokenize traceback types typing uuid venv warnings weakref xml zipfile zlib""".split()
)
# Drawing, the gym wrapper, the schema validator and venv run in the grader and the
# instructor's tools, never in a worker; msvcrt is Windows'.
_NOT_IN_A_WORKER = frozenset({"matplotlib", "gymnasium", "jsonschema_rs", "venv", "msvcrt"})
_current: str | None = None  # the agent folder last put on sys.path


class AgentFileMissing(ImportError):
    """The agent folder has no file for the module that was asked for."""

    def __init__(self, path: str):
        self.path = path
        super().__init__(f"file not found: {path}")


def agent_root() -> str:
    """The project root, where ``student/`` and ``reference/`` live."""
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def resolve_agent_dir(agent_dir: str) -> str:
    """``student`` and ``reference`` mean the project's folders; anything else is a path."""
    if agent_dir in ("student", "reference") and not os.path.isdir(agent_dir):
        return os.path.join(agent_root(), agent_dir)
    return os.path.abspath(agent_dir)


def prepare(agent_dir: str) -> str:
    """Install the classic names and put ``agent_dir`` first on ``sys.path``, in place of
    any agent folder prepared before it (the helpers and agent files one imports must
    be its own), once the modules of :data:`FRAMEWORK_IMPORTS` that a file of the
    folder is named after are imported."""
    global _current
    classic.install()
    agent_dir = os.path.abspath(agent_dir)
    if agent_dir != _current:  # once per folder: a worker loads from one at every test
        _shield(agent_dir)
        if _current is not None and _current in sys.path:
            sys.path.remove(_current)
        _current = agent_dir
    if not sys.path or sys.path[0] != agent_dir:
        if agent_dir in sys.path:
            sys.path.remove(agent_dir)
        sys.path.insert(0, agent_dir)
    # Agent modules that an earlier folder provided must not leak into this one.
    for name in AGENT_FILES:
        module = sys.modules.get(name)
        if module is not None and os.path.dirname(getattr(module, "__file__", "") or "") != (
            agent_dir
        ):
            del sys.modules[name]
    return agent_dir


def _shield(agent_dir: str) -> None:
    """Import what a ``.py`` file of ``agent_dir`` would replace for the framework: the
    module of :data:`FRAMEWORK_IMPORTS` it is named after, and when it is named after
    any module found elsewhere on the path (``logging.py``), every module of that list a
    worker imports, with all they import in turn, from where they belong."""
    try:
        names = {name[:-3] for name in os.listdir(agent_dir) if name.endswith(".py")}
    except OSError:
        return
    names -= set(AGENT_FILES) | set(sys.modules)
    wanted = names & FRAMEWORK_IMPORTS
    if any(_found_elsewhere(name) for name in sorted(names - wanted)):
        wanted |= FRAMEWORK_IMPORTS - _NOT_IN_A_WORKER
    for name in sorted(wanted):
        if name not in sys.modules:
            try:
                importlib.import_module(name)
            except Exception:  # not installed here (msvcrt, gymnasium): nothing to shield
                pass


def _found_elsewhere(name: str) -> bool:
    """Whether the path, as it is before an agent folder comes first, has module ``name``."""
    if not name.isidentifier():  # "my.notes": its parent "my" would be imported
        return False
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def load_agent_module(agent_dir: str, name: str):
    """Import ``name`` from ``agent_dir/name.py`` (once; later calls return the same module).

    Raises :class:`AgentFileMissing` when the file does not exist; any error of the file
    itself (a syntax error, an exception at import) propagates unchanged.
    """
    agent_dir = prepare(agent_dir)
    module = sys.modules.get(name)
    path = os.path.join(agent_dir, f"{name}.py")
    if module is not None and getattr(module, "__file__", None) == path:
        return module
    if not os.path.isfile(path):
        raise AgentFileMissing(path)
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None  # a .py file always has both
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module
