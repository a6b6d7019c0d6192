"""The assignment students read, built from the questions' write-ups, and its checks.

``write(test_dir, target, reference_dir)`` writes ``assignment.md`` (pictures beside it in
``assignment-pictures/``) and ``assignment.html`` (one page, pictures inline as data
URIs, no network needed): the questions in their order, with their points. Each picture
is drawn by running the write-up's ``picture`` command with the reference agents.

``check(test_dir, questions, reference_dir)`` is what ``verify`` adds: every question has
a write-up whose headline, sections and stated points agree with ``question.json``, and
every command it shows runs (a smoke run, with ``QUICK`` caps on the long flags).
"""

from __future__ import annotations

import base64
import html
import os
import shlex
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

from autograder import writeup
from autograder.errors import GraderError
from autograder.instructor import warm
from autograder.paths import ROOT, shown

# Flags of the runners capped for a smoke run: values that keep each command to a few
# seconds. A runner added under environments/ (Pac-Man) adds its long flags here.
QUICK = {
    "-k": 2,
    "--episodes": 2,
    "--steps": 200,
    "--gif-actions": 2,
    "--eval-actions": 10,
    "--numTraining": 10,  # Pac-Man
    "--numGames": 12,
}
# The long flags a runner has defaults for: a smoke run caps them too where a command
# leaves them out (the crawler films 40 actions, 120 frames, unless a command says less).
QUICK_DEFAULTS = {"environments.crawler": ("--steps", "--eval-actions", "--gif-actions")}
OUTPUTS = (".png", ".gif", ".html", ".json")  # flag values that name a file to write
PICTURES = {".png": "image/png", ".gif": "image/gif"}
TIMEOUT_S = 300


def shares(question) -> list[float]:
    """The points each test of ``question`` is worth, as grading shares them."""
    total = sum(t.points for t in question.tests)
    if question.scoring == "all_or_nothing" or not total:
        return []
    return [question.points * t.points / total for t in question.tests]


def load(test_dir: str, question) -> writeup.Writeup:
    """The question's write-up, or a GraderError naming the file that should hold it."""
    found = writeup.load(test_dir, question.id)
    if found is None:
        raise GraderError(
            "this question has no write-up: write the text students read in this file "
            "(see 'Writing a question's write-up' in docs/instructors.md)",
            shown(writeup.path_of(test_dir, question.id)),
        )
    return found


def problems_of(test_dir: str, question) -> tuple[writeup.Writeup, list[str]]:
    found = load(test_dir, question)
    return found, writeup.check(
        found, question.id, question.title, question.points, shares(question)
    )


# -- running the commands a write-up shows -----------------------------------------------
def prepare(line: str, scratch: str, reference_dir: str, quick: bool) -> tuple[list, tuple]:
    """The argument list that runs ``line`` here (this Python, the reference agents,
    files written into ``scratch``) and the exit codes that mean it ran."""
    try:
        args = shlex.split(line)
    except ValueError as error:
        raise ValueError(f"cannot be read as a command line ({error})") from None
    if len(args) < 2 or args[0] != "python":
        raise ValueError("a write-up's commands start with 'python'")
    args[0] = sys.executable
    if args[1] == "autograder.py":
        args[1] = os.path.join(ROOT, "autograder.py")
        args.append("--no-pictures")
        accepted = (0,) if "--about" in args or "--list" in args else (0, 1)
    elif args[1] == "-m" and len(args) > 2 and args[2].startswith("environments."):
        if "--agent-dir" not in args:
            args += ["--agent-dir", reference_dir]
        accepted = (0,)
    else:
        raise ValueError("a write-up runs 'python autograder.py' or 'python -m environments.X'")
    for index in range(2, len(args)):
        previous, value = args[index - 1], args[index]
        if previous.startswith("-") and value.lower().endswith(OUTPUTS):
            args[index] = os.path.join(scratch, os.path.basename(value))
        if quick and previous in QUICK:
            try:
                args[index] = str(min(int(value), QUICK[previous]))
            except ValueError:
                pass  # not a number: the runner itself will say so
    if quick:
        args += [
            item
            for flag in QUICK_DEFAULTS.get(args[2], ())
            if flag not in args
            for item in (flag, str(QUICK[flag]))
        ]
    return args, accepted


def run(line: str, scratch: str, reference_dir: str, quick: bool, runner=None) -> list[str]:
    """Run one command line; the files it wrote. ValueError says why it did not run.
    ``runner(args, cwd, timeout)`` runs it (one of :func:`autograder.instructor.warm.pool`'s;
    by default a new process)."""
    args, accepted = prepare(line, scratch, reference_dir, quick)
    try:
        result = (runner or warm.cold)(args, scratch, TIMEOUT_S)
    except subprocess.TimeoutExpired:
        raise ValueError(f"did not finish in {TIMEOUT_S} s") from None
    if result.returncode not in accepted:
        last = (result.stderr.strip() or result.stdout.strip()).splitlines() or ["no output"]
        raise ValueError(f"exits with {result.returncode}: {last[-1][:200]}")
    return [a for a in args[2:] if a.startswith(scratch) and os.path.isfile(a)]


def check(test_dir: str, questions, reference_dir: str, jobs: int = 2) -> int:
    """Raise GraderError at the first question whose write-up is missing or wrong, or
    shows a command that does not run; the number of commands run."""
    by_line = {}  # a command shown twice (as text and as a picture) runs once
    for question in questions:
        found, problems = problems_of(test_dir, question)
        if problems:
            raise GraderError("; ".join(problems), shown(found.path))
        for command in found.commands:
            if command.line not in by_line or command.block == "picture":
                by_line[command.line] = (found, command)
    work = list(by_line.values())
    with tempfile.TemporaryDirectory() as scratch, warm.pool(jobs) as runner:

        def smoke(item):
            found, command = item
            folder = tempfile.mkdtemp(dir=scratch)
            try:
                written = run(command.line, folder, reference_dir, True, runner)
            except ValueError as error:
                return found, command, str(error)
            if command.block == "picture" and not any(
                w.lower().endswith(tuple(PICTURES)) for w in written
            ):
                return found, command, "draws no picture (give it --save, --plot or --gif)"
            return found, command, None

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            for found, command, error in pool.map(smoke, work):
                if error:
                    raise GraderError(
                        f"the command {command.line!r} {error}",
                        f"{shown(found.path)}:{command.number}",
                    )
    return len(work)


# -- the page ----------------------------------------------------------------------------
_STYLE = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:52em;color:#222;
line-height:1.45;padding:0 1em}
h1{border-bottom:2px solid #444}h2{margin-top:2.2em;border-bottom:1px solid #bbb}
pre{background:#f4f4f4;padding:.6em .8em;overflow-x:auto;font-size:.88em}
code{font-size:.92em}table{border-collapse:collapse}
td,th{padding:.2em .9em;text-align:left;border-bottom:1px solid #e4e4e4}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#444}
"""


def write(
    test_dir: str, questions, target: str, reference_dir: str, jobs: int = 2, course=None
) -> list:
    """Write ``assignment.md``, its pictures and ``assignment.html`` into ``target``;
    the paths written. With a ``course`` (autograder.course), ``questions`` are its
    questions and each write-up is shown with the course's numbers and points."""
    found = {}
    for question in questions:
        found[question.id], problems = problems_of(test_dir, question.origin or question)
        if problems:
            raise GraderError("; ".join(problems), shown(found[question.id].path))
        if course is not None:
            found[question.id] = course.writeup(test_dir, question)
    pictures_dir = os.path.join(target, "assignment-pictures")
    os.makedirs(pictures_dir, exist_ok=True)
    jobs_list = [
        (question.id, number, command.line)
        for question in questions
        for number, command in enumerate(
            (c for c in found[question.id].commands if c.block == "picture"), start=1
        )
    ]
    drawn: dict[tuple[str, str], list[tuple[str, bytes]]] = {}
    with tempfile.TemporaryDirectory() as scratch, warm.pool(jobs) as runner:

        def draw(job):
            qid, number, line = job
            folder = tempfile.mkdtemp(dir=scratch)
            try:
                written = run(line, folder, reference_dir, False, runner)
            except ValueError as error:
                raise GraderError(
                    f"the picture command {line!r} {error}",
                    shown(writeup.path_of(test_dir, qid)),
                ) from None
            images = [w for w in written if w.lower().endswith(tuple(PICTURES))]
            if not images:
                raise GraderError(
                    f"the picture command {line!r} draws no picture",
                    shown(writeup.path_of(test_dir, qid)),
                )
            made = []
            for index, image in enumerate(sorted(images), start=1):
                suffix = os.path.splitext(image)[1].lower()
                name = f"{qid}-{number}" + (f"-{index}" if len(images) > 1 else "") + suffix
                with open(image, "rb") as handle:
                    data = handle.read()
                with open(os.path.join(pictures_dir, name), "wb") as handle:
                    handle.write(data)
                made.append((name, data))
            return (qid, line), made

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            drawn.update(pool.map(draw, jobs_list))

    total = sum(q.points for q in questions if not q.extra_credit)
    extra = sum(q.points for q in questions if q.extra_credit)
    summary = f"{len(questions)} questions, {writeup.points_text(total)} points"
    if extra:
        summary += f" and {writeup.points_text(extra)} of extra credit"
    heading = "Reinforcement learning: the assignment"
    if course is not None and course.title:
        heading = course.title
    contents = _contents(questions)
    markdown = [f"# {heading}", "", f"{summary}. {_INTRO}", "", *contents, ""]
    page = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{html.escape(heading)}</title><style>{_STYLE}</style>",
        f"</head><body><h1>{html.escape(heading)}</h1>",
        f"<p>{summary}. {writeup.inline_html(_INTRO)}</p>",
        _contents_html(questions),
    ]
    for question in questions:
        text = found[question.id]

        def as_paths(line, qid=question.id):
            return [f"assignment-pictures/{name}" for name, _ in drawn.get((qid, line), [])]

        def as_data(line, qid=question.id):
            return [
                f"data:{PICTURES[os.path.splitext(name)[1]]};base64,"
                + base64.b64encode(data).decode("ascii")
                for name, data in drawn.get((qid, line), [])
            ]

        markdown.append(writeup.to_markdown(text, as_paths, heading_offset=1))
        page.append(f"<section id='{html.escape(question.id)}'>")
        page.append(writeup.to_html(text, as_data, heading_offset=1))
        page.append("</section>")
    page.append("</body></html>\n")
    written = []
    for name, body in (
        ("assignment.md", "\n".join(markdown)),
        ("assignment.html", "\n".join(page)),
    ):
        path = os.path.join(target, name)
        with open(path, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(body)
        written.append(path)
    return written + [
        os.path.join(pictures_dir, name) for made in drawn.values() for name, _ in made
    ]


_INTRO = (
    "Each question's text is also shown by `python autograder.py --about QUESTION`. Where "
    "the grader adds hidden tests (on Gradescope: new grids, recordings and seeds made "
    "from the reference), they share each question's points with the tests described "
    "here."
)


def _needs(question) -> str:
    return ", ".join(question.depends_on) if question.depends_on else ""


def _points_of(question) -> str:
    text = writeup.points_text(question.points)
    return f"{text} (extra credit)" if question.extra_credit else text


def _contents(questions) -> list[str]:
    lines = ["| question | title | points | graded after |", "|---|---|---|---|"]
    for q in questions:
        lines.append(f"| {q.id} | {q.title} | {_points_of(q)} | {_needs(q)} |")
    return lines


def _contents_html(questions) -> str:
    rows = "".join(
        f"<tr><td><a href='#{html.escape(q.id)}'>{html.escape(q.id)}</a></td>"
        f"<td>{html.escape(q.title)}</td><td>{html.escape(_points_of(q))}</td>"
        f"<td>{html.escape(_needs(q))}</td></tr>"
        for q in questions
    )
    return (
        "<table><tr><th>question</th><th>title</th><th>points</th>"
        f"<th>graded after</th></tr>{rows}</table>"
    )
