"""``python -m autograder generate QUESTION ...``: test files from specs and the reference.

It reads ``test_cases/specs/QUESTION.json`` (a question's title, points and the inputs of
each test), computes every expectation with the agents in ``reference/`` (run in a worker,
exactly as students' code is) and writes ``test_cases/QUESTION/``. The same spec gives the
same bytes. Files that would change are not overwritten without ``--force``. The files
it wrote (or found as it would write them) are recorded in the test folder's manifest
as validated (:mod:`autograder.manifest`).
"""

from __future__ import annotations

import copy
import json
import os
import sys

from autograder import discovery, jsonfmt, kinds, manifest, schema
from autograder.errors import GraderError
from autograder.instructor.reference import ReferenceRunner
from autograder.paths import REFERENCE_DIR, SPEC_DIR, TEST_DIR, shown

HELP = "write test cases from specs and the reference"


def add_arguments(parser) -> None:
    parser.add_argument("questions", nargs="*", metavar="QUESTION")
    parser.add_argument("--all", action="store_true", help="every spec in the spec folder")
    parser.add_argument("--force", action="store_true", help="overwrite files that change")
    parser.add_argument("--spec-dir", default=SPEC_DIR)
    parser.add_argument("--test-dir", default=TEST_DIR)
    parser.add_argument("--reference-dir", default=REFERENCE_DIR)


def build_test(spec: dict, runner: ReferenceRunner, where: str) -> dict:
    """A complete test file from one test spec (its inputs)."""
    data = {"schema": "rlgrade.test/1"}
    data.update({key: value for key, value in spec.items() if key != "file"})
    try:
        kind = kinds.get(data.get("kind"))
    except KeyError:
        raise GraderError(f"unknown kind {data.get('kind')!r}", where, "kind") from None
    data = kind.skeleton(kind.from_spec(data))
    runner.where = where
    try:
        data = kind.generate(data, runner(data["kind"]))
    except ValueError as error:
        raise GraderError(str(error), where) from None
    schema.validate(data, "test", where)
    schema.validate(data, data["kind"], where)
    return data


def render_question(spec: dict, where: str) -> dict:
    question = {"schema": "rlgrade.question/1"}
    question.update(spec.get("question", {}))
    schema.validate(question, "question", where + " (question)")
    return question


def run(args) -> int:
    names = list(args.questions)
    if args.all:
        names = sorted(
            (name[:-5] for name in os.listdir(args.spec_dir) if name.endswith(".json")),
            key=discovery.natural_key,
        )
    if not names:
        raise GraderError("name the questions to generate, or give --all")
    runner = ReferenceRunner(args.reference_dir)
    changed_without_force, validated = [], []
    try:
        for name in names:
            spec_path = os.path.join(args.spec_dir, f"{name}.json")
            spec = discovery.read_json(spec_path)
            where = shown(spec_path)
            files = {"question.json": render_question(spec, where)}
            for index, test_spec in enumerate(spec.get("tests", [])):
                if "file" not in test_spec:
                    raise GraderError("each test needs a file name", where, f"tests[{index}].file")
                files[test_spec["file"]] = build_test(
                    copy.deepcopy(test_spec), runner, f"{where} tests[{index}]"
                )
            folder = os.path.join(args.test_dir, name)
            os.makedirs(folder, exist_ok=True)
            for file_name, content in files.items():
                path = os.path.join(folder, file_name)
                before = _recorded_with(path) if os.path.exists(path) else None
                status = _write(path, jsonfmt.dumps(content), args.force)
                if status == "kept":
                    changed_without_force.append(path)
                else:
                    validated.append(path)
                print(f"{status:>9}  {shown(path)}")
                now = content.get("recorded_with") if isinstance(content, dict) else None
                if status != "unchanged" and before and now and before != now:
                    print(
                        f"           recorded with {before}, recorded now with {now}: another "
                        "physics engine gives other rewards from the same seed (the stored "
                        "file grades the same everywhere: grading never runs the physics)"
                    )
    finally:
        runner.close()
        if validated:
            manifest.record(args.test_dir, validated)
    if changed_without_force:
        print(
            f"{len(changed_without_force)} file(s) would change and were left as they are; "
            "run again with --force to overwrite them.",
            file=sys.stderr,
        )
        return 1
    return 0


def _recorded_with(path: str):
    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
    except (OSError, ValueError):
        return None
    return data.get("recorded_with") if isinstance(data, dict) else None


def _write(path: str, text: str, force: bool) -> str:
    if os.path.exists(path):
        with open(path, encoding="utf-8") as handle:
            if handle.read() == text:
                return "unchanged"
        if not force:
            return "kept"
        status = "updated"
    else:
        status = "written"
    with open(path, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(text)
    return status
