"""The test kinds. Each kind is one module with three functions:

``check(data, where)``
    semantic checks of a test file beyond its schema (in the grader process);
``work(payload, ctx)``
    runs agent code on the inputs and returns its outputs (in the worker process only);
``grade(test, session)``
    builds the inputs, asks the worker for outputs and compares them with the test's
    expectations (in the grader process), returning an :class:`autograder.results.Outcome`.
"""

import importlib

KINDS = (
    "value_iteration",
    "async_value_iteration",
    "prioritized_sweeping",
    "q_learning_replay",
    "epsilon_greedy",
    "q_learning_live",
    "analysis_policy",
    "approximate_q_replay",
    "model_based",
    "direct_evaluation",
    "td_learning",
    "crawler_replay",
    "crawler_live",
)


def get(kind: str):
    if kind not in KINDS:
        raise KeyError(kind)
    return importlib.import_module(f"{__name__}.{kind}")
