"""Comparing an agent's outputs with a test's expectations.

A number passes when ``|actual - expected| <= max(abs, rel * |expected|)`` with the
tolerance stored in the test (default 1e-6 for both). A greedy action passes when it is
in the listed set of acceptable actions. Every expected item must be in the answer: one
that is missing is a mismatch that names the item, never its expected value.
"""

from __future__ import annotations

from autograder.display import describe_output, format_number, show_state
from autograder.protocol import decode_state
from autograder.records import record

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:
    from typing import Any

DEFAULT_TOLERANCE = {"abs": 1e-6, "rel": 1e-6}
MISSING = {"__missing__": True}  # an expected item the answer does not have


def tolerance_of(data: dict) -> tuple[float, float]:
    tolerance = {**DEFAULT_TOLERANCE, **data.get("tolerance", {})}
    return float(tolerance["abs"]), float(tolerance["rel"])


def close(actual, expected: float, tolerance: tuple[float, float]) -> bool:
    if not isinstance(actual, float):
        return False
    absolute, relative = tolerance
    return abs(actual - expected) <= max(absolute, relative * abs(expected))


@record
class Mismatch:
    what: str  # "value", "qvalue", "policy", "weight", "probability", "reward"
    state: Any
    action: Any
    expected: Any
    actual: Any

    def describe(self, hide_expected: bool = False) -> str:
        state = show_state(self.state) if self.what not in ("probability", "reward") else None
        if self.what == "value":
            subject = f"V({state})"
        elif self.what == "weight":
            subject = f"the weight of feature {state}"
        elif self.what in ("probability", "reward"):
            s, a, t = self.state
            letter = "T^" if self.what == "probability" else "R^"
            subject = f"{letter}({show_state(s)}, {a!r}, {show_state(t)})"
        elif self.what == "qvalue":
            subject = f"Q({state}, {self.action!r})"
        else:
            subject = f"the greedy action at {state}"
        if self.actual is MISSING:
            return f"{subject} is missing from your agent's answer"
        actual = describe_output(self.actual)
        if self.what == "policy":
            choices = " or ".join(repr(a) for a in self.expected)
            expected = f"expected {choices}"
        else:
            expected = f"expected {format_number(self.expected)}"
        if hide_expected:
            return f"{subject} is wrong: got {actual}"
        return f"{subject}: {expected}, got {actual}"


def index_outputs(outputs: dict) -> dict:
    """Turn lists of ``[state, value]`` etc. from the worker into lookup tables."""
    return {
        "values": {decode_state(s): v for s, v in outputs.get("values", [])},
        "qvalues": {(decode_state(s), a): q for s, a, q in outputs.get("qvalues", [])},
        "policy": {decode_state(s): a for s, a in outputs.get("policy", [])},
        "weights": {decode_state(f): w for f, w in outputs.get("weights", [])},
        "model": {
            (decode_state(s), a, decode_state(t)): (p, r)
            for s, a, t, p, r in outputs.get("model", [])
        },
    }


ORDER = ("values", "qvalues", "policy", "weights", "model")


def compare_checkpoint(expected: dict, actual: dict, tolerance, order=ORDER) -> list[Mismatch]:
    """Every difference between a checkpoint's expectations and indexed outputs, the
    lists compared in ``order`` (the first difference is the one a report shows)."""
    found: dict[str, list[Mismatch]] = {name: [] for name in ORDER}
    absolute, relative = tolerance
    mismatches = found["values"]
    for entry in expected.get("values", []):  # close(), written out: the hot loop
        key = decode_state(entry["state"])
        got, want = actual["values"].get(key, MISSING), entry["value"]
        if not (isinstance(got, float) and abs(got - want) <= max(absolute, relative * abs(want))):
            mismatches.append(Mismatch("value", key, None, want, got))
    mismatches = found["qvalues"]
    for entry in expected.get("qvalues", []):
        key = (decode_state(entry["state"]), entry["action"])
        got, want = actual["qvalues"].get(key, MISSING), entry["value"]
        if not (isinstance(got, float) and abs(got - want) <= max(absolute, relative * abs(want))):
            mismatches.append(Mismatch("qvalue", key[0], key[1], want, got))
    mismatches = found["policy"]
    for entry in expected.get("policy", []):
        key = decode_state(entry["state"])
        got = actual["policy"].get(key, MISSING)
        if isinstance(got, dict) or got not in entry["actions"]:
            mismatches.append(Mismatch("policy", key, None, entry["actions"], got))
    mismatches = found["weights"]
    for entry in expected.get("weights", []):
        key = decode_state(entry["feature"])
        got = actual["weights"].get(key, 0.0)  # a feature never updated has weight 0
        if not close(got, entry["value"], tolerance):
            mismatches.append(Mismatch("weight", key, None, entry["value"], got))
    mismatches = found["model"]
    for entry in expected.get("model", []):
        key = (decode_state(entry["state"]), entry["action"], decode_state(entry["next"]))
        probability, reward = actual["model"].get(key, (MISSING, MISSING))
        if not close(probability, entry["probability"], tolerance):
            mismatches.append(Mismatch("probability", key, None, entry["probability"], probability))
        if not close(reward, entry["reward"], tolerance):
            mismatches.append(Mismatch("reward", key, None, entry["reward"], reward))
    return [mismatch for name in order for mismatch in found[name]]


def summarize(mismatches: list[Mismatch], label: str, hide_expected=False) -> str:
    """One paragraph: the first wrong number, where, and how many others."""
    first = mismatches[0].describe(hide_expected)
    more = len(mismatches) - 1
    text = f"{label}: {first}"
    if more:
        text += f" (and {more} more difference{'s' if more > 1 else ''})"
    return text
