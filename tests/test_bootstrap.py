"""The zero set-up of ``python autograder.py``: what it does when it cannot set up."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from environments import bootstrap

from .conftest import ROOT, posix_only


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
        stdout = ""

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


def _fake_pip(tmp_path, code: int):
    """A stand-in for the new venv's python whose ``-m pip install`` prints like pip."""
    script = tmp_path / "python"
    last = "ERROR: no matching distribution" if code else "Successfully installed"
    lines = [f"#!{sys.executable}", "import sys", "for i in range(60):"]
    lines += ["    print(f'Collecting package{i} (from rlgrade)  |####| 100 percent')"]
    lines += [f"print({last!r})", f"sys.exit({code})", ""]
    script.write_text("\n".join(lines), encoding="utf-8")
    script.chmod(0o755)
    return str(script)


@posix_only
def test_setting_up_says_a_line_per_step_on_stderr_and_keeps_pip_quiet(tmp_path, capfd):
    bootstrap._install(_fake_pip(tmp_path, 0), dev=False)
    out, err = capfd.readouterr()
    assert out == ""  # stdout may be carrying a report (--json -)
    assert "Collecting" not in err
    lines = err.strip().splitlines()
    assert 1 <= len(lines) <= 3 and all(line.startswith("[rlgrade setup] ") for line in lines)


@posix_only
def test_pip_s_output_is_shown_when_it_fails_or_with_verbose(tmp_path, capfd):
    with pytest.raises(bootstrap.SetupFailed):
        bootstrap._install(_fake_pip(tmp_path, 1), dev=False)
    out, err = capfd.readouterr()
    assert out == ""
    assert "ERROR: no matching distribution" in err and err.count("Collecting") < 60
    bootstrap._install(_fake_pip(tmp_path, 0), dev=False, verbose=True)
    out, err = capfd.readouterr()
    assert out == "" and err.count("Collecting") == 60 and "running: " in err


def test_every_documented_command_sets_itself_up_first(monkeypatch, capsys, tmp_path):
    """The grader, every instructor verb and both runners call the set-up before they
    need numpy, pymunk or matplotlib (on a fresh clone they cannot run without it)."""
    from autograder import cli
    from environments import crawler_runner, gridworld_runner
    from environments.pacman import runner as pacman_runner

    def refuse(dev=False, verbose=False):
        raise bootstrap.SetupFailed("no network here")

    monkeypatch.setattr(bootstrap, "ensure", refuse)
    commands = {
        "rlgrade": [
            lambda: cli.main(["-q", "q1"]),
            lambda: cli.main(["verify"]),
            lambda: cli.main(["generate", "q1", "--test-dir", str(tmp_path)]),
            lambda: cli.main(["handout", str(tmp_path / "handout")]),
            lambda: cli.main(["gradescope", str(tmp_path / "a.zip")]),
            lambda: cli.main(["batch", str(tmp_path), "--csv", str(tmp_path / "g.csv")]),
        ],
        "gridworld": [lambda: gridworld_runner.main(["-a", "value", "-i", "5"])],
        "crawler": [lambda: crawler_runner.main(["--steps", "10"])],
        "pacman": [lambda: pacman_runner.main(["-n", "1"])],
    }
    for program, calls in commands.items():
        for call in calls:
            assert call() == 2
            err = capsys.readouterr().err
            assert f"{program}: setting up failed: no network here" in err
    assert os.listdir(tmp_path) == []


_BLOCKER = """
import importlib.abc, importlib.machinery, sys

class _Refuse(importlib.abc.Loader):
    def create_module(self, spec):
        raise ModuleNotFoundError(f"No module named {spec.name!r}", name=spec.name)

    def exec_module(self, module):
        pass

class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] == BLOCKED:
            return importlib.machinery.ModuleSpec(name, _Refuse())
        return None

sys.meta_path.insert(0, _Block())
"""


@pytest.mark.parametrize(
    "module, blocked, args",
    [
        (
            "environments.gridworld",
            "matplotlib",
            ["-a", "value", "--agent-dir", "reference", "--save", "v.png"],
        ),
        ("environments.crawler", "pymunk", ["--steps", "10", "--agent-dir", "reference"]),
    ],
)
def test_a_missing_dependency_is_never_blamed_on_the_agent(tmp_path, module, blocked, args):
    (tmp_path / "sitecustomize.py").write_text(
        f"BLOCKED = {blocked!r}\n" + _BLOCKER, encoding="utf-8"
    )
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    result = subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert result.returncode == 2, result.stderr
    assert f"{blocked} cannot be imported" in result.stderr
    assert "not your code" in result.stderr
    assert "agent raised" not in result.stderr and "Traceback" not in result.stderr


def test_a_reference_that_lacks_a_dependency_is_a_set_up_problem():
    from autograder.instructor.reference import _set_up_problem

    said = _set_up_problem("ModuleNotFoundError: No module named 'pymunk' (while loading)")
    assert said.startswith("pymunk cannot be imported") and "not at fault" in said
    assert _set_up_problem("ModuleNotFoundError: No module named 'util2'") is None


def test_the_dev_extra_is_what_set_up_checks():
    """Every package of pyproject's dev extra is one that set-up looks for, so a .venv
    made before a package joined the extra (mypy, say) is completed on the next run."""
    text = open(os.path.join(ROOT, "pyproject.toml"), encoding="utf-8").read()
    extra = re.search(r"^dev = \[(.*?)^\]", text, re.S | re.M).group(1)
    names = re.findall(r'^\s*"([A-Za-z0-9_.-]+)', extra, re.M)
    import_name = {"pytest-xdist": "xdist", "pyyaml": "yaml"}
    assert sorted(import_name.get(n, n) for n in names) == sorted(bootstrap.DEV)


def test_the_self_test_runs_on_every_core_unless_told(monkeypatch):
    """``--self-test`` passes ``-n`` one more than the cores it may use to pytest
    (pytest-xdist, in the dev extra); the arguments after it may choose otherwise, and
    without xdist it runs in one process."""
    import importlib.util

    from autograder import cli

    commands = []

    def run(command, **kwargs):
        commands.append(command)
        return subprocess.CompletedProcess(command, 0)

    monkeypatch.setattr(subprocess, "run", run)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    monkeypatch.delenv("PYTEST_XDIST_AUTO_NUM_WORKERS", raising=False)
    assert "xdist" in bootstrap.DEV
    for args in ([], ["-x", "tests/test_layout.py"], ["-n", "0"], ["-n4"], ["-p", "no:xdist"]):
        assert cli._self_test(args) == 0
    tests = os.path.join(ROOT, "tests")
    default = [sys.executable, "-m", "pytest", tests, "-n", "4", "--dist", "worksteal"]
    assert commands[:2] == [default, [*default, "-x", "tests/test_layout.py"]]
    assert [c[4:] for c in commands[2:]] == [["-n", "0"], ["-n4"], ["-p", "no:xdist"]]
    monkeypatch.setenv("PYTEST_XDIST_AUTO_NUM_WORKERS", "7")  # xdist's own choice stands
    cli._self_test([])
    assert commands[-1][4:6] == ["-n", "7"]
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "xdist" else real(name, *a)
    )
    cli._self_test([])
    assert commands[-1] == [sys.executable, "-m", "pytest", tests]
