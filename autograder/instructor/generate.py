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
import tempfile

from autograder import budgets, discovery, jsonfmt, kinds, manifest, schema
from autograder.discovery import TestCase
from autograder.errors import GraderError
from autograder.instructor.reference import ReferenceRunner
from autograder.paths import REFERENCE_DIR, SPEC_DIR, TEST_DIR, shown

HELP = "write test cases from specs and the reference"


def add_arguments(parser) -> None:
    parser.add_argument("questions", nargs="*", metavar="QUESTION")
    parser.add_argument("--all", action="store_true", help="every spec in the spec folder")
    parser.add_argument("--force", action="store_true", help="overwrite files that change")
    parser.add_argument(
        "--time-limits",
        action="store_true",
        help="only size the time limits of the stored test files anew (from the "
        "reference's cost), leaving everything else in them as it is",
    )
    parser.add_argument("--spec-dir", default=SPEC_DIR)
    parser.add_argument("--test-dir", default=TEST_DIR)
    parser.add_argument("--reference-dir", default=REFERENCE_DIR)


def build_test(
    spec: dict, runner: ReferenceRunner, where: str, stored_limit: float | None = None
) -> dict:
    """A complete test file from one test spec (its inputs), with its time limit (see
    :func:`with_time_limit`; ``stored_limit`` is the one the file has now)."""
    data = {"schema": "rlgrade.test/1"}
    data.update({key: value for key, value in spec.items() if key != "file"})
    try:
        kind = kinds.get(data["kind"])
    except KeyError:
        raise GraderError(f"unknown kind {data.get('kind')!r}", where, "kind") from None
    data = kind.skeleton(kind.from_spec(data))
    runner.where = where
    with runner.recording():  # the limit's first grade asks what generating asked
        try:
            data = kind.generate(data, runner(data["kind"]))
        except ValueError as error:
            raise GraderError(str(error), where) from None
        schema.validate(data, "test", where)
        schema.validate(data, data["kind"], where)
        if "timeout_s" not in spec:
            data = with_time_limit(data, runner, where, stored_limit)
    return data


def reference_cost(data: dict, runner: ReferenceRunner, where: str, repeats: int = 2) -> float:
    """CPU seconds the reference's worker spends when the test ``data`` grades it, the
    least of ``repeats`` runs (the first of a kind also pays for imports); a reference
    that does not pass its own test is an error."""
    test = TestCase(id=os.path.basename(where), path=where, kind=data["kind"], data=data)
    costs = []
    for _ in range(repeats):
        cost, outcome = runner.grading_cost(test)
        if not outcome.passed:
            raise GraderError(f"the reference does not pass this test: {outcome.message}", where)
        costs.append(cost)
    return min(costs)


def resized(path: str, test_spec: dict, runner: ReferenceRunner) -> dict:
    """The stored test file at ``path`` with its time limit sized anew (or the spec's)."""
    data = discovery.load_test(path).data  # checked as grading checks it
    if "timeout_s" not in test_spec:
        return with_time_limit(data, runner, shown(path), data.get("timeout_s"))
    placed = _placed(data, test_spec["timeout_s"])  # the spec's: checked as a test's
    schema.validate(placed, "test", shown(path))
    schema.bounded(placed["timeout_s"], shown(path), "timeout_s", schema.MAX_TIMEOUT_S, True)
    return placed


def with_time_limit(data: dict, runner, where: str, stored: float | None = None) -> dict:
    """``data`` with ``timeout_s`` (after its description): a wide margin over the
    reference's CPU time, at least a floor (:func:`autograder.budgets.limit_from_cost`).
    CPU time, not the wall clock, so that a busy machine does not change it."""
    limit = budgets.limit_from_cost(reference_cost(data, runner, where), stored)
    return _placed(data, int(limit) if limit == int(limit) else limit)


def _placed(data: dict, limit) -> dict:
    """``data`` with ``timeout_s`` set to ``limit``, right after its description."""
    ordered = {}
    for key, value in data.items():
        if key != "timeout_s":
            ordered[key] = value
        if key == "description":
            ordered["timeout_s"] = limit
    ordered.setdefault("timeout_s", limit)
    return ordered


def render_question(spec: dict, where: str) -> dict:
    question = {"schema": "rlgrade.question/1"}
    question.update(spec.get("question", {}))  # a dict: see check_spec
    schema.validate(question, "question", where + " (question)")
    return question


def check_spec(spec, where: str) -> None:
    """Raise a GraderError naming ``where`` and the field unless ``spec`` has the shape
    generating needs: an object, ``question`` an object, ``tests`` a list of objects,
    each with a ``kind`` and a ``file`` that grading reads (:func:`file_problem`), no
    two the same. Checked before anything is computed or written."""
    if not isinstance(spec, dict):
        raise GraderError(
            f"a spec must be a JSON object, not {_type_name(spec)}", where, "(top level)"
        )
    if not isinstance(spec.get("question", {}), dict):
        raise GraderError(
            f"must be an object (the question's title, points ...), not "
            f"{_type_name(spec['question'])}",
            where,
            "question",
        )
    tests = spec.get("tests", [])
    if not isinstance(tests, list):
        raise GraderError(f"must be a list of test specs, not {_type_name(tests)}", where, "tests")
    seen: dict[str, int] = {}
    for index, test_spec in enumerate(tests):
        field = f"tests[{index}]"
        if not isinstance(test_spec, dict):
            raise GraderError(
                f"a test spec must be an object, not {_type_name(test_spec)}", where, field
            )
        for key in ("kind", "file"):
            if key not in test_spec:
                raise GraderError("required, and missing", where, f"{field}.{key}")
            if not isinstance(test_spec[key], str):
                raise GraderError(
                    f"must be a string, not {_type_name(test_spec[key])}",
                    where,
                    f"{field}.{key}",
                )
        file_name = test_spec["file"]
        problem = file_problem(file_name)
        if problem:
            raise GraderError(f"{file_name!r}: {problem}", where, f"{field}.file")
        other = seen.setdefault(file_name.casefold(), index)
        if other != index:
            raise GraderError(
                f"{file_name!r}: tests[{other}] has this file name already (names that "
                "differ only in case are the same file on some systems)",
                where,
                f"{field}.file",
            )


def file_problem(name: str) -> str | None:
    """Why grading would not read a test file of this name in its question's folder
    (:func:`autograder.discovery.load_question` reads every ``*.json`` but
    ``question.json``), or None."""
    if not name or name in (".", "..") or any(c in name for c in ("/", "\\", "\0")):
        return "a test file's name must be a plain file name, without a folder"
    if name.startswith("."):
        return "a test file's name must not start with a dot (a hidden file)"
    if not name.endswith(".json"):
        return "a test file's name must end in .json (grading reads only those)"
    if name.casefold() == "question.json":
        return "question.json is the question's own file, not a test"
    return None


def _type_name(value) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "true or false"}.get(
        type(value), "null" if value is None else "a number"
    )


def run(args) -> int:
    names = list(args.questions)
    if args.all:
        names = sorted(
            (name[:-5] for name in os.listdir(args.spec_dir) if name.endswith(".json")),
            key=discovery.natural_key,
        )
    if not names:
        raise GraderError("name the questions to generate, or give --all")
    for name in names:
        if file_problem(f"{name}.json") or name in discovery.NOT_QUESTIONS:
            raise GraderError(
                f"{name!r} is not a question's name: a plain name (q1, q12), without a "
                "folder, of a spec in the spec folder"
            )
    runner = ReferenceRunner(args.reference_dir)
    changed_without_force, validated = [], []
    try:
        for name in names:
            spec_path = os.path.join(args.spec_dir, f"{name}.json")
            spec = discovery.read_json(spec_path)
            where = shown(spec_path)
            check_spec(spec, where)
            files = {"question.json": render_question(spec, where)}
            for index, test_spec in enumerate(spec.get("tests", [])):
                path = os.path.join(args.test_dir, name, test_spec["file"])
                stored = _stored(path)
                test_where = f"{where} tests[{index}]"
                if args.time_limits:
                    if not os.path.exists(path):
                        raise GraderError("no stored test file to size the limit of", shown(path))
                    files[test_spec["file"]] = resized(path, test_spec, runner)
                    continue
                files[test_spec["file"]] = build_test(
                    copy.deepcopy(test_spec), runner, test_where, stored.get("timeout_s")
                )
            if args.time_limits:
                del files["question.json"]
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


def _stored(path: str) -> dict:
    """The test file at ``path`` as it is now, or {} (none, or not readable)."""
    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _recorded_with(path: str):
    return _stored(path).get("recorded_with")


def _write(path: str, text: str, force: bool) -> str:
    try:
        if os.path.exists(path):
            with open(path, "rb") as handle:
                if handle.read() == text.encode("utf-8"):
                    return "unchanged"
            if not force:
                return "kept"
            status = "updated"
        else:
            status = "written"
    except OSError as error:
        raise GraderError(f"cannot read the file: {error}", shown(path)) from None
    _replace(path, text)
    return status


def _replace(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, renamed
    over it: the file is the old one or the new one, never a part. The temporary file
    starts with a dot and does not end in .json, so grading never reads one."""
    folder, name = os.path.split(path)
    try:
        mode = os.stat(path).st_mode & 0o777
    except OSError:
        mode = 0o666 & ~_umask()
    temporary = None
    try:
        fd, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder or ".")
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, path)
        temporary = None
    except OSError as error:
        raise GraderError(
            f"cannot write the file ({error.strerror or error}); it is left as it was",
            shown(path),
        ) from None
    finally:
        if temporary is not None:
            try:
                os.remove(temporary)
            except OSError:
                pass


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
