"""Approximate Q-learning (``ApproximateQAgent``) graded by replay: the q_learning_replay
kind with a feature extractor, comparing the weights at each checkpoint as well."""

from autograder.kinds.q_learning_replay import (  # noqa: F401  (the kind's interface)
    MODULE,
    check,
    from_spec,
    generate,
    grade,
    payload,
    skeleton,
    work,
)
