"""``python -m autograder handout DIR``: the student distribution, checked.

It writes the project without reference/, specs, framework tests or other instructor
material, the assignment page (``assignment.html`` and ``assignment.md``, pictures drawn
with the reference; :mod:`.assignment`), then grades, in fresh processes run from the
handout itself, its stubs (must score 0) and a copy solved with the reference (must get
full marks).
"""

from __future__ import annotations

import os
import shutil
import tempfile

from autograder import course, discovery
from autograder.errors import GraderError
from autograder.instructor import assignment
from autograder.instructor.batch import grade_folder
from autograder.paths import AGENT_FILE_NAMES, REFERENCE_DIR, ROOT, shown

HELP = "write and check the student distribution"


def add_arguments(parser) -> None:
    parser.add_argument("dir", metavar="DIR")
    course.add_argument(parser, "the handout gets it as its course.json")


HANDOUT_SKIP = {
    "reference",
    "tests",
    "bench",
    ".ci",
    ".git",
    ".venv",
    "docs",
    "feedback",
    "__pycache__",
    ".pytest_cache",
    ".ruff_cache",
    ".hypothesis",
    "build",
    "dist",
}
AGENT_FILES = AGENT_FILE_NAMES  # the files students edit

# Which of our questions each file serves (a course file renumbers them).
FILE_QUESTIONS = {
    "valueIterationAgents.py": ("q1", "q4", "q5"),
    "analysis.py": ("q2", "q3", "q8"),
    "qlearningAgents.py": ("q6", "q7", "q9", "q10"),
    "passiveAgents.py": ("q11", "q12", "q13", "q14"),
}

STUDENT_README = """# Reinforcement learning project

Write your agents in `student/`:

- `valueIterationAgents.py`: value iteration, asynchronous value iteration, prioritized
  sweeping (questions q1, q4, q5)
- `analysis.py`: parameters that make a policy behave as asked (q2, q3, q8)
- `qlearningAgents.py`: Q-learning, exploration, the crawler, approximate Q-learning
  (q6, q7, q9, q10)
- `passiveAgents.py`: model-based learning, direct evaluation, TD learning, an
  exploration function (q11 to q14)

Then grade your work (the first run sets itself up in `.venv/`; it needs the network
once):

```
python autograder.py            # every question
python autograder.py -q q1      # one question
python autograder.py --list     # the questions
```

What each question asks, its commands and how it is graded: `assignment.html` (or
`assignment.md`), and `python autograder.py --about q1` in the terminal.

Watch your agents: `python -m environments.gridworld -a value -i 100 --save values.png`,
`python -m environments.gridworld -a q -k 50 -q`,
`python -m environments.crawler --steps 5000 --gif crawl.gif --plot curve.png`.
Add `--help` to any of them for the options.

The API, the gridworld layouts and the question numbering come from the reinforcement
learning project of CS188 at UC Berkeley (http://ai.berkeley.edu); the code and the texts
here are written anew (the headers of the files in `student/` say more).
"""


def run(args) -> int:
    target = os.path.abspath(args.dir)
    existed = os.path.exists(target)
    if existed and os.listdir(target):
        raise GraderError("the handout folder exists and is not empty", shown(target))
    try:
        _write_and_check(target, getattr(args, "course", None))
    except BaseException:
        _remove(target, keep_folder=existed)  # nothing half-made, no solution left behind
        raise
    return 0


def _write_and_check(target: str, course_flag: str | None = None) -> None:
    chosen = course.chosen_file(course_flag)
    _copy_tree(ROOT, target)
    placed = os.path.join(target, course.FILE)
    if os.path.exists(placed):
        os.unlink(placed)
    if chosen is not None:
        course.load(chosen).check(os.path.join(ROOT, "test_cases"))
        shutil.copyfile(chosen, placed)
    found = course.active(root=target)  # the handout grades by its own course.json
    with open(os.path.join(target, "README.md"), "w", encoding="utf-8") as handle:
        handle.write(STUDENT_README if found is None else course_readme(found))
    print(f"wrote the handout to {shown(target)}")
    stubs = grade_folder(target, os.path.join(target, "student"))
    if stubs["score"] != 0:
        raise GraderError(
            f"the handout's stubs score {stubs['score']:g}, not 0 (are solutions still in "
            "student/?); the handout was removed",
            shown(target),
        )
    print(f"  its stubs score 0 of {stubs['max_score']:g}")
    test_dir = os.path.join(target, "test_cases")
    if found is None:
        questions = discovery.discover(test_dir)
    else:
        questions = found.questions(test_dir)
        print(f"  following {found.title or course.FILE} ({len(questions)} questions)")
    written = assignment.write(test_dir, questions, target, REFERENCE_DIR, course=found)
    print(f"  wrote assignment.html and assignment.md ({len(written) - 2} pictures)")
    with tempfile.TemporaryDirectory() as scratch:
        solved = os.path.join(scratch, "solved")
        shutil.copytree(os.path.join(target, "student"), solved)
        for name in AGENT_FILES:
            if os.path.exists(os.path.join(REFERENCE_DIR, name)):
                shutil.copy(os.path.join(REFERENCE_DIR, name), solved)
        full = grade_folder(target, solved)
    short = [q["id"] for q in full["questions"] if q["score"] < q["max_score"]]
    if short:  # every question full marks (extra credit included, so not score == max)
        raise GraderError(
            f"a copy solved with the reference scores {full['score']:g} of "
            f"{full['max_score']:g} (short of full marks: {', '.join(short)}); the handout "
            "was removed",
            shown(target),
        )
    print(f"  a copy solved with the reference gets full marks ({full['score']:g})")
    for folder, dirs, _files in os.walk(target):
        os.chmod(folder, 0o755)  # grading as root narrowed some modes
        for name in [d for d in dirs if d == "__pycache__"]:
            shutil.rmtree(os.path.join(folder, name))  # the check's bytecode is not handed out
            dirs.remove(name)


def course_readme(found) -> str:
    """The student README for a course file: its questions by the course's numbers."""
    renumber = {entry.source: entry.id for entry in found.entries}
    lines = STUDENT_README.splitlines()
    start = lines.index("Write your agents in `student/`:")
    end = lines.index("", start + 2)
    items = []
    for name, ours in FILE_QUESTIONS.items():
        theirs = [renumber[q] for q in ours if q in renumber]
        if theirs:
            items.append(f"- `{name}`: questions {', '.join(theirs)}")
    heading = f"# {found.title}" if found.title else lines[0]
    body = lines[1 : start + 2] + items + lines[end:]
    return "\n".join([heading, *body]) + "\n"


def _remove(target: str, keep_folder: bool) -> None:
    if not os.path.isdir(target):
        return
    for folder, _dirs, _files in os.walk(target):
        os.chmod(folder, 0o755)  # a root grader may have narrowed some (rmtree needs them)
    if not keep_folder:
        shutil.rmtree(target)
        return
    for name in os.listdir(target):
        path = os.path.join(target, name)
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.unlink(path)


def _copy_tree(source: str, target: str) -> None:
    def ignore(folder, names):
        skipped = {n for n in names if n in HANDOUT_SKIP or n.endswith((".pyc", ".egg-info"))}
        if os.path.abspath(folder) == os.path.join(ROOT, "test_cases"):
            skipped.add("specs")  # specs name the answers to some questions
        if os.path.abspath(folder) == ROOT:
            skipped |= {n for n in names if n.endswith((".png", ".gif", ".zip", ".csv"))}
        return skipped

    shutil.copytree(source, target, ignore=ignore, dirs_exist_ok=True)
