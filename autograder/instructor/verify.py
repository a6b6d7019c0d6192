"""``python -m autograder verify [QUESTION ...]``: the stored test files still agree.

Every test file is checked against its schema (by discovery, whatever the manifest says)
and its expectations are derived again from the reference; the first difference is
reported with the file and the field (exit 2). For the kinds whose hints name known
mistakes, it reports per question which of them its tests tell from the right answer (a
report, not a failure: a mistake no test tells apart scores full marks and is never
hinted at). Then every question's write-up (``README.md``) is checked: it exists, its
headline and stated points agree with ``question.json``, and every command it shows runs
(:func:`autograder.instructor.assignment.check`). When all agree, the files are recorded
in the test folder's manifest (``validated.json``), so that grading does not validate them
again (:mod:`autograder.manifest`).
"""

from __future__ import annotations

import copy
import json
import os

from autograder import compare, discovery, kinds, manifest
from autograder.display import show_state
from autograder.errors import GraderError
from autograder.instructor import assignment
from autograder.instructor.reference import ReferenceRunner
from autograder.paths import REFERENCE_DIR, TEST_DIR, shown
from autograder.protocol import decode_state

HELP = "check every test case against schema and reference"


def add_arguments(parser) -> None:
    parser.add_argument("questions", nargs="*", metavar="QUESTION")
    parser.add_argument("--test-dir", default=TEST_DIR)
    parser.add_argument("--reference-dir", default=REFERENCE_DIR)


def run(args) -> int:
    questions = discovery.discover(args.test_dir, args.questions or None, revalidate=True)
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
    for line in mistakes_report(questions):
        print(line)
    commands = assignment.check(args.test_dir, questions, args.reference_dir)
    print(f"checked the {len(questions)} write-ups; the {commands} commands they show run")
    files = [os.path.join(q.path, "question.json") for q in questions if q.path is not None]
    files += [test.path for question in questions for test in question.tests]
    manifest.record(args.test_dir, files)
    return 0


def mistakes_caught(question) -> dict:
    """``{mistake: caught}`` over the tests of ``question``: caught by one of them."""
    found: dict = {}
    for test in question.tests:
        for name, caught in kinds.get(test.kind).mistakes_caught(test.data).items():
            found[name] = found.get(name, False) or caught
    return found


def mistakes_report(questions) -> list[str]:
    """A line per question whose kinds name known mistakes, and one per mistake its
    tests cannot tell from the right answer."""
    lines = []
    for question in questions:
        found = mistakes_caught(question)
        if not found:
            continue
        missed = [name for name, caught in found.items() if not caught]
        lines.append(
            f"{question.id}: its tests tell {len(found) - len(missed)} of the {len(found)} "
            f"known mistakes its hints name from the right answer"
        )
        lines += [f"  not told apart: {name}" for name in missed]
    return lines


def verify_test(test, runner: ReferenceRunner) -> None:
    """Raise GraderError when the reference disagrees with what the file expects.

    The file's inputs are given to the kind's generator again; every stored field must
    match the fresh one (numbers within the test's tolerance). Lists of entries keyed by
    a state (and action) are matched by key, so a file may list only some of them.
    """
    kind = kinds.get(test.kind)
    where = shown(test.path)
    runner.where = where
    with runner.recording():  # the grade below asks what generate asked: answered once
        try:
            derived = kind.generate(kind.skeleton(_copied(test.data)), runner(test.kind))
        except ValueError as error:
            raise GraderError(str(error), where) from None
        difference = _first_difference(test.data, derived, compare.tolerance_of(test.data))
        if difference:
            field, message = difference
            raise GraderError(message, where, field or "(top level)")
        check_time_limit(test, runner, where)


def _copied(data: dict) -> dict:
    """A deep copy of a test file's data (JSON: the text's copy is a deep copy, and cheaper
    than :func:`copy.deepcopy`)."""
    try:
        return json.loads(json.dumps(data))
    except (TypeError, ValueError):
        return copy.deepcopy(data)


def _first_difference(stored, fresh, tolerance):
    """:func:`_difference` from the top, which walks only when the two differ as text: the
    same JSON text (NaN and infinities refused) is the same values of the same types,
    where the walk finds nothing."""
    try:
        if json.dumps(stored, allow_nan=False) == json.dumps(fresh, allow_nan=False):
            return None
    except (TypeError, ValueError):
        pass
    return _difference(stored, fresh, tolerance, "")


def check_time_limit(test, runner: ReferenceRunner, where: str) -> None:
    """The reference passes the test as a submission is graded, and the stored limit is
    not less than half of what ``generate`` would write now."""
    from autograder import budgets
    from autograder.instructor.generate import reference_cost

    cost = reference_cost(test.data, runner, where, repeats=1)
    stored = test.data.get("timeout_s")
    fresh = budgets.limit_from_cost(cost)
    if stored is not None and stored < fresh / 2:
        raise GraderError(
            f"the time limit of {stored:g} s no longer fits: the reference takes {cost:.2f} s "
            f"of CPU time, so generate --time-limits would write {fresh:g} s",
            where,
            "timeout_s",
        )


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
        return ("feature", decode_state(entry["feature"]))
    return (decode_state(entry["state"]), entry.get("action"), decode_state(entry.get("next")))
