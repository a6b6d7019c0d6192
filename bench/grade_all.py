"""Wall time of grading every question with the reference: as this platform grades, and
through the portable worker (RLGRADE_PORTABLE_WORKER=1, the path Windows takes)."""

import os
import statistics
import subprocess
import sys
import time

from _timing import ROOT, report

COMMAND = [sys.executable, "autograder.py", "--student-dir", "reference", "--no-pictures"]


def time_with(env, repeat=7):
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        subprocess.run(COMMAND, cwd=ROOT, capture_output=True, check=True, env=env)
        times.append(time.perf_counter() - started)
    return statistics.median(times), min(times)


if __name__ == "__main__":
    report("full grade, this platform's worker", *time_with(dict(os.environ)))
    portable = dict(os.environ, RLGRADE_PORTABLE_WORKER="1")
    report("full grade, portable worker (as on Windows)", *time_with(portable))
