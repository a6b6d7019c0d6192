"""Prioritized sweeping value iteration: the value_iteration kind, another class (and theta)."""

from autograder.kinds.value_iteration import (  # noqa: F401  (the kind's interface)
    MODULE,
    check,
    from_spec,
    generate,
    grade,
    payload,
    skeleton,
    work,
)
