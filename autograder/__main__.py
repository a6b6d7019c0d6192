"""``python -m autograder``: grading (the flags of ``autograder.py``), and the instructor's
verbs ``generate``, ``verify``, ``handout``, ``gradescope``, ``batch``,
``prairielearn``, ``github``, ``gitlab``, ``container`` and ``course``
(:mod:`autograder.instructor`)."""

import sys

from autograder.cli import main

sys.exit(main())
