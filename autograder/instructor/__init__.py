"""The instructor's verbs: ``python -m autograder VERB ...``, one module per verb.

``generate``
    test files from the specs and the reference (:mod:`.generate`);
``verify``
    every stored test file against its schema and the reference (:mod:`.verify`);
``handout``
    the student distribution, checked by grading it (:mod:`.handout`);
``gradescope``
    the Gradescope autograder package (:mod:`.gradescope`, with ``templates/``);
``batch``
    a folder of submissions graded into a CSV gradebook (:mod:`.batch`);
``prairielearn``
    an externally graded PrairieLearn question (:mod:`.prairielearn`);
``github``
    GitHub Actions and GitHub Classroom workflows of a student repository (:mod:`.github`);
``gitlab``
    the GitLab CI job of a student repository (:mod:`.gitlab`);
``container``
    the build folder of a grading image (:mod:`.container`);
``course``
    the course file checked, or started from a profile (:mod:`.course`).

Beside them: :mod:`.reference` runs the reference agents in a worker (generate, verify and
the hidden tests use it), :mod:`.recording` records replay sequences and :mod:`.pins`
holds the locks (pinned dependencies per Python) the packages install. Each verb module
has ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> exit code``.

This package's own import is light (the CLI reads :data:`VERBS` to route a command line);
a verb's module is imported only when that verb runs.
"""

from __future__ import annotations

VERBS = (
    "generate",
    "verify",
    "handout",
    "gradescope",
    "batch",
    "prairielearn",
    "github",
    "gitlab",
    "container",
    "course",
)


def main(argv: list[str]) -> int:
    """Run the verb named by ``argv[0]`` with the rest of ``argv``; the exit code."""
    import argparse
    import importlib
    import sys

    from autograder.errors import GraderError

    parser = argparse.ArgumentParser(prog="python -m autograder")
    commands = parser.add_subparsers(dest="command", required=True)
    modules = {}
    for verb in VERBS:
        module = importlib.import_module(f"{__name__}.{verb}")
        module.add_arguments(commands.add_parser(verb, help=module.HELP))
        modules[verb] = module
    args = parser.parse_args(argv)
    from environments import bootstrap

    if not bootstrap.set_up("rlgrade"):
        return 2
    try:
        return modules[args.command].run(args)
    except GraderError as error:
        print(f"rlgrade: {error.describe()}", file=sys.stderr)
        return 2
