"""Instructor tools: ``python -m autograder generate`` and ``verify``.

``generate QUESTION ...`` reads ``test_cases/specs/QUESTION.json`` (a question's title,
points and the inputs of each test), computes every expectation with the agents in
``reference/`` (run in a worker, exactly as students' code is) and writes
``test_cases/QUESTION/``. The same spec gives the same bytes. Files that would change are
not overwritten without ``--force``.

``verify`` checks every test file against its schema and re-derives its expectations from
the reference; any difference is reported with the file and the field (exit 2).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys

from autograder import compare, discovery, jsonfmt, kinds, schema
from autograder.errors import GraderError
from autograder.paths import REFERENCE_DIR, SPEC_DIR, TEST_DIR, shown
from autograder.protocol import show_state, state_key


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m autograder")
    commands = parser.add_subparsers(dest="command", required=True)
    gen = commands.add_parser("generate", help="write test cases from specs and the reference")
    gen.add_argument("questions", nargs="*", metavar="QUESTION")
    gen.add_argument("--all", action="store_true", help="every spec in the spec folder")
    gen.add_argument("--force", action="store_true", help="overwrite files that change")
    gen.add_argument("--spec-dir", default=SPEC_DIR)
    gen.add_argument("--test-dir", default=TEST_DIR)
    gen.add_argument("--reference-dir", default=REFERENCE_DIR)
    pack = commands.add_parser("gradescope", help="write the Gradescope autograder package")
    pack.add_argument("zip", metavar="OUT.zip")
    out = commands.add_parser("handout", help="write and check the student distribution")
    out.add_argument("dir", metavar="DIR")
    many = commands.add_parser("batch", help="grade a folder of submissions into a CSV")
    many.add_argument("submissions", metavar="SUBMISSIONS_DIR")
    many.add_argument("--csv", required=True, metavar="PATH", help="the gradebook to write")
    many.add_argument("-j", "--jobs", type=int, default=1, help="submissions at once (1)")
    many.add_argument("-q", "--question", action="append", help="grade only these questions")
    many.add_argument("--timeout", type=float, default=900, help="seconds per submission")
    ver = commands.add_parser("verify", help="check every test case against schema and reference")
    ver.add_argument("questions", nargs="*", metavar="QUESTION")
    ver.add_argument("--test-dir", default=TEST_DIR)
    ver.add_argument("--reference-dir", default=REFERENCE_DIR)
    args = parser.parse_args(argv)
    try:
        if args.command == "generate":
            return generate_command(args)
        if args.command == "gradescope":
            return gradescope_command(args)
        if args.command == "handout":
            from autograder import tools

            return tools.handout(args.dir)
        if args.command == "batch":
            from autograder import tools

            questions = [q for v in args.question or [] for q in v.split(",") if q] or None
            return tools.batch(args.submissions, args.csv, args.jobs, questions, args.timeout)
        return verify_command(args)
    except GraderError as error:
        print(f"rlgrade: {error.describe()}", file=sys.stderr)
        return 2


# -- generate ----------------------------------------------------------------------
class ReferenceRunner:
    """Runs kinds' payloads with the reference agents, in a worker like any agent code."""

    def __init__(self, reference_dir: str):
        from autograder.worker import Worker

        self.worker = Worker(reference_dir)
        self.where = ""

    def __call__(self, kind: str):
        def run(payload):
            response = self.worker.call({"kind": kind, "payload": payload}, timeout=600)
            if not response["ok"]:
                raise GraderError(
                    f"the reference failed: {response['error'].get('message')}", self.where
                )
            return response["result"]

        return run

    def close(self):
        self.worker.close()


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


def _with_checkpoints(data: dict) -> dict:
    # A spec may list checkpoints as plain iteration counts: [0, 1, 2, 100].
    checkpoints = data.get("checkpoints", [])
    data["checkpoints"] = [{"iterations": cp} if isinstance(cp, int) else cp for cp in checkpoints]
    return data


def render_question(spec: dict, where: str) -> dict:
    question = {"schema": "rlgrade.question/1"}
    question.update(spec.get("question", {}))
    schema.validate(question, "question", where + " (question)")
    return question


def generate_command(args) -> int:
    names = list(args.questions)
    if args.all:
        names = sorted(
            (name[:-5] for name in os.listdir(args.spec_dir) if name.endswith(".json")),
            key=discovery.natural_key,
        )
    if not names:
        raise GraderError("name the questions to generate, or give --all")
    runner = ReferenceRunner(args.reference_dir)
    changed_without_force = []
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


# -- the Gradescope package -------------------------------------------------------------
PACKAGE_FOLDERS = ("autograder", "environments", "reference", "test_cases")
PACKAGE_FILES = ("autograder.py", "pyproject.toml", "README.md")


def pinned_requirements() -> str:
    """The runtime dependencies at the versions installed here."""
    from importlib import metadata

    lines = []
    for name in ("numpy", "pymunk", "matplotlib"):
        try:
            lines.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            lines.append(name)
    return "\n".join(lines) + "\n"


def gradescope_command(args) -> int:
    import zipfile

    from autograder.paths import ROOT

    templates = os.path.join(os.path.dirname(os.path.abspath(__file__)), "templates")
    count = 0
    with zipfile.ZipFile(args.zip, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in ("setup.sh", "run_autograder"):
            info = zipfile.ZipInfo(name)
            info.external_attr = 0o755 << 16
            with open(os.path.join(templates, name), encoding="utf-8") as handle:
                archive.writestr(info, handle.read())
        archive.writestr("requirements.txt", pinned_requirements())
        for name in PACKAGE_FILES:
            archive.write(os.path.join(ROOT, name), name)
        for folder in PACKAGE_FOLDERS:
            for base, dirs, files in os.walk(os.path.join(ROOT, folder)):
                dirs[:] = sorted(d for d in dirs if d not in ("__pycache__", "specs"))
                for name in sorted(files):
                    if name.endswith(".pyc"):
                        continue
                    path = os.path.join(base, name)
                    archive.write(path, os.path.relpath(path, ROOT))
                    count += 1
    print(f"wrote {args.zip}: setup.sh, run_autograder, requirements.txt and {count} files")
    return 0


# -- verify ------------------------------------------------------------------------
def verify_command(args) -> int:
    questions = discovery.discover(args.test_dir, args.questions or None)
    runner = ReferenceRunner(args.reference_dir)
    count = 0
    try:
        for question in questions:
            for test in question.tests:
                verify_test(test, runner)
                count += 1
    finally:
        runner.close()
    print(f"verified {count} test files in {len(questions)} questions against the reference")
    return 0


def verify_test(test, runner: ReferenceRunner) -> None:
    """Raise GraderError when the reference disagrees with what the file expects.

    The file's inputs are given to the kind's generator again; every stored field must
    match the fresh one (numbers within the test's tolerance). Lists of entries keyed by
    a state (and action) are matched by key, so a file may list only some of them.
    """
    kind = kinds.get(test.kind)
    where = shown(test.path)
    runner.where = where
    try:
        derived = kind.generate(kind.skeleton(copy.deepcopy(test.data)), runner(test.kind))
    except ValueError as error:
        raise GraderError(str(error), where) from None
    difference = _difference(test.data, derived, compare.tolerance_of(test.data), "")
    if difference:
        field, message = difference
        raise GraderError(message, where, field or "(top level)")


def _difference(stored, fresh, tolerance, field):
    """The first ``(field, message)`` where ``stored`` and ``fresh`` disagree, or None."""
    if isinstance(stored, dict) and isinstance(fresh, dict):
        for key, value in stored.items():
            inner = f"{field}.{key}" if field else key
            if key not in fresh:
                return inner, "the reference's generator does not produce this field"
            found = _difference(value, fresh[key], tolerance, inner)
            if found:
                return found
        return None
    if isinstance(stored, list) and isinstance(fresh, list):
        keyed = all(
            isinstance(e, dict) and ("state" in e or "feature" in e) for e in stored + fresh
        )
        if stored and keyed:
            table = {_entry_key(e): e for e in fresh}
            for position, entry in enumerate(stored):
                inner = f"{field}[{position}]"
                other = table.get(_entry_key(entry))
                if other is None:
                    what = show_state(entry.get("state", entry.get("feature")))
                    return inner, f"the reference has no entry for {what}"
                found = _difference(entry, other, tolerance, inner)
                if found:
                    return found
            return None
        if len(stored) != len(fresh):
            return field, f"has {len(stored)} items, the reference's has {len(fresh)}"
        if field.endswith("actions") and sorted(map(str, stored)) == sorted(map(str, fresh)):
            return None
        for position, (a, b) in enumerate(zip(stored, fresh)):
            found = _difference(a, b, tolerance, f"{field}[{position}]")
            if found:
                return found
        return None
    numbers = (int, float)
    if isinstance(stored, numbers) and isinstance(fresh, numbers) and not isinstance(stored, bool):
        if compare.close(float(fresh), float(stored), tolerance):
            return None
        return field, f"expects {stored!r}, the reference computes {fresh!r}"
    if stored != fresh:
        return field, f"is {stored!r}, the reference gives {fresh!r}"
    return None


def _entry_key(entry: dict):
    """What identifies an entry of a list of expectations."""
    if "feature" in entry:
        return ("feature", state_key(entry["feature"]))
    return (state_key(entry["state"]), entry.get("action"), state_key(entry.get("next")))
