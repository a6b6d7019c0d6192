"""Grade your agents: ``python autograder.py`` (or ``-q q1``, ``--help``)."""

import sys

from autograder.cli import main

if __name__ == "__main__":
    sys.exit(main())
