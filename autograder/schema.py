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
    stack, count = [document], 0
    while stack:
        value = stack.pop()
        count += 1
        if count > limit:
            return False
        if isinstance(value, dict):
            stack.extend(value.values())
        elif isinstance(value, list):
            stack.extend(value)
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
        _check(document, schema, schema, "")
    except SchemaViolation as violation:
        raise GraderError(violation.message, path, violation.field or "(top level)") from None


def is_valid(document, schema_name: str, library: bool = True) -> bool:
    try:
        validate(document, schema_name, library=library)
    except GraderError:
        return False
    return True


def problem(document, schema: dict) -> str | None:
    """Where and how ``document`` breaks ``schema`` (a schema given as a dict), or None."""
    if not _small(document):  # by the document alone: a verdict never depends on what ran before
        key = json.dumps(schema, sort_keys=True)
        if _accepted(document, key, schema, published=False):
            return None
    try:
        _check(document, schema, schema, "")
    except SchemaViolation as violation:
        return f"{violation.field or '(top level)'}: {violation.message}"
    except RecursionError:
        return "(top level): nested too deeply"
    return None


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
            failures, matched = [], 0
            for option in schema[keyword]:
                if not _may_match(value, option):
                    failures.append(SchemaViolation(field, "another type"))
                    continue
                try:
                    _check(value, option, root, field)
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
                hint = schema.get("description", "none of the allowed forms matches")
                raise SchemaViolation(field, f"{_describe(value)}: {hint}")
            if keyword == "oneOf" and matched > 1:
                raise SchemaViolation(field, "matches more than one of the allowed forms")
