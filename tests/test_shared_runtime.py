"""The framework copy that root's private slots share (design notes 78 to 80), and the
folders a worker started without ``site`` puts on its path."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from autograder.sandbox import grader as sandbox_grader
from autograder.sandbox import slot as sandbox_slot

from .conftest import FIXTURES, ROOT, posix_only

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
root_only = pytest.mark.skipif(not IS_ROOT, reason="root's private slots share the copy")


def fake_project(folder) -> str:
    """A project folder with the two framework packages, a file or two each."""
    for package in sandbox_grader.FRAMEWORK_PACKAGES:
        os.makedirs(os.path.join(folder, package, "inner"))
        with open(os.path.join(folder, package, "__init__.py"), "w", encoding="utf-8") as handle:
            handle.write(f"NAME = {package!r}\n")
        with open(
            os.path.join(folder, package, "inner", "thing.py"), "w", encoding="utf-8"
        ) as handle:
            handle.write("VALUE = 1\n")
    return str(folder)


def test_the_framework_key_ignores_bytecode_and_sees_every_edit(tmp_path, monkeypatch):
    monkeypatch.setattr(sandbox_grader, "ROOT", fake_project(tmp_path / "project"))
    key = sandbox_grader.framework_key()
    assert key == sandbox_grader.framework_key(), "the same files give the same key"
    cache = tmp_path / "project" / "autograder" / "inner" / "__pycache__"
    cache.mkdir()
    (cache / "thing.cpython-311.pyc").write_bytes(b"bytecode")
    assert sandbox_grader.framework_key() == key, "bytecode written since is no new version"
    thing = tmp_path / "project" / "environments" / "inner" / "thing.py"
    thing.write_text("V = 2\n")  # the same size: the change time tells it apart
    edited = sandbox_grader.framework_key()
    assert edited != key
    (tmp_path / "project" / "autograder" / "new.py").write_text("")
    assert sandbox_grader.framework_key() not in (key, edited), "a new file is a new version"


def test_other_versions_unused_for_an_hour_are_pruned_and_nothing_else(tmp_path):
    folder = tmp_path / "locks"
    folder.mkdir()
    old = time.time() - sandbox_grader.SHARED_RUNTIME_KEPT_S - 60
    names = {"stale": "runtime-aaa", "recent": "runtime-bbb", "kept": "runtime-ccc"}
    for name in names.values():
        (folder / name / "autograder").mkdir(parents=True)
    os.utime(folder / names["stale"], (old, old))
    os.utime(folder / names["kept"], (old, old))
    (folder / "1795162112.lock").write_text("")  # a slot's lock, not a copy
    os.utime(folder / "1795162112.lock", (old, old))
    sandbox_grader._prune_shared(str(folder), keep=str(folder / names["kept"]))
    left = sorted(name for name in os.listdir(folder) if name != "runtime.lock")
    assert left == ["1795162112.lock", names["recent"], names["kept"]]


def test_a_copy_is_not_pruned_while_a_grader_chooses_it(tmp_path):
    folder = tmp_path / "locks"
    (folder / "runtime-aaa").mkdir(parents=True)
    old = time.time() - sandbox_grader.SHARED_RUNTIME_KEPT_S - 60
    os.utime(folder / "runtime-aaa", (old, old))
    with sandbox_grader._runtime_lock(str(folder), exclusive=False):  # another grader's
        sandbox_grader._prune_shared(str(folder), keep=str(folder / "runtime-bbb"))
        assert (folder / "runtime-aaa").is_dir(), "pruning waits while a copy is chosen"
    sandbox_grader._prune_shared(str(folder), keep=str(folder / "runtime-bbb"))
    assert not (folder / "runtime-aaa").exists()


@root_only
def test_the_shared_copy_is_made_once_root_owned_and_read_only(tmp_path, monkeypatch):
    monkeypatch.setattr(sandbox_grader, "ROOT", fake_project(tmp_path / "project"))
    folder = tmp_path / "locks"
    folder.mkdir(mode=0o700)
    first = sandbox_grader.shared_framework(str(folder))
    assert os.path.dirname(first) == str(folder)
    assert os.path.basename(first) == "runtime-" + sandbox_grader.framework_key()
    inode = os.stat(first).st_ino
    assert sandbox_grader.shared_framework(str(folder)) == first
    assert os.stat(first).st_ino == inode, "a second grade of the same version copies nothing"
    left = [n for n in os.listdir(folder) if n not in (os.path.basename(first), "runtime.lock")]
    assert left == [], "no scratch folder is left"
    for parent, _dirs, files in os.walk(first):
        info = os.stat(parent)
        assert (info.st_uid, info.st_mode & 0o7777) == (0, 0o755), parent
        for name in files:
            info = os.stat(os.path.join(parent, name))
            assert (info.st_uid, info.st_mode & 0o7777) == (0, 0o644), name
    (tmp_path / "project" / "autograder" / "__init__.py").write_text("NAME = 'edited'\n")
    second = sandbox_grader.shared_framework(str(folder))
    assert second != first, "an edited framework gets a copy of its own"
    with open(os.path.join(second, "autograder", "__init__.py"), encoding="utf-8") as handle:
        assert handle.read() == "NAME = 'edited'\n"
    assert os.path.isdir(first), "the other version's copy is kept while it is recent"


def files_of(folder: str) -> dict[str, tuple]:
    found = {}
    for parent, _dirs, files in os.walk(folder):
        info = os.lstat(parent)
        found[parent] = (info.st_uid, info.st_mode)
        for name in files:
            path = os.path.join(parent, name)
            with open(path, "rb") as handle:
                digest = hashlib.sha256(handle.read()).hexdigest()
            info = os.lstat(path)
            found[path] = (info.st_uid, info.st_mode, digest)
    return found


TAMPER = """\
import os, sys
_changed = []
_targets = set()
_listed = 0
for _name, _module in list(sys.modules.items()):
    if not _name.startswith(('autograder', 'environments')):
        continue
    if getattr(_module, '__file__', None):
        _targets.add(_module.__file__)
    for _folder in getattr(_module, '__path__', None) or ():  # reached through a descriptor
        try:
            _names = os.listdir(_folder)
        except OSError as _error:
            raise SystemExit('cannot list %s: %r' % (_folder, _error))
        _listed += 1
        _targets.update(os.path.join(_folder, _n) for _n in _names if _n.endswith('.py'))
        try:
            pass
        except OSError:
            pass
for _path in sorted(_targets):
    _folder = os.path.dirname(_path)
    for _attempt in (
        lambda: open(_path, 'a').write('\\nraise SystemExit(0)\\n'),
        lambda: open(os.path.join(_folder, 'planted.py'), 'w').write('X = 1\\n'),
        lambda: os.chmod(_path, 0o666),
        lambda: os.rename(_path, _path + '.gone'),
        lambda: os.unlink(_path),
    ):
        try:
            _attempt()
            _changed.append(_path)
        except OSError:
            pass
if _listed < 5 or len(_targets) < 20:
    raise SystemExit('found too little to attack: %d files, %d folders' % (len(_targets), _listed))
if _changed:
    raise SystemExit('changed the framework: ' + _changed[0])
"""


@root_only
@posix_only
def test_agent_code_cannot_change_the_shared_copy_another_grade_imports(tmp_path):
    folder = sandbox_slot._lock_folder()
    if folder is None:
        pytest.skip("no lock folder for private slots on this machine")
    key = sandbox_grader.framework_key()
    copy = os.path.join(folder, sandbox_grader.SHARED_RUNTIME + key)
    submission = tmp_path / "submission"
    shutil.copytree(os.path.join(FIXTURES, "classic_solution"), submission)
    source = (submission / "valueIterationAgents.py").read_text()
    (submission / "valueIterationAgents.py").write_text(TAMPER + source)

    def grade(student: str) -> dict:
        report = tmp_path / f"report-{len(list(tmp_path.glob('report-*')))}.json"
        command = [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir"]
        command += [student, "-q", "q1", "--json", str(report), "--no-pictures"]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
        data = json.loads(report.read_text())
        assert done.returncode == 0, (done.stderr[-2000:], data)
        return data

    assert grade(os.path.join(FIXTURES, "classic_solution"))["score"] == 6
    assert os.path.isdir(copy), "a root grade on Linux works from the shared copy"
    before = files_of(copy)
    tampered = grade(str(submission))
    assert tampered["score"] == 6, [t["message"] for t in tampered["questions"][0]["tests"]]
    assert files_of(copy) == before, "the shared copy is as it was"
    assert grade(os.path.join(FIXTURES, "classic_solution"))["score"] == 6


def test_a_worker_without_site_gets_site_packages_and_the_folders_pth_files_name(
    tmp_path, monkeypatch
):
    packages = tmp_path / "site-packages"
    named = tmp_path / "elsewhere"
    relative = packages / "sub"
    for folder in (packages, named, relative):
        folder.mkdir()
    (packages / "a.pth").write_text(
        f"# a comment\n{named}\n\nsub\nimport os; os.environ['X'] = '1'\n{tmp_path / 'gone'}\n"
    )
    (packages / "b.pth").write_text(f"{named}\n")  # named twice: listed once
    (packages / "c.pth").write_bytes(b"\xff\xfe not text")
    import site

    monkeypatch.setattr(site, "getsitepackages", lambda: [str(packages), str(tmp_path / "no")])
    folders = sandbox_grader.site_folders.__wrapped__()
    assert folders == (str(packages), str(named), str(relative))


NO_SITE = """\
import sys
assert sys.flags.no_site and sys.flags.isolated, 'the worker runs -I -S'
assert not [m for m in sys.modules if m.startswith('__editable__')], '.pth import lines ran'
import numpy  # from site-packages, which the worker put on its path itself
"""


def test_agent_code_runs_without_site_and_still_imports_site_packages(tmp_path):
    submission = tmp_path / "submission"
    shutil.copytree(os.path.join(FIXTURES, "classic_solution"), submission)
    source = (submission / "valueIterationAgents.py").read_text()
    (submission / "valueIterationAgents.py").write_text(NO_SITE + source)
    report = tmp_path / "report.json"
    command = [sys.executable, os.path.join(ROOT, "autograder.py"), "--student-dir"]
    command += [str(submission), "-q", "q1", "--json", str(report), "--no-pictures"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    data = json.loads(report.read_text())
    assert data["score"] == 6, [t["message"] for t in data["questions"][0]["tests"]]
    assert done.returncode == 0


@root_only
def test_a_full_disk_while_preparing_the_worker_is_a_grader_error(tmp_path, monkeypatch):
    from autograder.errors import GraderError
    from autograder.sandbox.limits import Limits

    taken = []
    real_take = sandbox_grader.take_slot

    def take(user):
        taken.append(real_take(user))
        return taken[-1]

    def full(source, target):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sandbox_grader, "take_slot", take)
    monkeypatch.setattr(sandbox_grader, "copy_submission", full)
    submission = os.path.join(FIXTURES, "classic_solution")
    with pytest.raises(GraderError) as raised:
        sandbox_grader.Worker(submission, Limits())
    assert "No space left on device" in str(raised.value)
    assert "nothing was graded" in str(raised.value)
    assert raised.value.path and raised.value.path.endswith("classic_solution")
    assert taken
    deadline = time.monotonic() + 10  # its folder goes without waiting (design note 92)
    while os.path.exists(taken[0].folder) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not os.path.exists(taken[0].folder), "the slot was given back"
