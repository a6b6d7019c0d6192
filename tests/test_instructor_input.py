"""Bad input to ``generate`` and ``batch``: a clear error (exit 2), never a traceback,
and nothing written or graded for nothing."""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys

from .conftest import ROOT

SPEC = os.path.join(ROOT, "test_cases", "specs", "q1.json")


def generate(spec_dir, test_dir, *args, file_limit=None):
    """``python -m autograder generate q1`` with these folders (``file_limit``: the
    largest file, in bytes, the process may write)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    return subprocess.run(
        [sys.executable, "-m", "autograder", "generate", "q1"]
        + ["--spec-dir", str(spec_dir), "--test-dir", str(test_dir), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit if file_limit else None,
    )


def spec_folder(tmp_path, edit=None):
    """A spec folder holding q1's spec, changed by ``edit`` (spec -> the new document)."""
    folder = tmp_path / "specs"
    folder.mkdir()
    with open(SPEC, encoding="utf-8") as handle:
        spec = json.load(handle)
    if edit is not None:
        spec = edit(spec)
    (folder / "q1.json").write_text(json.dumps(spec), encoding="utf-8")
    return folder


def assert_clear_error(result, *words):
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in result.stderr, result.stderr


def test_a_write_that_fails_partway_leaves_the_old_test_file(tmp_path):
    specs = spec_folder(tmp_path)
    tests = tmp_path / "tests"
    assert generate(specs, tests).returncode == 0  # also prepares the reference's worker
    target = tests / "q1" / "06-maze-grid.json"
    before = target.read_bytes()
    assert len(before) > 8192

    def edit(spec):
        spec["tests"][5]["description"] = "the maze, described anew"
        return spec

    shutil.rmtree(specs)
    specs = spec_folder(tmp_path, edit)
    result = generate(specs, tests, "--force", file_limit=8192)
    assert_clear_error(result, "06-maze-grid.json", "cannot write")
    assert target.read_bytes() == before
    written = sorted(t["file"] for t in json.loads((specs / "q1.json").read_text())["tests"])
    # No temporary file is left behind.
    assert sorted(os.listdir(tests / "q1")) == sorted(["question.json", *written])
    assert generate(specs, tests, "--force").returncode == 0
    assert b"the maze, described anew" in target.read_bytes()
