"""``python -m autograder gradescope OUT.zip``: the Gradescope autograder package.

The zip holds ``setup.sh`` and ``run_autograder`` (from ``templates/`` beside this
module), ``requirements.txt`` (the lock for the image's Python, see :mod:`.pins`),
``python-version`` (which Python that lock is for; ``setup.sh`` refuses another) and the
project (framework, environments, reference, test cases; no specs). ``--question``
makes an assignment of some questions only. ``run_autograder`` grades within the
course's Gradescope timeout (``--timeout-s``) less a margin, so that ``results.json`` is
always written.
"""

from __future__ import annotations

import os
import zipfile

from autograder import course
from autograder.instructor import pins
from autograder.paths import ROOT, TEST_DIR

HELP = "write the Gradescope autograder package"
PACKAGE_FOLDERS = ("autograder", "environments", "reference", "test_cases")
PACKAGE_FILES = ("autograder.py", "pyproject.toml", "README.md")
TEMPLATES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "templates")


DEFAULT_TIMEOUT_S = 600  # Gradescope's autograder timeout unless the course sets another


def add_arguments(parser) -> None:
    parser.add_argument("zip", metavar="OUT.zip")
    pins.add_arguments(parser)
    add_question_argument(parser)
    parser.add_argument(
        "--timeout-s",
        type=int,
        default=DEFAULT_TIMEOUT_S,
        metavar="SECONDS",
        help="the course's Gradescope autograder timeout (600, Gradescope's default of 10 "
        "minutes): grading stops a margin before it, so results.json is always written",
    )


def budget_for(timeout_s: int) -> int:
    """The grading budget for a Gradescope timeout of ``timeout_s`` seconds: a twentieth
    less, at least 30 s, for starting Python, writing results and, should the grader
    not stop, for run_autograder to stop it (a fortieth of the budget and 2 s after it)
    and write results.json itself."""
    return timeout_s - max(30, timeout_s // 20)


def add_question_argument(parser) -> None:
    """``-q`` and ``--course``, as the packages for every platform take them."""
    parser.add_argument(
        "-q",
        "--question",
        action="append",
        metavar="QUESTION",
        help="only these questions (repeatable or comma-separated; default: all)",
    )
    course.add_argument(parser, "the package grades by it (its numbers for -q)")


def chosen_course(args):
    """The course file the package carries (``--course``, else course.json), or None."""
    chosen = course.chosen_file(getattr(args, "course", None))
    if chosen is None:
        return None
    found = course.load(chosen)
    found.check(TEST_DIR)
    return found


def selected_questions(args, found=None) -> list[str] | None:
    """The questions asked for with ``-q`` (the course's numbers, with a course file
    ``found``), checked against ``test_cases/``."""
    if not args.question:
        return None
    from autograder import discovery

    wanted = [part for value in args.question for part in value.split(",") if part]
    if found is not None:
        found.questions(TEST_DIR, wanted)  # a GraderError naming an unknown question
        return wanted
    discovery.discover(TEST_DIR, wanted)  # a GraderError naming an unknown question
    return wanted


def folders_of(questions: list[str] | None, found=None) -> list[str] | None:
    """The question folders a package needs: those asked for, or with a course file the
    ones its questions (those asked for) grade."""
    if found is None:
        return questions
    entries = [found.entry(name) for name in questions] if questions else found.entries
    return [entry.source for entry in entries]


def project_files(questions: list[str] | None = None, found=None):
    """``(path, name in the package)`` for every file of the project a grader needs:
    the framework, the environments, the reference, the test cases (the selected
    questions only, when some are) and the course file ``found`` as ``course.json``;
    never specs, caches or compiled files."""
    for name in PACKAGE_FILES:
        yield os.path.join(ROOT, name), name
    if found is not None:  # the grader in the package reads it as the project's own
        yield found.path, course.FILE
    questions = folders_of(questions, found)
    for folder in PACKAGE_FOLDERS:
        top = os.path.join(ROOT, folder)
        for base, dirs, files in os.walk(top):
            skip = {"__pycache__", "specs"}
            dirs[:] = sorted(
                d
                for d in dirs
                if d not in skip
                and not (
                    base == TEST_DIR
                    and questions is not None
                    and d not in questions
                    and d != "schema"
                )
            )
            for name in sorted(files):
                if not name.endswith(".pyc"):
                    path = os.path.join(base, name)
                    yield path, os.path.relpath(path, ROOT).replace(os.sep, "/")


def render(template: str, **values: str) -> str:
    """A template from ``templates/`` with each ``@NAME@`` replaced."""
    with open(os.path.join(TEMPLATES, template), encoding="utf-8") as handle:
        text = handle.read()
    for name, value in values.items():
        text = text.replace(f"@{name}@", value)
    return text


def question_flags(questions: list[str] | None) -> str:
    return f"-q {','.join(questions)}" if questions else ""


def run(args) -> int:
    from autograder.errors import GraderError

    if args.timeout_s < 60:
        raise GraderError(f"--timeout-s {args.timeout_s} leaves no time to grade: give 60 or more")
    budget = budget_for(args.timeout_s)
    python = pins.choose(args.image, args.python)
    found = chosen_course(args)
    questions = selected_questions(args, found)
    count = 0
    with zipfile.ZipFile(args.zip, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in ("setup.sh", "run_autograder"):
            info = zipfile.ZipInfo(name)
            info.external_attr = 0o755 << 16
            text = render(name, QUESTIONS=question_flags(questions), BUDGET_S=str(budget))
            archive.writestr(info, text)
        archive.writestr("requirements.txt", pins.requirements(python))
        archive.writestr("python-version", python + "\n")
        for path, name in project_files(questions, found):
            archive.write(path, name)
            count += 1
    images = [name for name, version in pins.IMAGES.items() if version == python]
    print(
        f"wrote {args.zip}: setup.sh, run_autograder, requirements.txt for Python {python}"
        f" ({', '.join(images) or 'no Gradescope image we claim'}) and {count} files; "
        f"grading stops after {budget} s of the course's {args.timeout_s} s"
    )
    return 0
