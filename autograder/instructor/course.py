"""``python -m autograder course check|init|profiles``: the course file (:mod:`autograder.course`).

``check [FILE]`` validates a course file (``course.json`` at the project root unless
named; a profile's name works too) against its schema and the tests present: every
problem named with the file and the field, then what the course grades. ``init PROFILE``
writes ``course.json`` from a ready profile; ``profiles`` lists them.
"""

from __future__ import annotations

import os
import shutil

from autograder import course
from autograder.errors import GraderError
from autograder.paths import ROOT, TEST_DIR, shown
from autograder.report import plural, points

HELP = "check the course file, or start one from a profile (classic-2025, classic-2018)"


def add_arguments(parser) -> None:
    parser.add_argument("action", choices=("check", "init", "profiles"))
    parser.add_argument(
        "name",
        nargs="?",
        metavar="FILE_OR_PROFILE",
        help="check: the course file (default: course.json at the project root); "
        "init: the profile to start from",
    )
    parser.add_argument("--test-dir", default=TEST_DIR, metavar="DIR", help="(test_cases/)")
    parser.add_argument("--force", action="store_true", help="init: replace course.json")


def run(args) -> int:
    if args.action == "profiles":
        for name in course.profiles():
            found = course.load(course.locate(name))
            print(f"{name:<14} {found.title}")
        return 0
    if args.action == "init":
        return init(args.name, args.force)
    return check(args.name, args.test_dir)


def init(profile: str | None, force: bool = False, root: str = ROOT) -> int:
    if not profile:
        raise GraderError(f"name the profile to start from: {', '.join(course.profiles())}")
    source = course.locate(profile)
    target = os.path.join(root, course.FILE)
    if os.path.exists(target) and not force:
        raise GraderError("a course file is already there (--force replaces it)", shown(target))
    shutil.copyfile(source, target)
    print(f"wrote {shown(target)} from {os.path.basename(source)}; edit it, then run")
    print("  python -m autograder course check")
    return 0


def check(name: str | None, test_dir: str = TEST_DIR, root: str = ROOT) -> int:
    path = course.locate(name) if name else os.path.join(root, course.FILE)
    if not name and not os.path.isfile(path):
        raise GraderError(
            "there is no course file (without one, every question of test_cases/ is graded "
            "as it is); start one with: python -m autograder course init classic-2025",
            shown(path),
        )
    found = course.load(path)  # the schema: a GraderError naming the field
    problems = found.problems(test_dir, deep=True)
    if problems:
        for where, reason in problems:
            print(f"{shown(path)}: field {where}: {reason}")
        print(f"{plural(len(problems), 'problem')} in {shown(path)}")
        return 2
    rows = found.titles(test_dir)
    counted = sum(value for _id, _title, value, extra in rows if not extra)
    extra = sum(value for _id, _title, value, extra in rows if extra)
    print(f"{shown(path)}: {found.title or '(no title)'}")
    for qid, title, value, is_extra in rows:
        entry = found.known_entry(qid)
        seen = entry.visibility
        flags = " (extra credit)" if is_extra else ""
        print(
            f"  {qid:<6} {points(value):>4}  {title}{flags}  [{entry.source}; tests "
            f"{seen.tests}, hidden tests {seen.hidden_tests}]"
        )
    total = f"{points(counted)} points"
    if extra:
        total += f", and {points(extra)} of extra credit"
    print(f"  {total}")
    for board in found.leaderboard:
        print(f"  leaderboard: {board.name} ({board.measure}, {board.order})")
    left = found.left_out(test_dir)
    if left:
        print(f"  not graded in this course: {' '.join(left)}")
    print("no problem found")
    return 0
