"""Validation of test-case files against the published JSON Schemas.

The schemas in ``test_cases/schema/`` are ordinary JSON Schema (draft 2020-12), the
contract instructors write against. This module checks a document against them with a
small validator for the subset of keywords those schemas use, so that grading needs no
extra dependency and stays fast; the framework's tests check the schemas themselves and
this validator's verdicts against the ``jsonschema`` library.

Supported keywords: ``type``, ``properties``, ``required``, ``additionalProperties``,
``items``, ``prefixItems``, ``minItems``, ``maxItems``, ``enum``, ``const``,
``minimum``, ``maximum``, ``exclusiveMinimum``, ``minLength``, ``maxLength``, ``anyOf``,
``oneOf``, ``propertyNames``, ``$ref`` (within a file and to a sibling file). Others are
ignored. A number must be finite (JSON has no NaN; Python's reader accepts it).

The same validator checks the worker's answers against the answer schemas of the kinds
(:func:`problem`), which are Python dicts beside each kind's code.

The verdict comes first from ``jsonschema-rs`` when it is installed (a compiled
validator, 40 to 170 times faster on our documents; docs/design-notes.md, item 63): a
document it accepts is valid. Only a document it refuses (or cannot read) goes through
the validator below, which gives the verdict and the message naming the field, so the
messages are ours whatever the library says. Where the library is missing, the validator
below does all the work, as slowly as before.
"""

from __future__ import annotations

import functools
import json
import math
import os
import threading

from autograder.errors import GraderError
from autograder.paths import SCHEMA_DIR

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing
if TYPE_CHECKING:
    from typing import Any

_cache: dict[str, dict] = {}
_compiled: dict[str, Any] = {}  # a schema's name, or an answer schema's JSON -> validator
_library: list = []  # [the jsonschema_rs module, its registry of our schemas] once loaded
_loading = threading.Lock()  # one thread loads the library, another waits for it

_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    # As in JSON Schema, 2.0 is an integer.
    "integer": lambda v: (
        (isinstance(v, int) and not isinstance(v, bool))
        or (isinstance(v, float) and v.is_integer())
    ),
    "number": lambda v: (
        isinstance(v, int) and not isinstance(v, bool) or isinstance(v, float) and math.isfinite(v)
    ),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
}


def load_schema(name: str) -> dict:
    """The schema ``test_cases/schema/<name>.json``, read once."""
    if name not in _cache:
        path = os.path.join(SCHEMA_DIR, name if name.endswith(".json") else f"{name}.json")
        try:
            with open(path, encoding="utf-8") as handle:
                _cache[name] = json.load(handle)
        except FileNotFoundError:
            raise GraderError(f"no schema file {name}", path) from None
    return _cache[name]


class SchemaViolation(Exception):
    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


def _rs():
    """``(jsonschema_rs, registry of the published schemas)``, or None without the library."""
    if not _library:
        with _loading:
            if not _library:
                _library.append(_load_library())
    return _library[0]


def _load_library():
    try:
        import jsonschema_rs
    except ImportError:  # pragma: no cover - the library is a dependency
        return None
    names = sorted(name for name in os.listdir(SCHEMA_DIR) if name.endswith(".json"))
    resources = [(name, load_schema(name[:-5])) for name in names]
    return jsonschema_rs, jsonschema_rs.Registry(resources)


def prepare(background: bool = False) -> None:
    """Load the compiled validator now; ``background``: in a thread of its own, which the
    grader's first use of the library waits for (a grade starts it while its worker
    boots and answers: the import, 20 ms with email, socket, datetime and typing, then
    costs the grade no time on a machine with a core to spare; design note 93)."""
    if not background:
        _rs()
    elif not _library:
        # Not a daemon: an interpreter that ends while a daemon thread imports the
        # library (a grade that fails at once) aborts (SIGABRT); exit waits for it.
        threading.Thread(target=_prepare_quietly).start()


def _prepare_quietly() -> None:
    try:
        _rs()
    except Exception:  # pragma: no cover - the grader's own use of it will say what failed
        pass


# Below this many items (values, lists and objects) our validator checks a document in
# well under a millisecond, while loading the compiled one costs a grader about 20 ms
# (the library imports email, socket, datetime, decimal): a grade of a few small answers
# never loads it. The verdict is ours either way (see the module's docstring).
SMALL_DOCUMENT = 300


def _small(document, limit: int = SMALL_DOCUMENT) -> bool:
    """Whether ``document`` holds at most ``limit`` items (stops counting past it)."""
    if not isinstance(document, (dict, list)):
        return True
    stack, count = [document], 1
    while stack:
        value = stack.pop()
        items = value.values() if isinstance(value, dict) else value
        count += len(items)
        if count > limit:
            return False
        stack += [item for item in items if isinstance(item, (dict, list))]
    return True


def _accepted(document, key: str, schema: dict, published: bool) -> bool:
    """True when the compiled validator of ``schema`` accepts ``document``; False when it
    refuses it, is not installed or fails (our validator then decides)."""
    validator: Any = _compiled.get(key)
    if validator is None:
        library = _rs()
        if library is None:
            return False
        module, registry = library
        try:
            if published:
                validator = module.validator_for(schema, registry=registry)
            else:
                validator = module.validator_for(schema)
        except Exception:  # a schema the library cannot compile: ours decides
            validator = False
        _compiled[key] = validator
    if validator is False:
        return False
    try:
        return validator.is_valid(document)
    except Exception:  # a value it cannot read (a subclass of str, a tuple): ours decides
        return False


def validate(document, schema_name: str, path: str | None = None, library: bool = True) -> None:
    """Raise :class:`GraderError` naming ``path`` and the field when ``document`` is invalid
    (``library=False``: our validator alone, for the tests that compare the two)."""
    schema = load_schema(schema_name)
    if library and _accepted(document, schema_name, schema, published=True):
        return
    try:
        _compiled_check(schema_name, schema)(document, "")
    except SchemaViolation as violation:
        raise GraderError(violation.message, path, violation.field or "(top level)") from None
    except RecursionError:
        raise GraderError("nested too deeply", path, "(top level)") from None


# Bounds the published schemas leave open (a bound added to a schema file would change
# the schemas' digest, and so drop every record of the manifest): far above any real
# test, and small enough for a float and for a timer.
MAX_POINTS = 1000
MAX_TIMEOUT_S = 3600


def bounded(value, path: str | None, field: str, high: float, above_zero: bool = False):
    """``value`` as a float when it is a number from 0 (above 0 with ``above_zero``) to
    ``high``; else a GraderError naming ``path`` and ``field``."""
    low = "above 0" if above_zero else "from 0"
    if not _TYPES["number"](value) or not (0 < value if above_zero else 0 <= value):
        raise GraderError(f"{_describe(value)}: must be a number {low} to {high}", path, field)
    if value > high:
        raise GraderError(f"{_describe(value)} is above the maximum {high}", path, field)
    return float(value)


def is_valid(document, schema_name: str, library: bool = True) -> bool:
    try:
        validate(document, schema_name, library=library)
    except GraderError:
        return False
    return True


def problem(document, schema: dict, key: str | None = None) -> str | None:
    """Where and how ``document`` breaks ``schema`` (a schema given as a dict), or None;
    ``key``: the schema's JSON with sorted keys (:func:`schema_key`), when known."""
    if key is None:
        key = schema_key(schema)
    if not _small(document):  # by the document alone: a verdict never depends on what ran before
        if _accepted(document, key, schema, published=False):
            return None
    try:
        _compiled_check(key, schema)(document, "")
    except SchemaViolation as violation:
        return f"{violation.field or '(top level)'}: {violation.message}"
    except RecursionError:
        return "(top level): nested too deeply"
    return None


def schema_key(schema: dict) -> str:
    """What names ``schema`` (a dict) among the compiled validators."""
    return json.dumps(schema, sort_keys=True)


def _resolve(ref: str, root: dict) -> tuple[dict, dict]:
    file_part, _, pointer = ref.partition("#")
    if file_part:
        root = load_schema(file_part)
    node = root
    for part in filter(None, pointer.split("/")):
        node = node[part]
    return node, root


def _describe(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _join(field: str, key) -> str:
    if isinstance(key, int):
        return f"{field}[{key}]"
    return f"{field}.{key}" if field else str(key)


def _may_match(value, schema: dict) -> bool:
    """False when ``schema``'s own type excludes ``value`` (a quick test before trying one
    of several forms)."""
    expected = schema.get("type")
    if expected is None:
        return True
    names = expected if isinstance(expected, list) else (expected,)
    return any(_TYPES[name](value) for name in names)


def _check(value, schema: dict, root: dict, field: str) -> None:
    if "$ref" in schema:
        target, target_root = _resolve(schema["$ref"], root)
        _check(value, target, target_root, field)
    expected = schema.get("type")
    if expected is not None:
        names = expected if isinstance(expected, list) else [expected]
        if not any(_TYPES[name](value) for name in names):
            raise SchemaViolation(field, f"expected {' or '.join(names)}, found {_describe(value)}")
    if "const" in schema and value != schema["const"]:
        raise SchemaViolation(
            field, f"must be {_describe(schema['const'])}, not {_describe(value)}"
        )
    if "enum" in schema and value not in schema["enum"]:
        choices = ", ".join(_describe(choice) for choice in schema["enum"])
        raise SchemaViolation(field, f"{_describe(value)} is not one of {choices}")
    if _TYPES["number"](value):
        if "minimum" in schema and value < schema["minimum"]:
            raise SchemaViolation(field, f"{value} is below the minimum {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            raise SchemaViolation(field, f"{value} is above the maximum {schema['maximum']}")
        if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:
            raise SchemaViolation(field, f"{value} must be above {schema['exclusiveMinimum']}")
    if isinstance(value, str) and len(value) < schema.get("minLength", 0):
        raise SchemaViolation(field, "must not be empty")
    if isinstance(value, str) and len(value) > schema.get("maxLength", len(value)):
        raise SchemaViolation(field, f"is longer than {schema['maxLength']} characters")
    if isinstance(value, dict):
        for key in schema.get("required", ()):
            if key not in value:
                raise SchemaViolation(_join(field, key), "is required but missing")
        key_schema = schema.get("propertyNames")
        if key_schema is not None:
            for key in value:
                _check(key, key_schema, root, _join(field, "(a key)"))
        properties = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for key, item in value.items():
            if key in properties:
                _check(item, properties[key], root, _join(field, key))
            elif extra is False:
                known = ", ".join(sorted(properties))
                raise SchemaViolation(_join(field, key), f"unknown field (known: {known})")
            elif isinstance(extra, dict):
                _check(item, extra, root, _join(field, key))
    if isinstance(value, list):
        if len(value) < schema.get("minItems", 0):
            raise SchemaViolation(field, f"needs at least {schema['minItems']} items")
        if "maxItems" in schema and len(value) > schema["maxItems"]:
            raise SchemaViolation(field, f"takes at most {schema['maxItems']} items")
        prefix = schema.get("prefixItems", [])
        for index, item in enumerate(value):
            if index < len(prefix):
                _check(item, prefix[index], root, _join(field, index))
            elif "items" in schema:
                if schema["items"] is False:
                    raise SchemaViolation(field, f"takes at most {len(prefix)} items")
                _check(item, schema["items"], root, _join(field, index))
    for keyword in ("anyOf", "oneOf"):
        if keyword in schema:
            forms = [
                (functools.partial(_may_match, schema=option), _interpreted(option, root))
                for option in schema[keyword]
            ]
            hint = schema.get("description", "none of the allowed forms matches")
            _choose(value, field, keyword, forms, hint)


def _choose(value, field: str, keyword: str, forms, hint: str) -> None:
    """``anyOf`` or ``oneOf`` of ``forms``, pairs ``(may_match(value), check(value,
    field))``: how many forms match, else the deepest failure."""
    failures, matched = [], 0
    for may_match, check in forms:
        if not may_match(value):
            failures.append(SchemaViolation(field, "another type"))
            continue
        try:
            check(value, field)
        except SchemaViolation as violation:
            failures.append(violation)
            continue
        matched += 1
        if keyword == "anyOf":
            break  # one form is enough
    if matched == 0:
        # The deepest failure usually names the real mistake.
        deepest = max(failures, key=lambda v: len(v.field))
        if deepest.field != field:
            raise deepest
        raise SchemaViolation(field, f"{_describe(value)}: {hint}")
    if keyword == "oneOf" and matched > 1:
        raise SchemaViolation(field, "matches more than one of the allowed forms")


# -- our validator, compiled ------------------------------------------------------------
# ``_check`` reads a schema as it walks a document: at every value it looks up each
# keyword it knows, so refusing a 15,000-item answer took about 40 ms. ``_compile`` reads
# each node of a schema once into a function ``(value, field)`` that makes only that
# node's checks, in ``_check``'s order and with its messages; the first violation raises,
# as there. A node it cannot read ahead (a boolean schema, an unknown type name) is left
# to ``_check``. The tests hold the two to the same verdict and message.
_ours: dict[str, Any] = {}  # a schema's name, or an answer schema's JSON -> its function

# The type tests of ``_TYPES`` that are one isinstance, as a bound C method (no frame).
_CLASS_OF: dict[str, type] = {"object": dict, "array": list, "string": str, "null": type(None)}


def _compiled_check(key: str, schema: dict):
    """The compiled ``_check`` of the root ``schema``, made once per ``key``."""
    found = _ours.get(key)
    if found is None:
        found = _ours[key] = _compile(schema, schema, {})
    return found


def _compile(schema, root: dict, memo: dict):
    """The function that does what ``_check(value, schema, root, field)`` does; ``memo``
    holds the nodes compiled so far (a node may be reached twice, or from itself)."""
    key = (id(schema), id(root))
    if key not in memo:
        made: list = []
        memo[key] = lambda value, field: made[0](value, field)  # while it is compiled
        try:
            check = _compile_node(schema, root, memo)
        except Exception:  # a node ours cannot read ahead: _check reads it as it goes
            check = _interpreted(schema, root)
        made.append(check)
        memo[key] = check
    return memo[key]


def _interpreted(schema, root: dict):
    def check(value, field):
        _check(value, schema, root, field)

    return check


def _type_test(names: list):
    """``_TYPES``' test of ``names``, one function."""
    tests = [_CLASS_OF[n].__instancecheck__ if n in _CLASS_OF else _TYPES[n] for n in names]
    if len(tests) == 1:
        return tests[0]
    return lambda value: any(test(value) for test in tests)


# The steps of a node, in _check's order, and the one that may take the type test in.
_ORDER = ("$ref", "type", "const", "enum", "bounds", "length", "object", "array")
_TYPED = {"object": "object", "array": "array", "string": "length"}


def _compile_node(schema: dict, root: dict, memo: dict):
    if not isinstance(schema, dict):
        raise TypeError("a boolean schema")
    present = [word for word in _ORDER if _has(schema, word)]
    expected = schema.get("type")
    names: list = []
    if "type" in present:
        names = expected if isinstance(expected, list) else [expected]
    test = _type_test(names) if names else None
    typed = None  # the type's name, when the step after its test is the one of its type
    if len(names) == 1 and names[0] in _TYPED:
        at = present.index("type")
        if present[at + 1 : at + 2] == [_TYPED[names[0]]]:
            typed = names[0]
            present.remove("type")
    steps = []
    for word in present:
        if word == "$ref":
            steps.append(_ref_step(schema["$ref"], root, memo))
        elif word == "type":
            steps.append(_type_step(test, " or ".join(names)))
        elif word == "const":
            steps.append(_const_step(schema["const"]))
        elif word == "enum":
            steps.append(_enum_step(schema["enum"]))
        elif word == "bounds":
            steps.append(_bounds_step(schema))
        elif word == "length":
            steps.append(_length_step(schema, typed))
        elif word == "object":
            steps.append(_object_step(schema, root, memo, typed))
        else:
            steps.append(_array_step(schema, root, memo, typed))
    for keyword in ("anyOf", "oneOf"):
        if keyword in schema:
            steps.append(_choice_step(keyword, schema, root, memo))
    return _in_turn(steps)


def _has(schema: dict, word: str) -> bool:
    """Whether ``schema`` has the checks of the step ``word`` (see ``_check``)."""
    if word == "type":
        return schema.get("type") is not None
    if word == "bounds":
        return any(w in schema for w in ("minimum", "maximum", "exclusiveMinimum"))
    if word == "length":
        return "minLength" in schema or "maxLength" in schema
    if word == "object":
        extra = schema.get("additionalProperties", True)
        return bool(
            schema.get("required", ())
            or schema.get("propertyNames") is not None
            or schema.get("properties", {})
            or extra is False
            or isinstance(extra, dict)
        )
    if word == "array":
        return any(w in schema for w in ("minItems", "maxItems", "prefixItems", "items"))
    return word in schema


def _in_turn(steps: list):
    if not steps:
        return lambda value, field: None
    if len(steps) == 1:
        return steps[0]
    if len(steps) == 2:
        first, second = steps

        def both(value, field):
            first(value, field)
            second(value, field)

        return both

    def every(value, field):
        for step in steps:
            step(value, field)

    return every


def _type_step(test, wanted: str):
    def check(value, field):
        if not test(value):
            raise SchemaViolation(field, f"expected {wanted}, found {_describe(value)}")

    return check


def _ref_step(ref: str, root: dict, memo: dict):
    target: list = []  # resolved when first used, as _check resolves it

    def check(value, field):
        if not target:
            node, node_root = _resolve(ref, root)
            target.append(_compile(node, node_root, memo))
        target[0](value, field)

    return check


def _const_step(const):
    def check(value, field):
        if value != const:
            raise SchemaViolation(field, f"must be {_describe(const)}, not {_describe(value)}")

    return check


def _enum_step(choices):
    def check(value, field):
        if value not in choices:
            listed = ", ".join(_describe(choice) for choice in choices)
            raise SchemaViolation(field, f"{_describe(value)} is not one of {listed}")

    return check


def _bounds_step(schema: dict):
    is_number = _TYPES["number"]
    low, high = schema.get("minimum"), schema.get("maximum")
    above = schema.get("exclusiveMinimum")
    has_low, has_high = "minimum" in schema, "maximum" in schema
    has_above = "exclusiveMinimum" in schema

    def check(value, field):
        if is_number(value):
            if has_low and value < low:
                raise SchemaViolation(field, f"{value} is below the minimum {low}")
            if has_high and value > high:
                raise SchemaViolation(field, f"{value} is above the maximum {high}")
            if has_above and value <= above:
                raise SchemaViolation(field, f"{value} must be above {above}")

    return check


def _length_step(schema: dict, typed):
    shortest = schema.get("minLength", 0)
    has_longest = "maxLength" in schema
    longest = schema.get("maxLength")

    def check(value, field):
        if not isinstance(value, str):
            if typed is not None:
                raise SchemaViolation(field, f"expected {typed}, found {_describe(value)}")
            return
        if len(value) < shortest:
            raise SchemaViolation(field, "must not be empty")
        if has_longest and len(value) > longest:
            raise SchemaViolation(field, f"is longer than {longest} characters")

    return check


def _object_step(schema: dict, root: dict, memo: dict, typed):
    required = schema.get("required", ())
    key_schema = schema.get("propertyNames")
    key_check = _compile(key_schema, root, memo) if key_schema is not None else None
    properties = schema.get("properties", {})
    checks = {name: _compile(node, root, memo) for name, node in properties.items()}
    extra = schema.get("additionalProperties", True)
    extra_check = _compile(extra, root, memo) if isinstance(extra, dict) else None
    closed = extra is False
    known = ", ".join(sorted(properties))

    def check(value, field):
        if not isinstance(value, dict):
            if typed is not None:
                raise SchemaViolation(field, f"expected {typed}, found {_describe(value)}")
            return
        for name in required:
            if name not in value:
                raise SchemaViolation(_join(field, name), "is required but missing")
        if key_check is not None:
            where = _join(field, "(a key)")
            for name in value:
                key_check(name, where)
        for name, item in value.items():
            if name in checks:
                checks[name](item, _join(field, name))
            elif closed:
                raise SchemaViolation(_join(field, name), f"unknown field (known: {known})")
            elif extra_check is not None:
                extra_check(item, _join(field, name))

    return check


def _array_step(schema: dict, root: dict, memo: dict, typed):
    shortest = schema.get("minItems", 0)
    has_longest = "maxItems" in schema
    longest = schema.get("maxItems")
    prefix = [_compile(node, root, memo) for node in schema.get("prefixItems", [])]
    rest = schema.get("items")
    closed = "items" in schema and rest is False
    rest_check = _compile(rest, root, memo) if "items" in schema and rest is not False else None

    def check(value, field):
        if not isinstance(value, list):
            if typed is not None:
                raise SchemaViolation(field, f"expected {typed}, found {_describe(value)}")
            return
        if len(value) < shortest:
            raise SchemaViolation(field, f"needs at least {schema['minItems']} items")
        if has_longest and len(value) > longest:
            raise SchemaViolation(field, f"takes at most {longest} items")
        for index, (item_check, item) in enumerate(zip(prefix, value)):
            item_check(item, f"{field}[{index}]")
        if len(value) > len(prefix):
            if closed:
                raise SchemaViolation(field, f"takes at most {len(prefix)} items")
            if rest_check is not None:
                for index in range(len(prefix), len(value)):
                    rest_check(value[index], f"{field}[{index}]")

    return check


def _choice_step(keyword: str, schema: dict, root: dict, memo: dict):
    options = []
    for option in schema[keyword]:
        expected = option.get("type")  # what _may_match reads of the option
        names = expected if isinstance(expected, list) else [expected]
        test = _type_test(names) if expected is not None else _anything
        options.append((test, _compile(option, root, memo)))
    hint = schema.get("description", "none of the allowed forms matches")

    def judged(value, field):
        _choose(value, field, keyword, options, hint)

    if keyword == "oneOf":
        return judged

    def any_of(value, field):
        # The first form of the value's type usually matches; the failures are only
        # collected (all of them, again, as _check does) when it does not.
        for test, option_check in options:
            if test(value):
                try:
                    option_check(value, field)
                except SchemaViolation:
                    break
                return
        judged(value, field)

    return any_of


def _anything(value) -> bool:
    return True
