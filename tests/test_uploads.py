"""Submissions in the shapes students upload them: the agent files found wherever a zip
put them, a file named like one of Python's modules that replaces nothing, and, when
the agent files are not where they must be, a message that says what was uploaded."""

from __future__ import annotations

import json
import os
import shutil
import zipfile

import pytest

from autograder.instructor import batch
from autograder.paths import AGENT_FILE_NAMES, find_agent_folder

from .conftest import ROOT, posix_only, run_cli

REFERENCE = os.path.join(ROOT, "reference")


def agent_files(folder) -> None:
    os.makedirs(folder, exist_ok=True)
    for name in AGENT_FILE_NAMES:
        shutil.copy(os.path.join(REFERENCE, name), folder)


def graded(folder, questions="q1,q12"):
    done = run_cli("--student-dir", folder, "-q", questions, "--json", "-")
    return done, json.loads(done.stdout)


def messages(report) -> str:
    return "\n".join(t["message"] for q in report["questions"] for t in q["tests"])


@pytest.mark.parametrize(
    "where, stray",
    [
        ("myproject/student", None),  # the project zipped with its folders
        ("student", "test.py"),  # a file of the student's own beside the folder
        ("student", "tests/test_mine.py"),
    ],
)
def test_the_agent_files_are_found_below_the_upload(tmp_path, where, stray):
    upload = tmp_path / "upload"
    agent_files(upload / where)
    if stray:
        (upload / stray).parent.mkdir(parents=True, exist_ok=True)
        (upload / stray).write_text("print('mine')\n")
    assert find_agent_folder(str(upload)) == str(upload / where)
    done, report = graded(upload)
    assert done.returncode == 0, messages(report)
    assert report["score"] == report["max_score"] == 8


def test_two_folders_of_agent_files_are_named_not_chosen(tmp_path):
    upload = tmp_path / "upload"
    agent_files(upload / "a")
    agent_files(upload / "b")
    assert find_agent_folder(str(upload)) == str(upload)
    done, report = graded(upload, "q1")
    assert done.returncode == 1
    assert "the upload has a/valueIterationAgents.py, b/valueIterationAgents.py" in messages(report)


@pytest.mark.parametrize(
    "name",
    ["valueIterationAgents (1).py", "ValueIterationAgents.py", "valueIterationAgents.py.txt"],
)
def test_a_file_not_found_names_the_file_that_looks_meant(tmp_path, name):
    upload = tmp_path / "upload"
    agent_files(upload)
    os.rename(upload / "valueIterationAgents.py", upload / name)
    done, report = graded(upload, "q1")
    assert done.returncode == 1
    assert f"the upload has {name}: upload valueIterationAgents.py itself" in messages(report)


@posix_only
def test_a_folder_that_is_a_symbolic_link_is_left_out_not_a_grader_error(tmp_path):
    outside = tmp_path / "outside"
    agent_files(outside)
    upload = tmp_path / "upload"
    upload.mkdir()
    os.symlink(outside, upload / "proj")
    done, report = graded(upload, "q1")
    assert done.returncode == 1, done.stderr  # not followed: no agent file found, no exit 2
    assert all(t["status"] == "failed" for q in report["questions"] for t in q["tests"])
    if os.geteuid() == 0:  # as root the worker grades a copy, which leaves the link out
        assert "proj (a symbolic link, not followed)" in json.dumps(report["notes"])


@pytest.mark.parametrize(
    "module, source",
    [("heapq", "raise RuntimeError('my heapq')\n"), ("traceback", "VALUE = 1\n")],
)
def test_a_file_named_like_a_python_module_replaces_nothing(tmp_path, module, source):
    upload = tmp_path / "upload"
    agent_files(upload)
    (upload / f"{module}.py").write_text(source)
    done, report = graded(upload, "q1")
    assert done.returncode == 0, messages(report)  # util's queue is Python's heapq
    vi = upload / "valueIterationAgents.py"
    code = vi.read_text().replace(
        "    def computeQValueFromValues(self, state, action):\n",
        "    def computeQValueFromValues(self, state, action):\n        1 / 0\n",
    )
    vi.write_text(code)
    done, report = graded(upload, "q1")
    assert done.returncode == 1
    assert "ZeroDivisionError" in messages(report)
    assert "valueIterationAgents.py, line" in messages(report)  # traceback is Python's


def test_a_zip_unpacks_within_the_copys_limits_and_with_windows_names(tmp_path):
    archive = tmp_path / "upload.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as upload:
        for name in AGENT_FILE_NAMES:
            upload.write(os.path.join(REFERENCE, name), "student\\" + name)
        upload.writestr("zeros.bin", b"\0" * (20 << 20))  # 20 KB zipped, 20 MB unzipped
    folder = batch._unpack(str(archive), str(tmp_path / "scratch"))
    assert not os.path.exists(os.path.join(folder, "zeros.bin"))
    assert find_agent_folder(folder) == os.path.join(folder, "student")
    assert sorted(os.listdir(os.path.join(folder, "student"))) == sorted(AGENT_FILE_NAMES)


def test_an_agent_file_that_imports_one_not_uploaded_says_which_to_upload(tmp_path):
    upload = tmp_path / "upload"
    upload.mkdir()
    shutil.copy(os.path.join(REFERENCE, "passiveAgents.py"), upload)  # builds on q-learning
    done, report = graded(upload, "q12")
    assert done.returncode == 1
    assert "hint: one of your files imports qlearningAgents: upload qlearningAgents.py too" in (
        messages(report)
    )


@posix_only
@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="a root grade's copy")
def test_a_file_name_with_a_newline_stays_on_one_line_in_the_note(tmp_path):
    upload = tmp_path / "upload"
    agent_files(upload)
    os.symlink("/etc/passwd", upload / "evil\nname")
    done, report = graded(upload, "q12")
    assert done.returncode == 0, messages(report)
    (note,) = [n for n in report["notes"] if "left out" in n]
    assert "evil\\nname (a symbolic link, not followed)" in note and "\n" not in note


def test_a_helper_named_like_a_python_module_the_framework_does_not_use_imports(tmp_path):
    upload = tmp_path / "upload"
    agent_files(upload)
    (upload / "test.py").write_text("HELPED = True\n")  # Python has a test package too
    vi = upload / "valueIterationAgents.py"
    vi.write_text("from test import HELPED\n" + vi.read_text())
    done, report = graded(upload, "q1")
    assert done.returncode == 0, messages(report)


def test_a_file_named_like_a_module_the_framework_imports_in_turn_replaces_nothing(tmp_path):
    """pymunk imports logging and platform when the first crawler is built, after the
    agent folder is first on the path: files of those names are not what it gets, and a
    helper named like a module nothing of the framework imports is still the student's."""
    upload = tmp_path / "upload"
    agent_files(upload)
    for module in ("logging", "platform"):
        (upload / f"{module}.py").write_text(f"raise ImportError('my {module}')\n")
    (upload / "test.py").write_text("HELPED = True\n")
    q = upload / "qlearningAgents.py"
    q.write_text("from test import HELPED\n" + q.read_text())
    done, report = graded(upload, "q9")
    assert done.returncode == 0, messages(report)


def test_two_agent_folders_loaded_in_one_process_each_import_their_own_files(tmp_path):
    import sys

    from environments import loading

    folders = [tmp_path / "a", tmp_path / "b"]
    for folder in folders:
        agent_files(folder)
    loaded = []
    for folder in folders:  # passiveAgents imports qlearningAgents by name
        passive = loading.load_agent_module(str(folder), "passiveAgents")
        loaded.append(sys.modules[passive.QLearningAgent.__module__].__file__)
    assert loaded == [str(folder / "qlearningAgents.py") for folder in folders]


def test_every_module_the_framework_imports_is_shielded_from_agent_folders():
    import ast
    import sys

    from environments import classic
    from environments.loading import FRAMEWORK_IMPORTS

    imported = set()
    for folder in ("autograder", "environments"):
        for base, _dirs, files in os.walk(os.path.join(ROOT, folder)):
            for name in files:
                if not name.endswith(".py"):
                    continue
                with open(os.path.join(base, name), encoding="utf-8") as handle:
                    tree = ast.parse(handle.read())
                for node in ast.walk(tree):
                    if isinstance(node, ast.Import):
                        imported |= {alias.name.split(".")[0] for alias in node.names}
                    elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                        imported.add(node.module.split(".")[0])
    outside = {n for n in imported - {"autograder", "environments"} if not n.startswith("_")}
    outside -= set(classic.SHORT_NAMES)  # registered before any agent folder
    assert not outside - FRAMEWORK_IMPORTS, sorted(outside - FRAMEWORK_IMPORTS)
    assert "heapq" in FRAMEWORK_IMPORTS and "test" not in FRAMEWORK_IMPORTS
    libraries = {"numpy", "pymunk", "matplotlib", "gymnasium", "jsonschema_rs"}
    assert all(n in sys.stdlib_module_names or n in libraries for n in FRAMEWORK_IMPORTS)


def test_a_zip_s_other_folders_never_crowd_out_the_agent_files(tmp_path):
    archive = tmp_path / "upload.zip"
    with zipfile.ZipFile(archive, "w") as upload:
        for index in range(600):  # a .git or venv zipped first, past the 500 files kept
            upload.writestr(f"work/.git/objects/{index}.py", "x = 1\n")
        for name in AGENT_FILE_NAMES:
            upload.write(os.path.join(REFERENCE, name), "student/" + name)
    folder = batch._unpack(str(archive), str(tmp_path / "scratch"))
    assert sorted(os.listdir(os.path.join(folder, "student"))) == sorted(AGENT_FILE_NAMES)
