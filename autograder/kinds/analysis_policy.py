"""Analysis questions (``analysis.py``): parameters that make a policy behave as asked.

The student's function returns parameters, e.g. ``(discount, noise)`` or
``(discount, noise, livingReward)``, or ``'NOT POSSIBLE'``. The worker answers only
those numbers (or that text); everything else happens in the grader, with the grader's
own code (:mod:`autograder.kinds._planning`): value iteration with those parameters,
then the greedy policy followed from the start *without* noise. The test checks where
the path goes (``reach``: an exit, or ``null`` for "no exit at all") and whether it passes
next to the cliff (``risk``: true, it must touch one of ``risky_cells``; false, it must
touch none). Where actions tie (within 1e-9), the walk takes the first of them in the
grid's order (north, west, south, east), as the classic's ``argMax`` does (design note
37); the generator accepts a reference answer only if every choice among ties does what
is asked.

A question whose answer is 'NOT POSSIBLE' stores only the SHA-256 of that answer
(``not_possible_sha256``), never the answer in plain text. For such a question a pair
of numbers is checked by experiment instead (``learning``): the grader's Q-learner learns
with them for the given episodes, over several seeds, and must cross to ``reach`` in
every one.
"""

from __future__ import annotations

import math
import numbers

from autograder.display import show_state
from autograder.errors import GraderError
from autograder.kinds import _common, _planning, q_learning_live
from autograder.protocol import decode_state, encode_number
from autograder.results import Outcome, TestFailed

NOT_POSSIBLE = "NOT POSSIBLE"
MAX_FIELDS = 8


TEXT = _common.TEXT


def answer_schema() -> dict:
    return {
        "anyOf": [
            {
                "type": "object",
                "properties": {"answer": {"type": "string", "maxLength": 200}, "function": TEXT},
                "required": ["answer"],
                "additionalProperties": False,
            },
            {
                "type": "object",
                "properties": {
                    "answer": {"type": "array", "items": _common.NUMBER, "maxItems": MAX_FIELDS},
                    "function": TEXT,
                },
                "required": ["answer"],
                "additionalProperties": False,
            },
            {
                "type": "object",
                "properties": {"answer": {"type": "null"}, "shape": TEXT, "function": TEXT},
                "required": ["answer", "shape"],
                "additionalProperties": False,
            },
        ]
    }


def digest(answer: str) -> str:
    import hashlib  # the grader's alone: the worker never loads it for this kind

    return hashlib.sha256(" ".join(answer.upper().split()).encode()).hexdigest()


def check(data: dict, where: str) -> None:
    gridworld = _common.check_gridworld(data["environment"], where)
    reach = data.get("reach")
    if reach is not None and not gridworld.is_exit(decode_state(reach)):
        raise GraderError(f"{reach!r} is not an exit of this grid", where, "reach")


def payload(data: dict) -> dict:
    return {"function": data["function"], "fields": data["fields"]}


def _number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


# The names the classic's own graders call a function by, in other years: "bridge
# crossing revisited" is question8() here, question7() in 2025, question6() before.
CLASSIC_NAMES = {"question8": ("question7", "question6")}


def names_of(function: str) -> tuple[str, ...]:
    """The names a test's function may have in a student's file, in the order tried."""
    return (function, *CLASSIC_NAMES.get(function, ()))


def work(payload: dict, ctx) -> dict:
    """In the worker: the student's answer, and nothing computed from it."""
    name = payload["function"]
    for candidate in names_of(name)[1:]:
        if not callable(ctx.load_attribute("analysis", name)) and callable(
            ctx.load_attribute("analysis", candidate)
        ):
            name = candidate
            break
    function = ctx.load_function("analysis", name)
    answer = ctx.call(f"calling {name}()", function)
    found = {} if name == payload["function"] else {"function": name}
    if isinstance(answer, str):
        return {"answer": answer[:200], **found}
    fields = payload["fields"]
    if (
        not isinstance(answer, (tuple, list))
        or len(answer) != len(fields)
        or not all(_number(v) for v in answer)
    ):
        return {"answer": None, "shape": _describe(answer), **found}
    return {"answer": [encode_number(v) for v in answer], **found}


def _describe(answer) -> str:
    try:
        text = repr(answer)
    except Exception:
        text = type(answer).__name__
    return text if len(text) <= 80 else text[:77] + "..."


_NAMES = {
    "discount": "discount",
    "noise": "noise",
    "living_reward": "living reward",
    "epsilon": "epsilon",
    "learning_rate": "learning rate",
}


def _show_answer(data, answer) -> str:
    return ", ".join(f"{_NAMES[f]} {v:g}" for f, v in zip(data["fields"], answer))


def _goal_text(data, mdp) -> str:
    reach = data.get("reach")
    if reach is None:
        target = "never reaches an exit"
    else:
        target = f"goes to {q_learning_live.describe_exit(mdp, decode_state(reach))}"
    risk = data.get("risk")
    if risk is True:
        target += ", risking the cliff"
    elif risk is False:
        target += ", avoiding the cliff"
    return target


def grade(test, session) -> Outcome:
    data = test.data
    passed, message = grade_answer(data, session.run(test, payload(data)), session.hide_expected)
    return Outcome(passed, message)


def grade_answer(data: dict, result: dict, hide_expected: bool = False) -> tuple[bool, str]:
    """:func:`evaluate`, saying which function answered when it had a classic name."""
    used = result.get("function")
    if used is None:
        return evaluate(data, result, hide_expected)
    if used not in names_of(data["function"])[1:]:
        raise TestFailed("your agent's answer names a function the test does not ask for")
    passed, message = evaluate(data, result, hide_expected, used)
    note = (
        f"(graded {used}(), the classic project's name for {data['function']}(): "
        f"analysis.py has no {data['function']}())"
    )
    return passed, f"{message}\n{note}" if message else note


def evaluate(
    data: dict, result: dict, hide_expected: bool = False, name: str | None = None
) -> tuple[bool, str]:
    """Decide whether the answer's outcome meets the test's criteria; a message if not.
    ``name``: the function that answered (the test's, by default)."""
    name = name or data["function"]
    answer = result["answer"]
    fields = data["fields"]
    if isinstance(answer, str):
        if "not_possible_sha256" in data and digest(answer) == data["not_possible_sha256"]:
            return True, ""
        if digest(answer) == digest(NOT_POSSIBLE):
            return False, f"{name}() says {NOT_POSSIBLE!r}, but it is possible"
        return False, (
            f"{name}() returns the string {answer!r}: return numbers "
            f"({', '.join(fields)}) or {NOT_POSSIBLE!r}"
        )
    if isinstance(answer, list):  # inf and nan travel as notes: the rules below name them
        answer = [_nonfinite(v) for v in answer]
    if answer is None or len(answer) != len(fields) or not all(_real(v) for v in answer):
        shape = result.get("shape") or "something else"
        return False, (
            f"{name}() returns {shape}: return {len(fields)} "
            f"numbers ({', '.join(fields)}) or {NOT_POSSIBLE!r}"
        )
    values = dict(zip(fields, answer))
    broken = broken_rule(data, values)
    if broken:
        return False, f"{name}() = ({_show_answer(data, answer)}): {broken}"
    mdp = _common.check_gridworld(data["environment"], "")
    if "learning" in data:
        return _evaluate_learning(data, values, mdp)
    found, risky = walks_of(data, values)
    path = found.path
    end = q_learning_live.reached(path, mdp)
    touched = [s for s in path if s in risky]
    if walk_meets(data, path, risky, mdp):
        return True, ""
    start = show_state(mdp.getStartState())
    if end is None:
        did = "never reaches an exit"
    else:
        did = f"goes to {q_learning_live.describe_exit(mdp, end)}"
    if risky:
        did += ", next to the cliff" if touched else ", away from the cliff"
    trail = " -> ".join(show_state(s) for s in path[:14]) + (" -> ..." if len(path) > 14 else "")
    asked = (
        "" if hide_expected else (f"; the question asks for a policy that {_goal_text(data, mdp)}")
    )
    message = (
        f"{name}() = ({_show_answer(data, answer)}): the policy from {start} "
        f"{did}{asked}. Its path: {trail}"
    )
    if found.ties and some_walk_meets(data, found, risky):
        state, actions = found.ties[0]
        message += (
            f". At {show_state(state)} the actions {' and '.join(repr(a) for a in actions)} "
            "tie: the grader takes the first of tied actions in the grid's order (north, "
            "west, south, east), as the classic argMax does, and another choice would do "
            "what is asked; choose parameters without a tie that decides"
        )
    return False, message


# The rules every answer keeps, by field: (low, high, why), the bounds included.
RANGES = {
    "discount": (0.0, 1.0, "a discount above 1 makes the values grow without bound"),
    "noise": (0.0, 1.0, "it is a probability"),
    "epsilon": (0.0, 1.0, "it is a probability"),
    "learning_rate": (0.0, 1.0, "a step from the old estimate towards the sample"),
}


def broken_rule(data: dict, values: dict) -> str:
    """The question's rule the answer breaks, in a sentence ("" when it keeps them all):
    each field in its range (the living reward any finite number), and, where the test
    says ``change_one_of``, at most one of those parameters changed."""
    for field, value in values.items():
        label = _NAMES[field]
        if not math.isfinite(value):
            return f"the {label} must be a finite number"
        if field in RANGES:
            low, high, why = RANGES[field]
            if not low <= value <= high:
                return f"the {label} must be between {low:g} and {high:g} ({why}), not {value:g}"
    given = data.get("change_one_of")
    if given:
        changed = [f for f, v in given.items() if not math.isclose(values[f], v, abs_tol=1e-12)]
        if len(changed) > 1:  # (changing none is judged by where the policy goes)
            told = " and ".join(f"{_NAMES[f]} {v:g}" for f, v in given.items())
            did = " and ".join(_NAMES[f] for f in changed)
            return f"the question says to change exactly one of {told}; this answer changes {did}"
    return ""


def walks_of(data: dict, values: dict):
    """The grader's value iteration with the answer's ``values`` (discount, noise, living
    reward), and the greedy walks of its policy on the grid without noise; with the
    test's risky cells."""
    environment = dict(data["environment"])
    environment["noise"] = values.get("noise", environment.get("noise", 0.2))
    environment["living_reward"] = values.get(
        "living_reward", environment.get("living_reward", 0.0)
    )
    planned = _common.check_gridworld(environment, "")
    plain = _common.check_gridworld({**environment, "noise": 0.0}, "")
    best = _planning.planned_policy(planned, values["discount"], data["iterations"])
    found = _planning.walks(plain, plain.getStartState(), best)
    return found, {decode_state(s) for s in data.get("risky_cells", [])}


def _nonfinite(value):
    if isinstance(value, dict) and value.get("__nonfinite__") in ("inf", "-inf", "nan"):
        return float(value["__nonfinite__"])
    return value


def _real(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _criteria(data: dict):
    reach = decode_state(data["reach"]) if data.get("reach") is not None else None
    return reach, data.get("risk")


def walk_meets(data: dict, path: list, risky: set, mdp) -> bool:
    """Whether the walk ``path`` does what ``data`` asks."""
    reach, risk = _criteria(data)
    touched = any(s in risky for s in path)
    return q_learning_live.reached(path, mdp) == reach and (risk is None or touched == risk)


def every_walk_meets(data: dict, found: _planning.Walks, risky: set) -> bool:
    """Whether every greedy walk, whatever it chooses among tied actions, does what
    ``data`` asks: ends at ``reach`` (None: at no exit), touches or avoids ``risky``."""
    reach, risk = _criteria(data)
    if found.outcomes() != {reach}:
        return False
    if risk is True:
        if reach is None:  # no question asks to loop by the cliff: the first walk decides
            return any(s in risky for s in found.path)
        return not found.reaches_avoiding(reach, risky)
    if risk is False:
        return not found.visited & risky
    return True


def some_walk_meets(data: dict, found: _planning.Walks, risky: set) -> bool:
    """Whether some greedy walk may do what ``data`` asks (for the message about ties)."""
    reach, risk = _criteria(data)
    if reach not in found.outcomes():
        return False
    if risk is False and reach is not None:
        return found.reaches_avoiding(reach, risky)
    if risk is True:
        return bool(found.visited & risky)
    return True


def _evaluate_learning(data, values, mdp):
    """q8: the grader's own Q-learner learns with the answer's epsilon and learning rate,
    once per seed; every greedy walk of every run must end at ``reach``."""
    reach = decode_state(data["reach"])
    learning = data["learning"]
    plain = _common.check_gridworld({**data["environment"], "noise": 0.0}, "")
    crossed = 0
    for seed in range(learning["seeds"]):
        q = _planning.q_learning(
            mdp,
            values["epsilon"],
            values["learning_rate"],
            learning["discount"],
            learning["episodes"],
            learning.get("max_steps", 200),
            seed,
        )
        found = _planning.walks(plain, plain.getStartState(), _planning.table_policy(q))
        crossed += q_learning_live.reached(found.path, mdp) == reach
    if crossed == learning["seeds"]:
        return True, ""
    answer = [values[field] for field in data["fields"]]
    return False, (
        f"{data['function']}() = ({_show_answer(data, answer)}): after "
        f"{learning['episodes']} episodes the greedy policy reaches "
        f"{q_learning_live.describe_exit(mdp, reach)} in {crossed} of {learning['seeds']} "
        "seeded runs; an answer must work every time"
    )


# -- generation ----------------------------------------------------------------------
def from_spec(spec: dict) -> dict:
    data = dict(spec)
    if data.pop("answer_is_not_possible", False):
        data["not_possible_sha256"] = digest(NOT_POSSIBLE)
    return data


def generate(data: dict, run) -> dict:
    """The criteria are the spec's; the reference's answer must meet them whatever a walk
    chooses among tied actions (so that no convention decides the reference's grade)."""
    from autograder import kinds
    from autograder.grading import checked_answer

    result = checked_answer(kinds.get(data["kind"]), run(payload(data)))
    passed, message = evaluate(data, result)
    if not passed:
        raise ValueError(f"the reference's answer does not pass: {message}")
    if "learning" not in data and isinstance(result["answer"], list):
        found, risky = walks_of(data, dict(zip(data["fields"], result["answer"])))
        if not every_walk_meets(data, found, risky):
            state, actions = found.ties[0]
            raise ValueError(
                f"the reference's answer leaves a tie that decides the outcome (at "
                f"{show_state(state)}: {', '.join(actions)}): choose an answer off ties"
            )
    return data
