"""Q-learning on the crawler, graded by replaying transitions recorded from a seeded
run of the simulated robot: the q_learning_replay kind with the crawler's state space
(``{"type": "crawler", "arm_buckets": 7, "hand_buckets": 9}``). Grading needs no physics
engine: the recorded rewards are data, so the result is the same on every platform and
with every version of pymunk."""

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
