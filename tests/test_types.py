"""The type check of ``.ci/run`` (mypy, configured in pyproject's ``[tool.mypy]``), here
too so that the suite every developer runs before a merge catches what CI would."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pytest

from .conftest import ROOT


def test_the_framework_type_checks_for_the_oldest_python_students_bring():
    if importlib.util.find_spec("mypy") is None:
        pytest.fail(
            "mypy is not installed (it is in the dev extra): run "
            "`.venv/bin/pip install -e '.[dev]'`"
        )
    done = subprocess.run(
        [sys.executable, "-m", "mypy"],  # files and Python version from pyproject.toml
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
