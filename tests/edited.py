"""A copy of the reference agents with one change: a student's file, made to order."""

from __future__ import annotations

import os
import shutil

from .conftest import ROOT


def reference_with(folder, file: str, old: str, new: str) -> str:
    """``folder`` holding the reference's agent files, ``file`` with ``old`` (which must
    be there) replaced once by ``new``; the folder's path."""
    os.makedirs(folder, exist_ok=True)
    for name in os.listdir(os.path.join(ROOT, "reference")):
        if name.endswith(".py"):
            shutil.copy(os.path.join(ROOT, "reference", name), folder)
    path = os.path.join(folder, file)
    with open(path, encoding="utf-8") as handle:
        source = handle.read()
    assert old in source, f"{old!r} is no longer in reference/{file}"
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(source.replace(old, new, 1))
    return str(folder)
