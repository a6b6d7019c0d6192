"""The support modules that agent code imports by their classic short names.

Agent files written in the CS188 dialect begin with ``import util``, ``import mdp``,
``from learningAgents import ReinforcementAgent`` and so on. Those names are generic, so
they are never installed into site-packages. Instead :func:`install` registers this
package's modules in ``sys.modules`` under the short names, which means:

* agent code and the framework share one module object per module (never loaded twice);
* a ``util.py`` lying in a student's folder can never shadow the trusted copy, because
  ``sys.modules`` is consulted before ``sys.path``.
"""

from __future__ import annotations

import importlib
import sys

SHORT_NAMES = (
    "util",
    "mdp",
    "environment",
    "game",
    "learningAgents",
    "featureExtractors",
    "layout",
    "pacman",
    "ghostAgents",
    "pacmanAgents",
)


class _ShortNames:
    """The import system's first finder: a classic short name (``util``, ``mdp``...) is
    this package's module, imported when agent code first asks for it (Pac-Man's engine
    costs a gridworld test nothing) and then kept in ``sys.modules`` under both names.
    Being first, it answers before any folder on ``sys.path`` is looked at."""

    @staticmethod
    def find_spec(name, path=None, target=None):
        if path is not None or name not in SHORT_NAMES:
            return None
        import importlib.util

        return importlib.util.spec_from_loader(name, _ShortNames)

    @staticmethod
    def create_module(spec):
        module = importlib.import_module(f"{__name__}.{spec.name}")
        spec.loader_state = module.__spec__  # the import system sets the short name's spec
        return module

    @staticmethod
    def exec_module(module):
        # Imported (and run) under its own name by create_module; its own spec put back.
        own = getattr(module.__spec__, "loader_state", None)
        if own is not None:
            module.__spec__ = own


def install(eager: bool = False) -> None:
    """Make the classic short names resolve to the trusted modules of this package: those
    already imported at once, the others when first imported (``eager``: all now)."""
    if not any(finder is _ShortNames for finder in sys.meta_path):
        sys.meta_path.insert(0, _ShortNames)
    elif sys.meta_path[0] is not _ShortNames:
        sys.meta_path.remove(_ShortNames)
        sys.meta_path.insert(0, _ShortNames)
    for name in SHORT_NAMES:
        full = f"{__name__}.{name}"
        if eager:
            importlib.import_module(full)
        module = sys.modules.get(full)
        if module is not None:
            sys.modules[name] = module
        elif getattr(sys.modules.get(name), "__name__", full) != full:
            del sys.modules[name]  # someone else's module of that name: never agent code's


def installed() -> bool:
    """True when every short name resolves to this package's module (now or when first
    imported)."""
    if not sys.meta_path or sys.meta_path[0] is not _ShortNames:
        return False
    return all(
        getattr(sys.modules.get(name), "__name__", f"{__name__}.{name}") == f"{__name__}.{name}"
        for name in SHORT_NAMES
    )
