"""``python -m autograder prairielearn DIR``: an externally graded PrairieLearn question.

DIR becomes a question folder: ``info.json`` (external grading on, the grading image,
the entry point, the time limit), ``question.html`` (the upload of the agent files and
the grader's results) and ``tests/``, which PrairieLearn mounts at ``/grade/tests``: the
project (framework, environments, reference, the questions' test cases), the lock the
image was built from and ``run.sh``, the entry point.

In the container, ``run.sh`` runs :func:`grade` (``python -m
autograder.instructor.prairielearn``): it writes a "not graded" ``results.json`` first (so
one exists whatever happens), grades ``/grade/student`` with the stored and hidden tests
within the whole-run budget (the grader's ``--total-timeout``, with a hard deadline
behind it), and replaces it with PrairieLearn's results. Agent code runs
as ``nobody`` (the container runs the entry point as root) and the reference and test
cases are readable by root only, as on Gradescope. ``RLGRADE_PRAIRIELEARN_ROOT``
replaces ``/grade`` to try it anywhere.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import uuid

from autograder.errors import GraderError
from autograder.instructor import pins
from autograder.instructor.gradescope import (
    add_question_argument,
    chosen_course,
    project_files,
    question_flags,
    render,
    selected_questions,
)
from autograder.paths import AGENT_FILE_NAMES, shown

HELP = "write an externally graded PrairieLearn question"
DEFAULT_TIMEOUT_S = 300
MARGIN_S = 15  # of PrairieLearn's limit, kept for starting Python and writing results
OUTPUT_CHARS = 20000
GRACE_S = 5  # of the budget, for the grader to write its reports after its own limit
AGENT_FILES = AGENT_FILE_NAMES  # the files students edit


def add_arguments(parser) -> None:
    parser.add_argument("dir", metavar="DIR", help="the question folder to write")
    pins.add_arguments(parser)
    add_question_argument(parser)
    parser.add_argument(
        "--docker-image",
        metavar="NAME",
        help="the grading image (default: rlgrade-grader:pythonX.Y, built from "
        "`python -m autograder container`)",
    )
    parser.add_argument(
        "--timeout-s",
        type=int,
        default=DEFAULT_TIMEOUT_S,
        metavar="SECONDS",
        help=f"PrairieLearn's time limit for one grading ({DEFAULT_TIMEOUT_S}); the "
        f"grader stops {MARGIN_S} s before it",
    )


def run(args) -> int:
    python = pins.choose(args.image, args.python)
    found = chosen_course(args)
    questions = selected_questions(args, found)
    if args.timeout_s <= MARGIN_S + 5:
        raise GraderError(
            f"--timeout-s {args.timeout_s} leaves no time to grade: give more than {MARGIN_S + 5} s"
        )
    folder = os.path.abspath(args.dir)
    tests = os.path.join(folder, "tests")
    if os.path.isdir(tests):
        shutil.rmtree(tests)
    os.makedirs(tests)
    for path, name in project_files(questions, found):
        target = os.path.join(tests, *name.split("/"))
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(path, target)
    with open(os.path.join(tests, "requirements.txt"), "w", encoding="utf-8") as handle:
        handle.write(pins.requirements(python))
    entry = os.path.join(tests, "run.sh")
    budget = str(args.timeout_s - MARGIN_S)
    with open(entry, "w", encoding="utf-8") as handle:
        handle.write(
            render("prairielearn-run.sh", BUDGET=budget, QUESTIONS=question_flags(questions))
        )
    os.chmod(entry, 0o755)
    image = args.docker_image or f"rlgrade-grader:python{python}"
    _write_info(folder, image, args.timeout_s, questions)
    with open(os.path.join(folder, "question.html"), "w", encoding="utf-8") as handle:
        handle.write(render("prairielearn-question.html", FILES=", ".join(AGENT_FILES)))
    print(
        f"wrote the question {shown(folder)}: info.json (image {image}, {args.timeout_s} s),"
        f" question.html, tests/ with run.sh; build the image with "
        f"`python -m autograder container DIR --python {python}`"
    )
    return 0


def _write_info(folder: str, image: str, timeout_s: int, questions) -> None:
    path = os.path.join(folder, "info.json")
    info = {}
    if os.path.exists(path):  # keep the question's identity and whatever else was set
        with open(path, encoding="utf-8") as handle:
            info = json.load(handle)
    title = "Reinforcement learning agents" + (f" ({', '.join(questions)})" if questions else "")
    info.setdefault("uuid", str(uuid.uuid4()))
    info.setdefault("title", title)
    info.setdefault("topic", "Reinforcement learning")
    info.update(type="v3", gradingMethod="External", singleVariant=True)
    info["externalGradingOptions"] = {
        "enabled": True,
        "image": image,
        "entrypoint": "/grade/tests/run.sh",
        "timeout": timeout_s,
    }
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(info, handle, indent=2)
        handle.write("\n")


# -- in the grading container ------------------------------------------------------------


def as_prairielearn(report: dict, output: str = "") -> dict:
    """PrairieLearn's results from a JSON report (``rlgrade.report/1``): the score as a
    fraction, one entry per test with its points."""
    tests = []
    for question in report["questions"]:
        for test in question["tests"]:
            entry = {
                "name": f"{question['id']} {question['title']}: {test['id']}",
                "points": test["score"],
                "max_points": 0.0 if question.get("extra_credit") else test["max_score"],
                "message": test["message"] if not test["passed"] else "",
                "output": test["message"] or "passed",
            }
            # PrairieLearn shows a test at once or not at all: a course file's
            # after_due_date, after_published or hidden keeps its message back.
            if test.get("visibility", "visible") != "visible":
                entry["message"] = entry["output"] = WITHHELD
            tests.append(entry)
    maximum = report["max_score"]
    summary = ", ".join(f"{q['id']} {q['score']:g}/{q['max_score']:g}" for q in report["questions"])
    message = f"rlgrade: {report['score']:g}/{maximum:g} ({summary})"
    for note in report.get("notes", []):
        message += f"\nnote: {note}"
    return {
        "gradable": True,
        "score": min(1.0, max(0.0, report["score"] / maximum)) if maximum else 0.0,
        "message": message,
        "output": output[-OUTPUT_CHARS:],
        "tests": tests,
    }


WITHHELD = "(this test's message is shown later in this course; its points count now)"


def not_graded(reason: str, output: str = "") -> dict:
    """Results for a run that produced no grade: PrairieLearn shows the reason and does
    not count the submission."""
    return {"gradable": False, "score": 0.0, "message": reason, "output": output[-OUTPUT_CHARS:]}


def grade(root: str, budget_s: float, questions: list[str], seed: int | None = None) -> int:
    """Grade ``ROOT/student`` into ``ROOT/results/results.json`` within ``budget_s``."""
    import subprocess
    import tempfile
    import time

    from autograder.paths import ROOT
    from autograder.report import write_text

    results_dir = os.path.join(root, "results")
    os.makedirs(results_dir, exist_ok=True)
    target = os.path.join(results_dir, "results.json")

    def save(results: dict) -> None:
        write_text(target, json.dumps(results, indent=2) + "\n")

    save(not_graded("The autograder started but did not finish; please submit again."))
    seed = int(time.time()) if seed is None else seed
    scratch = tempfile.mkdtemp(prefix="rlgrade-pl-")
    report_path = os.path.join(scratch, "report.json")
    command = [sys.executable, os.path.join(ROOT, "autograder.py")]
    command += ["--student-dir", os.path.join(root, "student"), "--hidden", str(seed)]
    command += ["--json", report_path, "--no-color", "--no-pictures"]
    # The grader keeps the budget itself (what is left is marked not graded, partial
    # credit kept); the deadline below only stops a grader that cannot.
    command += ["--total-timeout", f"{max(1.0, budget_s - GRACE_S):g}"]
    command += ["-q", ",".join(questions)] if questions else []
    # A session of its own: at the deadline the grader and its process group go. Its
    # output goes to a file, which no process it leaves behind can hold open.
    log_path = os.path.join(scratch, "output.txt")
    _adopt_orphans()
    with open(log_path, "w", encoding="utf-8") as log:
        process = subprocess.Popen(
            command, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
        try:
            process.wait(timeout=budget_s)
            timed_out = False
        except subprocess.TimeoutExpired:
            import signal

            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
            _kill_orphans()
            timed_out = True
    with open(log_path, encoding="utf-8", errors="backslashreplace") as log:
        output = log.read()
    if timed_out:
        save(
            {
                "gradable": True,
                "score": 0.0,
                "message": f"Grading stopped: the grader did not finish within the whole "
                f"run's time limit of {budget_s:g} s. Nothing was graded.",
                "output": output[-OUTPUT_CHARS:],
                "tests": [],
            }
        )
        shutil.rmtree(scratch, ignore_errors=True)
        return 0
    try:
        if process.returncode in (0, 1) and os.path.exists(report_path):
            with open(report_path, encoding="utf-8") as handle:
                save(as_prairielearn(json.load(handle), output))
        else:
            save(
                not_graded(
                    "The autograder could not grade this submission: "
                    + (output.strip().splitlines() or ["no reason given"])[-1],
                    output,
                )
            )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


def _adopt_orphans() -> None:
    """Linux: what the grader leaves behind when it is killed (its worker, in a process
    group of its own) becomes our child instead of init's, so the deadline can stop it.
    Elsewhere the container's end does."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
        except (OSError, AttributeError):
            pass


def _kill_orphans() -> None:
    """Kill every process whose parent is this one (those :func:`_adopt_orphans` made
    ours), until there are none."""
    import signal
    import time

    for _ in range(50):
        children = []
        for entry in os.listdir("/proc") if os.path.isdir("/proc") else []:
            try:
                with open(f"/proc/{entry}/stat", encoding="utf-8") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except (OSError, IndexError, ValueError):
                continue
            if int(fields[1]) == os.getpid() and fields[0] != "Z":
                children.append(int(entry))
        for pid in children:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        try:
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass
        except ChildProcessError:
            pass
        if not children:
            return
        time.sleep(0.05)


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m autograder.instructor.prairielearn")
    parser.add_argument("--root", default=os.environ.get("RLGRADE_PRAIRIELEARN_ROOT", "/grade"))
    parser.add_argument("--budget-s", type=float, required=True)
    parser.add_argument("-q", "--question", default="")
    args = parser.parse_args(argv)
    seed = os.environ.get("RLGRADE_HIDDEN_SEED")
    questions = [q for q in args.question.split(",") if q]
    return grade(args.root, args.budget_s, questions, int(seed) if seed else None)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
