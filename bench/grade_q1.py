"""Wall time of grading q1 with the reference (budget: 0.5 s on the 2-core machine)."""

import sys

from _timing import report, time_command

if __name__ == "__main__":
    command = [sys.executable, "autograder.py", "-q", "q1", "--student-dir", "reference"]
    median, best = time_command(command, repeat=7)
    report("python autograder.py -q q1 --student-dir reference", median, best)
