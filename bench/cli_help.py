"""Wall time of ``python autograder.py --help`` (budget: 0.15 s; no numpy/matplotlib/pymunk)."""

import sys

from _timing import report, time_command

if __name__ == "__main__":
    median, best = time_command([sys.executable, "autograder.py", "--help"], repeat=11)
    report("python autograder.py --help", median, best)
    median, best = time_command([sys.executable, "-c", "pass"], repeat=11)
    report("python -c pass (interpreter start-up, for scale)", median, best)
