"""``python -m autograder github DIR``: grading on every push of a student repository.

DIR is the student repository (a handout, ``python -m autograder handout DIR``). It gets:

- ``.github/workflows/rlgrade.yml``: sets up Python, installs ``requirements-grading.txt``
  (the lock of that Python, :mod:`.pins`), grades with ``--junit`` and ``--json``,
  appends a Markdown table of the questions to the job summary, sets the step outputs
  ``score`` and ``max_score``, keeps the reports as an artifact, and fails when a test
  fails;
- ``.github/workflows/classroom.yml``: GitHub Classroom's autograding, one command per
  question (``python autograder.py -q qN``) with that question's points, and the
  reporter that sends the total to Classroom. A command earns its points when it exits
  0, so Classroom counts a question all or nothing; the job summary of ``rlgrade.yml``
  keeps partial credit.

A student repository has no reference, so neither runs hidden tests.
"""

from __future__ import annotations

import json
import os

from autograder.errors import GraderError
from autograder.instructor import pins
from autograder.instructor.gradescope import render
from autograder.paths import shown

HELP = "write the GitHub Actions and GitHub Classroom workflows of a student repository"
LOCK = "requirements-grading.txt"
QUESTION_TIMEOUT_MIN = 10  # Classroom's limit per command, in minutes


def add_arguments(parser) -> None:
    parser.add_argument("dir", metavar="DIR", help="the student repository (a handout)")
    pins.add_arguments(parser)


def student_repository(path: str) -> tuple[str, list]:
    """The repository's folder and its questions (by its course.json where it has one,
    as its grader will), or a sentence saying what it lacks."""
    from autograder import course, discovery

    folder = os.path.abspath(path)
    if not os.path.isfile(os.path.join(folder, "autograder.py")):
        raise GraderError(
            "is not a student repository (it has no autograder.py); write the handout "
            "there first: python -m autograder handout DIR",
            shown(folder),
        )
    found = course.active(root=folder)
    test_dir = os.path.join(folder, "test_cases")
    questions = discovery.discover(test_dir) if found is None else found.questions(test_dir)
    if not questions:
        raise GraderError("has no questions in test_cases/", shown(folder))
    return folder, questions


def write_file(folder: str, name: str, text: str) -> None:
    path = os.path.join(folder, *name.split("/"))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(text)


def quoted(text: str) -> str:
    """A YAML scalar in double quotes (JSON's string syntax is YAML's)."""
    return json.dumps(text)


def whole(value: float):
    return int(value) if float(value).is_integer() else value


def classroom_steps(questions) -> tuple[str, str, str]:
    steps, runners, env = [], [], []
    # Classroom adds a command's points to its maximum: extra credit cannot be said there.
    for question in [q for q in questions if not q.extra_credit]:
        ident = question.id.lower()
        name = f"{question.id} {question.title}"
        command = f"python autograder.py -q {question.id} --no-color --no-pictures"
        steps.append(
            f"      - name: {quoted(name)}\n"
            f"        id: {ident}\n"
            f"        uses: classroom-resources/autograding-command-grader@v1\n"
            f"        with:\n"
            f"          test-name: {quoted(name)}\n"
            f'          setup-command: ""\n'
            f"          command: {quoted(command)}\n"
            f"          timeout: {QUESTION_TIMEOUT_MIN}\n"
            f"          max-score: {whole(question.points)}\n"
        )
        runners.append(ident)
        env.append(f'          {ident.upper()}_RESULTS: "${{{{steps.{ident}.outputs.result}}}}"\n')
    return "".join(steps), "".join(env), ",".join(runners)


def run(args) -> int:
    python = pins.choose(args.image, args.python)
    folder, questions = student_repository(args.dir)
    write_file(folder, LOCK, pins.requirements(python))
    write_file(
        folder,
        ".github/workflows/rlgrade.yml",
        render("github-rlgrade.yml", PYTHON=python, LOCK=LOCK),
    )
    steps, env, runners = classroom_steps(questions)
    classroom = render(
        "github-classroom.yml", PYTHON=python, LOCK=LOCK, STEPS=steps, ENV=env, RUNNERS=runners
    )
    write_file(folder, ".github/workflows/classroom.yml", classroom)
    total = sum(q.points for q in questions if not q.extra_credit)
    print(
        f"wrote {shown(folder)}: {LOCK} (Python {python}), .github/workflows/rlgrade.yml and "
        f".github/workflows/classroom.yml ({len(questions)} questions, {whole(total)} points)"
    )
    return 0
