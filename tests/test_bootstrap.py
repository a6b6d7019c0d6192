"""The zero set-up of ``python autograder.py``: what it does when it cannot set up."""

from __future__ import annotations

import os
import re
import subprocess

import pytest

from autograder import bootstrap

from .conftest import ROOT


def test_nothing_happens_when_the_dependencies_are_there(monkeypatch):
    monkeypatch.setattr(bootstrap, "missing", lambda dev=False: [])
    monkeypatch.setattr(bootstrap, "_rerun", lambda *a: pytest.fail("must not run again"))
    bootstrap.ensure(dev=True)


def test_after_an_install_that_did_not_help_it_says_what_to_run(monkeypatch):
    monkeypatch.setattr(bootstrap, "missing", lambda dev=False: ["pymunk"])
    monkeypatch.setenv("RLGRADE_BOOTSTRAPPED", "installed")
    with pytest.raises(bootstrap.SetupFailed) as error:
        bootstrap.ensure()
    text = str(error.value)
    assert "pymunk still cannot be imported" in text
    assert "-m venv .venv" in text and "pip install -e ." in text


def test_a_failed_pip_install_says_what_to_run(monkeypatch):
    class Result:
        returncode = 1

    monkeypatch.setattr(bootstrap.subprocess, "run", lambda *a, **k: Result())
    with pytest.raises(bootstrap.SetupFailed) as error:
        bootstrap._install("python", dev=True)
    assert "are you offline?" in str(error.value)
    assert 'pip install -e ".[dev]"' in str(error.value)


def test_outside_the_venv_it_creates_one_and_runs_again_inside(monkeypatch, tmp_path):
    calls = []
    monkeypatch.setattr(bootstrap, "missing", lambda dev=False: ["numpy"])
    monkeypatch.delenv("RLGRADE_BOOTSTRAPPED", raising=False)
    monkeypatch.setattr(bootstrap, "VENV", str(tmp_path / ".venv"))
    monkeypatch.setattr(bootstrap, "_inside_our_venv", lambda: False)
    monkeypatch.setattr(bootstrap, "_create_venv", lambda dev: calls.append("create"))

    def rerun(python, state):
        calls.append(("rerun", python.startswith(str(tmp_path)), state))
        raise SystemExit(0)

    monkeypatch.setattr(bootstrap, "_rerun", rerun)
    with pytest.raises(SystemExit):
        bootstrap.ensure()
    assert calls == ["create", ("rerun", True, "venv")]


def _old_pythons():
    """Interpreters older than 3.10 on this machine (pyenv's, or on the PATH)."""
    import glob
    import shutil

    found = sorted(glob.glob(os.path.expanduser("~/.pyenv/versions/[23].*/bin/python")))
    found += [p for p in (shutil.which(f"python3.{m}") for m in range(6, 10)) if p]
    return [p for p in found if not re.search(r"/3\.(1[0-9])", p)][:3]


@pytest.mark.parametrize("python", _old_pythons() or [None])
def test_an_old_python_gets_a_sentence_not_a_traceback(python):
    if python is None:
        pytest.skip("no Python older than 3.10 on this machine")
    for command in (["autograder.py", "-q", "q1"], ["-m", "autograder", "verify"]):
        result = subprocess.run(
            [python, *command], cwd=ROOT, capture_output=True, text=True, timeout=60
        )
        assert result.returncode == 2
        assert result.stderr.startswith("rlgrade needs Python 3.10 or newer; this is Python")
        assert "Traceback" not in result.stderr
