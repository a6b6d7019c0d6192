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
    """Install the classic names and put ``agent_dir`` last on ``sys.path``: the agent
    files import the helpers beside them, but a file there named like a module of
    Python or of an installed library (``heapq.py``, ``traceback.py``, ``numpy.py``)
    never replaces it, for the framework or for agent code. (The agent files are
    loaded by their paths, not through ``sys.path``.)"""
    classic.install()
    agent_dir = os.path.abspath(agent_dir)
    if agent_dir not in sys.path:
        sys.path.append(agent_dir)
    # Agent modules that an earlier folder provided must not leak into this one.
    for name in AGENT_FILES:
        module = sys.modules.get(name)
        if module is not None and os.path.dirname(getattr(module, "__file__", "") or "") != (
            agent_dir
        ):
            del sys.modules[name]
    return agent_dir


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
