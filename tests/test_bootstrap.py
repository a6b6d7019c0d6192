"""The zero set-up of ``python autograder.py``: what it does when it cannot set up."""

from __future__ import annotations

import pytest

from autograder import bootstrap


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
