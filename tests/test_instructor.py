"""``python -m autograder generate`` and ``verify``."""

from __future__ import annotations

import filecmp
import json
import os
import shutil

from .conftest import ROOT

TEST_CASES = os.path.join(ROOT, "test_cases")


def test_generate_reproduces_the_stored_test_cases_byte_for_byte(cli, tmp_path):
    result = cli("generate", "--all", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 0, result.stderr
    for question in ("q1",):
        stored = os.path.join(TEST_CASES, question)
        fresh = tmp_path / question
        names = sorted(os.listdir(stored))
        assert names == sorted(os.listdir(fresh))
        match, mismatch, errors = filecmp.cmpfiles(stored, fresh, names, shallow=False)
        assert mismatch == [] and errors == [], mismatch


def test_generate_does_not_overwrite_without_force(cli, tmp_path):
    assert cli("generate", "q1", "--test-dir", tmp_path, module="autograder").returncode == 0
    target = tmp_path / "q1" / "05-book-grid.json"
    target.write_text("{}")
    result = cli("generate", "q1", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 1
    assert "--force" in result.stderr and target.read_text() == "{}"
    result = cli("generate", "q1", "--test-dir", tmp_path, "--force", module="autograder")
    assert result.returncode == 0 and target.read_text() != "{}"


def test_verify_passes_on_the_stored_test_cases(cli):
    result = cli("verify", module="autograder")
    assert result.returncode == 0, result.stderr
    assert "verified" in result.stdout


def test_verify_names_the_file_and_field_of_a_wrong_expectation(cli, tmp_path):
    shutil.copytree(os.path.join(TEST_CASES, "q1"), tmp_path / "q1")
    path = tmp_path / "q1" / "04-discount-grid.json"
    data = json.loads(path.read_text())
    data["checkpoints"][2]["qvalues"][5]["value"] += 0.01
    path.write_text(json.dumps(data))
    result = cli("verify", "--test-dir", tmp_path, module="autograder")
    assert result.returncode == 2
    assert "04-discount-grid.json: field checkpoints[2].qvalues[5]" in result.stderr
    assert "the reference computes" in result.stderr
