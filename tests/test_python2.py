"""Python 2 files: each common idiom is named in one sentence with its fix (issue 16)."""

from __future__ import annotations

import pytest

from environments.python2 import hint, hint_for

from .edited import reference_with

OPENING = "this file is written for Python 2: "
MAYBE = "if this file was written for Python 2: "  # a Python 3 file can do this too

# (source, what the sentence must say): each fails under Python 3 as it would in a file.
IDIOMS = [
    ("print 'x'\n", "print is a function in Python 3, write print(...)"),
    ("import sys\nprint >>sys.stderr, 'x'\n", "print is a function"),
    ("exec 'x = 1'\n", "exec is a function"),
    ("try:\n    pass\nexcept ValueError, e:\n    pass\n", "'except SomeError as error:'"),
    ("raise ValueError, 'bad'\n", "'raise SomeError(\"message\")'"),
    ("x = 0777\n", "0o777"),
    ("if 1 <> 2:\n    pass\n", "!= instead of <>"),
    ("x = `1`\n", "repr(x)"),
    ("for k, v in {}.iteritems():\n    pass\n", "items(), keys() and values()"),
    ("{}.has_key(1)\n", "'k in d'"),
    ("{1: 2}.keys()[0]\n", "list(d.keys())[0]"),
    ("d = {1: 2}.keys()\nd.sort()\n", "sorted(d.keys())"),
    ("map(abs, [1])[0]\n", "wrap them in list(...)"),
    ("len(filter(None, [1]))\n", "wrap them in list(...)"),
    ("for i in xrange(3):\n    pass\n", "xrange is range"),
    ("raw_input()\n", "raw_input is input"),
    ("isinstance('a', basestring)\n", "str in Python 3"),
    ("long(3)\n", "long is int"),
    ("reduce(max, [1, 2])\n", "from functools import reduce"),
    ("sorted([2, 1], cmp=lambda a, b: a - b)\n", "Python 3 has no cmp"),
    ("best = None\nif 0.5 > best:\n    pass\n", "test 'x is None' first"),
    ("best = None\nif best < 0.5:\n    pass\n", "test 'x is None' first"),
]


def _error_of(source: str) -> BaseException:
    try:
        exec(compile(source, "agent.py", "exec"), {})
    except Exception as error:
        return error
    raise AssertionError(f"{source!r} ran under Python 3")


@pytest.mark.parametrize("source, says", IDIOMS)
def test_a_python2_idiom_gets_one_sentence_with_the_fix(source, says):
    error = _error_of(source)
    sentence = hint_for(error)
    assert sentence is not None, f"{type(error).__name__}: {error}"
    assert sentence.startswith(MAYBE if "None" in says else OPENING) and says in sentence
    assert "\n" not in sentence
    # The grader sees the worker's text, not the exception: the same sentence from it.
    if isinstance(error, SyntaxError):
        text = f"student/agent.py, line {error.lineno}: SyntaxError: {error.msg}: {error.text}"
    else:
        text = f"{type(error).__name__}: {error} (while calling update)"
    assert hint(text) == sentence


@pytest.mark.parametrize(
    "source",
    [
        "class A(:\n    pass\n",  # a syntax error of any Python
        "undefined_name\n",
        "(1, 2) < 3\n",
        "{}.missing_method()\n",
        "x = 'a' + 1\n",
    ],
)
def test_errors_that_are_not_python2_get_no_such_sentence(source):
    assert hint_for(_error_of(source)) is None


def _classic_file(folder, name: str, marker: str, added: str) -> str:
    """The reference with ``added`` (Python 2) lines after the first ``marker``."""
    return reference_with(folder, name, marker, marker + added)


UPDATE = "    def update(self, state, action, nextState, reward):\n"


@pytest.mark.parametrize(
    "question, name, marker, added, says",
    [
        (
            "q1",
            "valueIterationAgents.py",
            "    def runValueIteration(self):\n",
            "        print 'sweeping'\n",
            "print is a function in Python 3, write print(...)",
        ),
        (
            "q6",
            "qlearningAgents.py",
            UPDATE,
            "        for key, value in self.qvalues.iteritems():\n            pass\n",
            "are items(), keys() and values() in Python 3",
        ),
        (
            "q1",
            "valueIterationAgents.py",
            "    def runValueIteration(self):\n",
            "        best = None\n        if 0.5 > best:\n            pass\n",
            "test 'x is None' first",
        ),
    ],
)
def test_the_grader_names_the_python2_idiom(cli, tmp_path, question, name, marker, added, says):
    import json

    folder = _classic_file(tmp_path / "classic", name, marker, added)
    result = cli("--student-dir", folder, "-q", question, "--json", "-")
    report = json.loads(result.stdout)
    messages = [t["message"] for q in report["questions"] for t in q["tests"]]
    opening = MAYBE if "None" in says else OPENING
    assert messages and all(f"hint: {opening}" in m and says in m for m in messages)


def test_the_gridworld_runner_names_the_python2_idiom(cli, tmp_path):
    folder = _classic_file(
        tmp_path / "classic",
        "valueIterationAgents.py",
        "    def runValueIteration(self):\n",
        "        print 'sweeping'\n",
    )
    result = cli("-a", "value", "--agent-dir", folder, module="environments.gridworld")
    assert result.returncode == 1
    assert f"gridworld: {OPENING}print is a function" in result.stderr
