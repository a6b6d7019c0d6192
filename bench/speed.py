"""Issue 17's table in one run: every row timed as whole processes, side by side.

    python bench/speed.py [--repeat N] [--batch COUNT] [--against REV] [--results]

Each row runs our ``autograder.py`` (or ``batch``) ``--repeat`` times (median of the wall
time; the CPU time of the grader and its worker follows, the steadier figure on a shared
machine). With
``--against REV`` the same commands run, interleaved, from a copy of the project at git
revision REV (``git archive``, with this interpreter), and a column gives the ratio; with
``--results`` both sides grade a set of submissions (the reference, the stubs, the
classic's solution and buggy variants of the reference) and every test's verdict, score
and message is compared. The baseline runs in a venv of its own that reaches this
interpreter's packages, without the editable install's .pth file (:func:`plain_python`).
With ``CS188_CLASSIC=DIR`` (a checkout of the classic project, solutions filled in) the
first row also runs the classic's ``autograder.py --no-graphics -q Q`` for each of its
questions in ``CS188_CLASSIC_QUESTIONS`` (default ``q1 ... q8``, its eight questions
without Pac-Man), one process each, as it grades.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from _timing import ROOT

GRIDWORLD = "q1,q2,q3,q5,q6,q7,q8,q10"  # our questions that are the classic's 8 gridworld ones
ROWS = [
    # (name, arguments of autograder.py, goal in seconds)
    ("classic's gridworld questions, reference", ["-q", GRIDWORLD], 0.6),
    ("one question, -q q1, reference", ["-q", "q1"], 0.25),
    ("one trivial question, -q q12, reference", ["-q", "q12"], 0.12),
    ("every question, reference", [], 1.5),
]
BATCH_GOAL = 150.0  # submissions per minute, -j 2


CPU = {}  # the last run's CPU time (user + system, with its worker), by command
PYTHONS: dict[str, str] = {}  # a side's folder -> the interpreter it runs (else this one)


def python_of(root: str) -> str:
    return PYTHONS.get(root, sys.executable)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(command, cwd, env=None) -> float:
    """Wall time of ``command``; its CPU time (and its children's) goes to ``CPU``, a
    figure a loaded machine stretches far less than the wall time."""
    cpu = _children_cpu()
    started = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, env=env, check=False)
    elapsed = time.perf_counter() - started
    CPU[tuple(command)] = _children_cpu() - cpu
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(command)} (in {cwd}) failed:\n{done.stderr[-2000:]}")
    return elapsed


def grade_command(root: str, arguments: list[str]) -> list[str]:
    return [
        python_of(root),
        os.path.join(root, "autograder.py"),
        "--student-dir",
        os.path.join(root, "reference"),
        "--no-pictures",
        *arguments,
    ]


def classic_seconds(folder: str) -> float:
    questions = os.environ.get("CS188_CLASSIC_QUESTIONS", "q1 q2 q3 q4 q5 q6 q7 q8").split()
    total = 0.0
    for question in questions:
        command = [sys.executable, "autograder.py", "--no-graphics", "-q", question]
        total += run(command, folder)
    return total


def compiled(root: str) -> str:
    """``root`` with the bytecode of every module written, so that neither side compiles
    at every run where PYTHONDONTWRITEBYTECODE is set (a fresh copy has no cache)."""
    for folder in ("autograder", "environments"):
        command = [sys.executable, "-m", "compileall", "-q", os.path.join(root, folder)]
        subprocess.run(command, check=True, env=dict(os.environ, PYTHONDONTWRITEBYTECODE=""))
    return root


def export(revision: str, scratch: str) -> str:
    target = os.path.join(scratch, "baseline")
    os.makedirs(target)
    archive = subprocess.run(
        ["git", "archive", revision], cwd=ROOT, capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", target], input=archive, check=True)
    PYTHONS[target] = plain_python(scratch)
    return compiled(target)


def plain_python(scratch: str) -> str:
    """This interpreter in a venv of its own that reaches this one's site-packages by a
    .pth file naming them (the .pth files in them are not read): the baseline's. A
    revision before design note 90 would put on its worker's path the checkout that
    this venv's editable install names, a folder a root grader closes to the worker."""
    import sysconfig

    venv = os.path.join(scratch, "venv")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", venv], check=True)
    python = os.path.join(venv, "Scripts" if os.name == "nt" else "bin", "python")
    query = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    done = subprocess.run([python, "-c", query], capture_output=True, text=True, check=True)
    with open(os.path.join(done.stdout.strip(), "this-python.pth"), "w", encoding="utf-8") as f:
        f.write(sysconfig.get_paths()["purelib"] + "\n")
    return python


def submissions(scratch: str) -> dict[str, str]:
    """A few submissions of every sort: correct, stub, and one bug per agent file."""
    sys.path.insert(0, os.path.join(ROOT, "tests", "fixtures"))
    from variants import variant

    found = {
        "reference": os.path.join(ROOT, "reference"),
        "student stubs": os.path.join(ROOT, "student"),
        "classic solution": os.path.join(ROOT, "tests", "fixtures", "classic_solution"),
    }
    for family, change in [
        ("vi_buggy", "in_place"),
        ("vi_buggy", "sweep_smallest_first"),
        ("q_buggy", "no_future"),
        ("q_buggy", "always_random"),
        ("analysis_buggy", "bridge_noisy"),
        ("passive_buggy", "td_swapped"),
    ]:
        folder = os.path.join(scratch, "subs", f"{family}-{change}")
        shutil.copytree(os.path.join(ROOT, "reference"), folder)
        file, source = variant(family, change)
        with open(os.path.join(folder, file), "w", encoding="utf-8") as handle:
            handle.write(source)
        found[f"{family} {change}"] = folder
    return found


def verdicts(root: str, student: str, scratch: str) -> dict:
    report = os.path.join(scratch, "report.json")
    command = [python_of(root), os.path.join(root, "autograder.py"), "--student-dir", student]
    run(command + ["--no-pictures", "--json", report], root)
    with open(report, encoding="utf-8") as handle:
        data = json.load(handle)
    return {
        (question["id"], test["id"]): (test["status"], test["score"], test["message"])
        for question in data["questions"]
        for test in question["tests"]
    }


def compare_results(baseline: str, scratch: str) -> int:
    differences = 0
    for name, folder in submissions(scratch).items():
        ours, theirs = verdicts(ROOT, folder, scratch), verdicts(baseline, folder, scratch)
        changed = [
            key for key in sorted(set(ours) | set(theirs)) if ours.get(key) != theirs.get(key)
        ]
        differences += len(changed)
        passed = sum(1 for status, _, _ in ours.values() if status == "passed")
        print(f"  {name:<36} {len(ours)} tests, {passed} passed, {len(changed)} differ")
        for key in changed[:5]:
            print(f"      {'/'.join(key)}: now {ours.get(key)}, before {theirs.get(key)}")
    return differences


def batch_rate(root: str, count: int, scratch: str) -> float:
    subs = os.path.join(scratch, f"batch-{count}")
    if not os.path.isdir(subs):
        sources = [os.path.join(ROOT, "reference"), os.path.join(ROOT, "student")]
        for index in range(count):
            shutil.copytree(sources[index % 2], os.path.join(subs, f"s{index:03d}"))
    gradebook = os.path.join(scratch, "grades.csv")
    if os.path.exists(gradebook):
        os.unlink(gradebook)
    command = [python_of(root), "-m", "autograder", "batch", subs, "--csv", gradebook, "-j", "2"]
    return count / (run(command, root) / 60)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--batch", type=int, default=20, help="submissions (0: no batch row)")
    parser.add_argument("--against", metavar="REV", help="a git revision to run beside")
    parser.add_argument("--results", action="store_true", help="compare verdicts with REV")
    args = parser.parse_args()
    classic = os.environ.get("CS188_CLASSIC")
    with tempfile.TemporaryDirectory() as scratch:
        compiled(ROOT)
        baseline = export(args.against, scratch) if args.against else None
        sides = [("now", ROOT)] + ([(args.against, baseline)] if baseline else [])
        bare = statistics.median(
            run([sys.executable, "-c", "pass"], ROOT) for _ in range(args.repeat)
        )
        print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; ", end="")
        print(f"python -c pass: {bare:.3f} s; medians of {args.repeat} runs")
        header = f"{'work':<44} {'now':>8}"
        header += f" {args.against[:12]:>12} {'ratio':>6}" if baseline else ""
        header += f" {'classic':>8}" if classic else ""
        print(header + f" {'goal':>8}  met")
        cpu_rows = []
        for index, (name, arguments, goal) in enumerate(ROWS):
            times = {label: [] for label, _ in sides}
            cpu = {label: [] for label, _ in sides}
            classic_times = []
            for _ in range(args.repeat):
                for label, root in sides:
                    command = grade_command(root, arguments)
                    times[label].append(run(command, root))
                    cpu[label].append(CPU[tuple(command)])
                if classic and index == 0:
                    classic_times.append(classic_seconds(classic))
            now = statistics.median(times["now"])
            line = f"{name:<44} {now:7.3f}s"
            if baseline:
                before = statistics.median(times[args.against])
                line += f" {before:11.3f}s {before / now:5.2f}x"
            if classic:
                line += f" {statistics.median(classic_times):7.3f}s" if classic_times else " " * 9
            print(line + f" {goal:7.2f}s  {'yes' if now <= goal else 'no'}", flush=True)
            cpu_rows.append((name, {label: statistics.median(cpu[label]) for label in cpu}))
        print("CPU time (user + system, grader and worker), medians:")
        for name, cpu in cpu_rows:
            line = f"  {name:<42} {cpu['now']:7.3f}s"
            if baseline:
                before = cpu[args.against]
                line += f" {before:11.3f}s {before / cpu['now']:5.2f}x"
            print(line)
        if args.batch:
            line = f"{f'batch of {args.batch}, every question, -j 2':<44}"
            now = batch_rate(ROOT, args.batch, scratch)
            line += f" {now:6.1f}/m"
            if baseline:
                before = batch_rate(baseline, args.batch, scratch)
                line += f" {before:10.1f}/m {now / before:5.2f}x"
            line += " " * 9 if classic else ""
            print(line + f" {BATCH_GOAL:6.0f}/m  {'yes' if now >= BATCH_GOAL else 'no'}")
        if baseline and args.results:
            print(f"verdicts, scores and messages, now against {args.against}:")
            differences = compare_results(baseline, scratch)
            print(f"  {differences} differences")
            return 1 if differences else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
