"""A grade's start-up: what the grader and the worker load before their first answer,
and the plain data classes (:mod:`autograder.records`) that keep dataclasses out of it."""

from __future__ import annotations

import copy
import os
import stat
import subprocess
import sys
import time

import pytest

from autograder.records import field, record

from .conftest import ROOT
from .test_sandbox import modules_after

# Modules a grade's start does without (design note 89): each costs milliseconds.
HEAVY_AT_START = (
    *("dataclasses", "inspect", "typing", "ast", "hashlib", "traceback"),
    *("numpy", "pymunk", "matplotlib"),
)


@record
class Point:
    x: int
    y: int = 0
    tags: list = field(default_factory=list)


@record(frozen=True)
class Name:
    first: str
    last: str = ""


def test_a_record_takes_its_fields_by_position_and_name_with_defaults():
    point = Point(1)
    assert (point.x, point.y, point.tags) == (1, 0, [])
    assert Point(1, 2, ["a"]).tags == ["a"]
    assert Point(y=3, x=4) == Point(4, 3)
    assert Point(1).tags is not Point(1).tags  # a factory's default is made anew
    with pytest.raises(TypeError):
        Point()  # x has no default
    with pytest.raises(TypeError):
        Point(1, 2, [], 4)
    with pytest.raises(TypeError):
        Point(1, z=2)


def test_a_record_compares_by_value_and_shows_its_fields():
    assert Point(1, 2) == Point(1, 2)
    assert Point(1, 2) != Point(2, 1)
    assert Point(1, 2, ["a"]) != Point(1, 2)
    assert Point(1) != Name("1")  # another class is never equal
    assert repr(Point(1, 2)) == "Point(x=1, y=2, tags=[])"
    assert Point.__match_args__ == ("x", "y", "tags")
    with pytest.raises(TypeError):
        hash(Point(1))  # compares by value, can change: unhashable, as a data class


def test_a_record_that_holds_itself_shows_an_ellipsis():
    point = Point(1)
    point.tags.append(point)
    assert repr(point) == "Point(x=1, y=0, tags=[...])"


def test_a_frozen_record_refuses_changes_and_hashes_by_value():
    name = Name("Ada", "Lovelace")
    with pytest.raises(AttributeError):
        name.first = "Grace"
    with pytest.raises(AttributeError):
        del name.last
    assert name.first == "Ada"
    assert hash(name) == hash(Name("Ada", "Lovelace"))
    assert {name, Name("Ada", "Lovelace")} == {name}
    assert copy.copy(name) == name and copy.deepcopy(name) == name


def test_a_field_without_default_after_one_with_is_refused():
    with pytest.raises(TypeError, match="follows a default"):

        @record
        class Wrong:
            a: int = 0
            b: int


def test_the_framework_records_behave_as_before():
    from autograder.discovery import Question, TestCase
    from autograder.results import Outcome

    first, second = Outcome(False), Outcome(False)
    first.details["x"] = 1
    assert second.details == {}  # each outcome its own details
    question = Question("q1", "title", 3.0)
    assert question.tests == [] and question.depends_on == [] and question.scoring == "per_test"
    test = TestCase(id="a.json", path="p", kind="value_iteration", data={})
    assert copy.copy(test) == test and test.timeout_s is None


def imported_by(*arguments: str) -> set[str]:
    """The modules a run of ``autograder.py`` (this interpreter) imported, as
    ``-X importtime`` lists them."""
    command = [sys.executable, "-X", "importtime", "autograder.py", *arguments]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-500:] + done.stderr[-500:]
    lines = [line for line in done.stderr.splitlines() if line.startswith("import time:")]
    return {line.rsplit("|", 1)[1].strip() for line in lines[1:]}


def test_a_grade_of_a_gridworld_question_loads_no_dataclasses_typing_or_inspect():
    imported = imported_by("--student-dir", "reference", "-q", "q12", "--no-pictures")
    assert "autograder.grading" in imported and "autograder.kinds._passive" in imported
    assert not imported & set(HEAVY_AT_START), sorted(imported & set(HEAVY_AT_START))


def test_the_worker_loads_no_dataclasses_typing_or_inspect_for_a_gridworld_test():
    loaded = modules_after(
        "from autograder.sandbox import child\n"
        "from autograder import kinds\n"
        "for name in ('direct_evaluation', 'td_learning', 'value_iteration',"
        " 'q_learning_replay'):\n"
        "    kinds.get(name)\n"
    )
    assert "autograder.kinds.direct_evaluation" in loaded
    assert not loaded & set(HEAVY_AT_START), sorted(loaded & set(HEAVY_AT_START))


def test_the_worker_loads_no_dataclasses_typing_or_inspect_for_a_pacman_test():
    loaded = modules_after(
        "from autograder.sandbox import child\n"
        "from autograder import kinds\n"
        "for name in ('pacman_replay', 'pacman_live', 'analysis_policy'):\n"
        "    kinds.get(name)\n"
    )
    assert "environments.pacman.play" in loaded
    heavy = set(HEAVY_AT_START) - {"numpy"}  # the feature extractors' own import
    assert not loaded & heavy, sorted(loaded & heavy)


def test_the_contract_of_the_kinds_is_still_at_its_old_address():
    from autograder import kinds
    from autograder.kinds._contract import TestKind

    assert kinds.TestKind is TestKind
    with pytest.raises(AttributeError):
        kinds.NoSuchThing  # noqa: B018
    assert "typing" in sys.modules  # the contract is a typing.Protocol


def test_the_start_hashes_with_the_interpreters_sha256_then_with_hashlib(monkeypatch):
    import hashlib

    from autograder import manifest

    builtin = manifest._builtin_sha256()
    assert builtin is not None  # CPython builds have it (3.10 to 3.13)
    data = bytes(range(256)) * 1000
    assert builtin(data).hexdigest() == hashlib.sha256(data).hexdigest()
    monkeypatch.setattr(manifest, "_hashed", [0])
    monkeypatch.delitem(sys.modules, "_hashlib")  # as at a grade's start
    assert type(manifest.sha256(data)) is type(builtin())  # the first bytes: no hashlib
    big = b"x" * (manifest.BUILTIN_BYTES + 1)
    assert type(manifest.sha256(big)) is type(hashlib.sha256())  # past the budget
    assert manifest.digest(b"a\r\nb") == hashlib.sha256(b"a\nb").hexdigest()


IS_ROOT_ON_LINUX = sys.platform.startswith("linux") and hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.mark.skipif(not IS_ROOT_ON_LINUX, reason="root on Linux: private slots")
def test_files_an_earlier_holder_left_are_gone_before_the_first_request(monkeypatch, tmp_path):
    """A user id new to the lock folder may still own files from before a reboot: they
    are removed while the worker boots, and gone when the first request can be sent."""
    from autograder.sandbox import grader, slot

    uid = slot.UID_BLOCKS[0][0] + 1000 + os.getpid() % 100_000
    lock = os.path.join(slot._lock_folder(), str(uid))
    assert not os.path.exists(lock), "the id is held"
    monkeypatch.setattr(slot, "_candidates", lambda: iter([uid]))
    left = [os.path.join(folder, f"rlgrade-left-{os.getpid()}") for folder in ("/tmp", "/var/tmp")]
    for path in left:
        with open(path, "w", encoding="utf-8") as handle:
            handle.write("a file of the last holder")
        os.chown(path, uid, uid)
    worker = grader.Worker(os.path.join(ROOT, "reference"))
    try:
        assert worker.slot is not None and worker.slot.uid == uid
        assert worker.slot.files_left and all(os.path.exists(path) for path in left)
        worker.start()
        assert not worker.slot.files_left
        assert not any(os.path.exists(path) for path in left)
        assert worker.ready() is None
    finally:
        worker.close()
        for path in left:
            if os.path.exists(path):
                os.unlink(path)


def test_a_folder_removed_later_is_closed_at_once_and_gone_soon(tmp_path):
    from autograder.sandbox import slot

    folder = tmp_path / "slot"
    (folder / "agent" / "sub").mkdir(parents=True)
    (folder / "agent" / "sub" / "a.py").write_text("x = 1\n", encoding="utf-8")
    os.chmod(folder, 0o755)
    slot.remove_later(str(folder))
    if folder.exists():
        assert stat.S_IMODE(os.stat(folder).st_mode) == 0o700  # nobody else's from now
    deadline = time.monotonic() + 10
    while folder.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not folder.exists()
    slot.remove_later(str(folder))  # gone already: nothing to do, nothing raised


def test_a_folder_is_removed_at_once_where_there_is_no_rm(monkeypatch, tmp_path):
    from autograder.sandbox import slot

    monkeypatch.setattr(slot, "RM", str(tmp_path / "no-rm-here"))
    folder = tmp_path / "slot"
    (folder / "tmp").mkdir(parents=True)
    slot.remove_later(str(folder))
    assert not folder.exists()


@pytest.mark.skipif(not IS_ROOT_ON_LINUX, reason="root on Linux: private slots")
def test_a_closed_slot_frees_its_id_and_its_folder_goes():
    from autograder.sandbox import slot

    taken = slot.take()
    assert taken is not None and taken.private
    folder, lock = taken.folder, taken._lock_path
    taken.close()
    assert not os.path.exists(lock)
    assert not os.path.exists(folder) or stat.S_IMODE(os.stat(folder).st_mode) == 0o700
    deadline = time.monotonic() + 10
    while os.path.exists(folder) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not os.path.exists(folder)


def test_a_worker_leaves_out_of_its_path_a_checkout_that_a_pth_file_names(tmp_path, monkeypatch):
    """An editable install names the project's folder in a .pth file; the worker imports
    the framework from its own folder, and a project folder (closed to other users by a
    root grader) is not on its path. Other folders of .pth files are."""
    import site

    from autograder.sandbox import grader

    packages = tmp_path / "site-packages"
    packages.mkdir()
    checkout = tmp_path / "another-checkout"
    (checkout / "autograder" / "sandbox").mkdir(parents=True)
    (checkout / "autograder" / "sandbox" / "child.py").write_text("", encoding="utf-8")
    library = tmp_path / "library"
    library.mkdir()
    (packages / "__editable__.rlgrade.pth").write_text(f"{checkout}\n", encoding="utf-8")
    (packages / "library.pth").write_text(f"{library}\nimport os\n", encoding="utf-8")
    monkeypatch.setattr(site, "getsitepackages", lambda: [str(packages)])
    grader.site_folders.cache_clear()
    try:
        assert grader.site_folders() == (str(packages), str(library))
    finally:
        grader.site_folders.cache_clear()


def test_the_compiled_validator_loads_in_a_thread_the_first_use_waits_for(monkeypatch):
    import threading

    from autograder import schema

    loaded_in, release = [], threading.Event()

    def load():
        release.wait(10)
        loaded_in.append(threading.current_thread())
        return "the library"

    monkeypatch.setattr(schema, "_library", [])
    monkeypatch.setattr(schema, "_load_library", load)
    schema.prepare(background=True)
    assert loaded_in == []  # the grade goes on meanwhile
    release.set()
    assert schema._rs() == "the library"  # waits for the thread, loads nothing twice
    assert len(loaded_in) == 1 and loaded_in[0] is not threading.main_thread()
    schema.prepare(background=True)  # loaded: nothing more
    assert schema._library == ["the library"]


def test_a_validator_that_fails_to_load_in_its_thread_fails_where_it_is_used(monkeypatch):
    from autograder import schema
    from autograder.errors import GraderError

    def broken():
        raise GraderError("no schema file common", "test_cases/schema/common.json")

    monkeypatch.setattr(schema, "_library", [])
    monkeypatch.setattr(schema, "_load_library", broken)
    schema.prepare(background=True)  # nothing said in the thread
    with pytest.raises(GraderError, match="no schema file common"):
        schema._rs()


@pytest.mark.skipif(not hasattr(os, "pidfd_open"), reason="Linux: a process descriptor")
def test_the_end_of_a_worker_is_seen_when_it_comes_not_at_the_next_poll(monkeypatch):
    """Popen.wait with a timeout polls with growing sleeps; the grader waits on the
    process's descriptor instead, so no sleep is needed to see the end."""
    from autograder.sandbox import grader

    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.2)"])

    def no_sleeping(seconds):
        raise AssertionError("slept to poll for the end of a process")

    monkeypatch.setattr(time, "sleep", no_sleeping)
    grader.wait_for_end(process, 30)
    assert process.returncode == 0
    grader.wait_for_end(process, 30)  # ended and reaped: returns at once
