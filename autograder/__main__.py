"""``python -m autograder``: grading, and the instructor tools (``generate``, ``verify``)."""

import sys

from autograder.cli import main

sys.exit(main())
