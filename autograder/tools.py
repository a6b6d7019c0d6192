"""Instructor tools that work on whole folders: the student handout and batch grading.

``handout DIR`` writes the student distribution (no reference/, no specs, no framework
tests) and checks it by grading, in fresh processes run from the handout itself, its
stubs (must score 0) and a copy solved with the reference (must get full marks).

``batch SUBMISSIONS --csv grades.csv`` grades every submission (a folder or a zip) in
its own grader process, several at once with ``-j``, and writes one CSV row per
submission as soon as it is graded; a second run skips the rows already written.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor, as_completed

from autograder.errors import GraderError
from autograder.paths import REFERENCE_DIR, ROOT, shown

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
AGENT_FILES = ("valueIterationAgents.py", "qlearningAgents.py", "analysis.py", "passiveAgents.py")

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

Watch your agents: `python -m environments.gridworld -a value -i 100 --save values.png`,
`python -m environments.gridworld -a q -k 50 -q`,
`python -m environments.crawler --steps 5000 --gif crawl.gif --plot curve.png`.
Add `--help` to any of them for the options.
"""


# -- handout -----------------------------------------------------------------------------
def handout(target: str) -> int:
    target = os.path.abspath(target)
    if os.path.exists(target) and os.listdir(target):
        raise GraderError("the handout folder exists and is not empty", shown(target))
    _copy_tree(ROOT, target)
    with open(os.path.join(target, "README.md"), "w", encoding="utf-8") as handle:
        handle.write(STUDENT_README)
    print(f"wrote the handout to {shown(target)}")
    stubs = _grade_folder(target, os.path.join(target, "student"))
    if stubs["score"] != 0:
        raise GraderError(f"the handout's stubs score {stubs['score']}, not 0", shown(target))
    print(f"  its stubs score 0 of {stubs['max_score']:g}")
    with tempfile.TemporaryDirectory() as scratch:
        solved = os.path.join(scratch, "solved")
        shutil.copytree(os.path.join(target, "student"), solved)
        for name in AGENT_FILES:
            if os.path.exists(os.path.join(REFERENCE_DIR, name)):
                shutil.copy(os.path.join(REFERENCE_DIR, name), solved)
        full = _grade_folder(target, solved)
    if full["score"] != full["max_score"]:
        raise GraderError(
            f"a copy solved with the reference scores {full['score']:g} of {full['max_score']:g}",
            shown(target),
        )
    print(f"  a copy solved with the reference gets full marks ({full['score']:g})")
    for folder, _dirs, _files in os.walk(target):  # grading as root narrowed some modes
        os.chmod(folder, 0o755)
    return 0


def _copy_tree(source: str, target: str) -> None:
    def ignore(folder, names):
        skipped = {n for n in names if n in HANDOUT_SKIP or n.endswith((".pyc", ".egg-info"))}
        if os.path.abspath(folder) == os.path.join(ROOT, "test_cases"):
            skipped.add("specs")  # specs name the answers to some questions
        if os.path.abspath(folder) == ROOT:
            skipped |= {n for n in names if n.endswith((".png", ".gif", ".zip", ".csv"))}
        return skipped

    shutil.copytree(source, target, ignore=ignore, dirs_exist_ok=True)


def _grade_folder(project: str, student_dir: str, extra=(), timeout: float = 900) -> dict:
    """Grade ``student_dir`` with the grader of ``project``, in a fresh process."""
    with tempfile.TemporaryDirectory() as scratch:
        report = os.path.join(scratch, "report.json")
        command = [
            sys.executable,
            os.path.join(project, "autograder.py"),
            "--student-dir",
            student_dir,
            "--json",
            report,
            "--no-color",
            "--no-pictures",  # a gradebook needs scores, not pictures in the project folder
            *extra,
        ]
        result = subprocess.run(
            command, cwd=project, capture_output=True, text=True, timeout=timeout
        )
        if result.returncode not in (0, 1) or not os.path.exists(report):
            reason = (result.stderr.strip().splitlines() or ["no report"])[-1]
            raise GraderError(f"grading failed: {reason}", shown(student_dir))
        with open(report, encoding="utf-8") as handle:
            return json.load(handle)


# -- batch -------------------------------------------------------------------------------
def submissions_in(folder: str) -> list[tuple[str, str]]:
    """``(identifier, path)`` of every submission: each subfolder and each zip file."""
    if not os.path.isdir(folder):
        raise GraderError("the submissions folder does not exist", shown(folder))
    found = []
    for name in sorted(os.listdir(folder)):
        path = os.path.join(folder, name)
        if name.startswith("."):
            continue
        if os.path.isdir(path):
            found.append((name, path))
        elif name.endswith(".zip"):
            found.append((name[:-4], path))
    return found


def _unpack(path: str, scratch: str) -> str:
    if os.path.isdir(path):
        return path
    target = os.path.join(scratch, "submission")
    os.makedirs(target)
    with zipfile.ZipFile(path) as archive:
        for member in archive.infolist():
            name = os.path.normpath(member.filename)
            if name.startswith(("..", "/")) or os.path.isabs(name):
                continue  # no member may land outside the folder
            archive.extract(member, target)
    return target


def grade_submission(identifier: str, path: str, questions, timeout: float) -> dict:
    started = time.perf_counter()
    row = {"id": identifier, "scores": {}, "total": 0.0, "status": "graded"}
    try:
        with tempfile.TemporaryDirectory() as scratch:
            folder = _unpack(path, scratch)
            from autograder.cli import find_agent_folder

            folder = find_agent_folder(folder)
            if not any(name.endswith(".py") for name in os.listdir(folder)):
                row["status"] = "error: no agent files (.py) in the submission"
            extra = ["-q", ",".join(questions)] if questions else []
            report = _grade_folder(ROOT, folder, extra, timeout)
            row["scores"] = {q["id"]: q["score"] for q in report["questions"]}
            row["total"] = report["score"]
            row["max"] = report["max_score"]
    except zipfile.BadZipFile:
        row["status"] = "error: not a valid zip file"
    except subprocess.TimeoutExpired:
        row["status"] = f"error: grading took longer than {timeout:g} s"
    except GraderError as error:
        row["status"] = f"error: {error.reason}"
    except OSError as error:
        row["status"] = f"error: {error}"
    row["duration_s"] = time.perf_counter() - started
    return row


def batch(folder: str, csv_path: str, jobs: int = 1, questions=None, timeout: float = 900) -> int:
    from autograder import discovery
    from autograder.paths import TEST_DIR

    ids = [q for q in discovery.question_ids(TEST_DIR) if not questions or q in questions]
    done = set()
    if os.path.exists(csv_path):
        with open(csv_path, newline="", encoding="utf-8") as handle:
            done = {row["submission"] for row in csv.DictReader(handle)}
    todo = [(i, p) for i, p in submissions_in(folder) if i not in done]
    header = ["submission", *ids, "total", "duration_s", "status"]
    new_file = not os.path.exists(csv_path)
    lock = threading.Lock()
    progress = _Progress(len(todo), len(done))
    with open(csv_path, "a", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        if new_file:
            writer.writerow(header)
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            futures = [pool.submit(grade_submission, i, p, questions, timeout) for i, p in todo]
            for future in as_completed(futures):
                row = future.result()
                with lock:
                    writer.writerow(
                        [
                            row["id"],
                            *[_cell(row["scores"].get(q)) for q in ids],
                            _cell(row["total"]),
                            f"{row['duration_s']:.2f}",
                            row["status"],
                        ]
                    )
                    handle.flush()
                    progress.step(row["id"])
    progress.close()
    print(f"graded {len(todo)} submissions ({len(done)} already in {shown(csv_path)})")
    return 0


def _cell(value) -> str:
    if value is None:
        return ""
    return f"{value:.4f}".rstrip("0").rstrip(".")


class _Progress:
    def __init__(self, total: int, skipped: int):
        self.total, self.done = total, 0
        self.tty = sys.stderr.isatty()
        self.started = time.perf_counter()
        if skipped:
            print(f"resuming: {skipped} submissions already graded", file=sys.stderr)

    def step(self, identifier: str) -> None:
        self.done += 1
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed * 60 if elapsed else 0.0
        if self.tty:
            bar = "#" * int(25 * self.done / max(1, self.total))
            sys.stderr.write(f"\r[{bar:<25}] {self.done}/{self.total}  {rate:.1f}/min")
            sys.stderr.flush()
        else:
            print(f"[{self.done}/{self.total}] {identifier}", file=sys.stderr)

    def close(self) -> None:
        if self.tty:
            sys.stderr.write("\n")
