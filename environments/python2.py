"""Python 2 idioms in agent files: the error they cause in Python 3, told in one sentence.

Solved files from the classic project's early years were written for Python 2. Run by
Python 3 they stop with a bare ``SyntaxError`` (``print 'x'``), ``AttributeError``
(``counts.iteritems()``) or ``TypeError`` (``None < 0.5``). :func:`hint` recognises such an
error from its text and says what to change; the grader and the runners add that sentence
to the error they report. An error a Python 3 file can make as well (comparing None, which
a missing return gives, with a number) gets a sentence that says "if".
"""

from __future__ import annotations

import re

_OPENING = "this file is written for Python 2: "
# An error that a Python 3 file makes too (a missing return gives None) is not blamed on
# Python 2 outright: its sentence opens with _MAYBE instead.
_MAYBE = "\0"

# (pattern, the sentence, whether only a file that does not parse can mean it). Patterns
# are searched in "ExceptionName: message" and, for a syntax error, the offending line.
_IDIOMS = (
    (
        r"Missing parentheses in call to 'print'|"
        r"unsupported operand type\(s\) for >>: 'builtin_function_or_method'",
        "print is a function in Python 3, write print(...)",
        False,
    ),
    (
        r"Missing parentheses in call to 'exec'",
        "exec is a function in Python 3, write exec(...)",
        True,
    ),
    (
        r"multiple exception types must be parenthesized|except\s+[\w.]+\s*,\s*\w+\s*:",
        "write 'except SomeError as error:' instead of 'except SomeError, error:'",
        True,
    ),
    (
        r"raise\s+[\w.]+\s*,",
        "write 'raise SomeError(\"message\")' instead of 'raise SomeError, \"message\"'",
        True,
    ),
    (
        r"leading zeros in decimal integer literals",
        "an octal number is written 0o777 in Python 3, not 0777",
        True,
    ),
    (r"<>", "write != instead of <>", True),
    (r"`", "write repr(x) instead of `x`", True),
    (
        r"has no attribute 'iter(items|keys|values)'",
        "dict.iteritems(), iterkeys() and itervalues() are items(), keys() and values() "
        "in Python 3",
        False,
    ),
    (r"has no attribute 'has_key'", "d.has_key(k) is written 'k in d' in Python 3", False),
    (
        r"'dict_(keys|values|items)' object (is not subscriptable|has no attribute 'sort')",
        "keys(), values() and items() are views in Python 3: write list(d.keys())[0] or "
        "sorted(d.keys())",
        False,
    ),
    (
        r"'(map|filter|zip)' object is not subscriptable|"
        r"object of type '(map|filter|zip)' has no len\(\)",
        "map(), filter() and zip() give iterators in Python 3: wrap them in list(...)",
        False,
    ),
    (r"name 'xrange' is not defined", "xrange is range in Python 3", False),
    (r"name 'raw_input' is not defined", "raw_input is input in Python 3", False),
    (
        r"name '(unicode|basestring)' is not defined",
        "unicode and basestring are str in Python 3",
        False,
    ),
    (r"name 'long' is not defined", "long is int in Python 3", False),
    (
        r"name 'reduce' is not defined",
        "reduce moved to functools: from functools import reduce",
        False,
    ),
    (
        r"name 'cmp' is not defined|keyword argument 'cmp'|'cmp' is an invalid keyword argument",
        "Python 3 has no cmp: sort with key=... (or functools.cmp_to_key)",
        False,
    ),
    (
        r"not supported between instances of 'NoneType' and|"
        r"not supported between instances of '\w+' and 'NoneType'",
        _MAYBE + "comparing None with a number worked in Python 2 (None was below every number) "
        "and fails in Python 3: test 'x is None' first",
        False,
    ),
)
_COMPILED: list = []  # the patterns compiled, at the first hint asked for (not at import)


def _compiled() -> list:
    if not _COMPILED:
        _COMPILED.extend((re.compile(p), sentence, syntax) for p, sentence, syntax in _IDIOMS)
    return _COMPILED


def hint(text: str, line: str = "") -> str | None:
    """The sentence for the Python 2 idiom behind an error, or None.

    ``text`` is the error as reported (``"AttributeError: 'Counter' object has no
    attribute 'iteritems'"``, or a message that contains it, the offending line of a
    syntax error included); ``line`` is that line when it comes apart."""
    syntax_error = "SyntaxError" in text
    where = f"{text}\n{line}"
    for pattern, sentence, syntax in _compiled():
        if (syntax_error or not syntax) and pattern.search(where):
            if sentence.startswith(_MAYBE):
                return "if this file was written for Python 2: " + sentence[1:]
            return _OPENING + sentence
    return None


def hint_for(error: BaseException) -> str | None:
    """:func:`hint` for an exception object (a runner's view of agent code failing)."""
    if isinstance(error, SyntaxError):
        return hint(f"SyntaxError: {error.msg}", error.text or "")
    return hint(f"{type(error).__name__}: {error}")
