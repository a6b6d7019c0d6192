"""rlgrade's grading engine: discovery, test kinds, worker isolation, reports, tools.

Importing this package is cheap on purpose: ``python autograder.py --help`` must not
load numpy, matplotlib or pymunk. Heavy modules are imported where they are used.
"""

__version__ = "0.1.0"
