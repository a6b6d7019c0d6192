"""Errors that stop the grader before or while grading (exit code 2)."""


class GraderError(Exception):
    """The grader cannot run: a bad flag, a malformed or missing test case, no student folder.

    ``path`` names the file, ``field`` the place inside it (a dotted path such as
    ``checkpoints[2].values[0].state``).
    """

    def __init__(self, message: str, path: str | None = None, field: str | None = None):
        self.path = path
        self.field = field
        self.reason = message
        super().__init__(self.describe())

    def describe(self) -> str:
        parts = []
        if self.path:
            parts.append(self.path)
        if self.field:
            parts.append(f"field {self.field}")
        prefix = ": ".join(parts)
        return f"{prefix}: {self.reason}" if prefix else self.reason


class WorkerStartError(GraderError):
    """No worker process could be started (the machine's or the user's process limit,
    say): the grader's trouble, never the submission's, and never a reason to leave a
    hidden test out as one that does not suit its kind."""


class StudentError(Exception):
    """A problem with agent code that a kind's ``work`` function finds in the worker (a
    missing class, a wrong action), as opposed to an exception agent code raised.
    ``error_class`` names it in the response (``missing_class``, ``wrong_action``): one of
    :data:`STUDENT_ERROR_CLASSES`. Agent code can raise this class too, with any text;
    the worker reports one whose class is not among those as an ordinary exception."""

    def __init__(self, error_class: str, message: str):
        self.error_class = error_class
        super().__init__(message)


# What the framework's own StudentErrors are called (tests/test_hostile.py checks that
# the source raises no other): never "framework", which only the framework's own failures
# may claim.
STUDENT_ERROR_CLASSES = frozenset(
    {
        "file_not_found",
        "import_timeout",
        "missing_class",
        "missing_function",
        "syntax_error",
        "wrong_action",
    }
)
