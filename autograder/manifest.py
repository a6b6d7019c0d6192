"""Which stored test files are known to be valid: ``<test_dir>/validated.json``.

Validating a test file against its schemas is the instructor's side of the work:
``generate`` validates what it writes and ``verify`` validates every stored file; both
then record the digest of each file they validated. At grading time discovery skips the
schema validation of a file whose digest is recorded and validates every other one (a
file edited by hand since, a file of another folder given with ``-t``), so a malformed
file is still refused naming the file and the field (docs/design-notes.md, item 62).

A digest is SHA-256 of the file's bytes with CRLF read as LF (a checkout on Windows
keeps its manifest), so a record is a property of the content, not of the path: a copy
of the test folder (a Gradescope package, a handout) keeps its records. The manifest
also records a digest of the published schemas; when they change, no record counts.
A manifest that is missing, unreadable or stale costs time, never a wrong verdict.

With each test file's digest the manifest keeps its head (kind, points, time limit):
discovery builds a recorded file's test from it and decodes the file only when the test
runs (design note 104); a record without a head, or with a malformed one, is decoded at
discovery as before.

A record counts for the role its path gives the file: a ``question.json`` is skipped
from validation only as a question, any other file only as a test (a test file copied
over a ``question.json``, or the other way round, is validated as what it now is).
"""

from __future__ import annotations

import json
import os
import sys

from autograder.paths import SCHEMA_DIR

NAME = "validated.json"
FORMAT = "rlgrade.validated/1"
QUESTION_FILE = "question.json"
QUESTION = "question"  # what known() gives for a digest recorded as a question file

_schemas_digest: str | None = None


# Bytes hashed by the interpreter's own SHA-256 before hashlib takes over (design note 91).
BUILTIN_BYTES = 512 << 10
_hashed = [0]


def sha256(data: bytes = b""):
    """A SHA-256 object. Importing hashlib loads OpenSSL (about 3.5 ms, before a grade's
    worker can start); the interpreter's own SHA-256 needs no import but is six times
    slower, so it hashes the first ``BUILTIN_BYTES`` of a run, and hashlib, once
    imported, the rest (a grade of one question hashes a few test files; every
    question's, megabytes)."""
    _hashed[0] += len(data)
    if _hashed[0] <= BUILTIN_BYTES and "_hashlib" not in sys.modules:
        builtin = _builtin_sha256()
        if builtin is not None:
            return builtin(data)
    import hashlib

    return hashlib.sha256(data)


def _builtin_sha256():
    try:
        from _sha2 import sha256  # type: ignore[import-not-found]  # Python 3.12 and later
    except ImportError:
        try:
            from _sha256 import sha256  # type: ignore[import-not-found]  # 3.10, 3.11
        except ImportError:  # built without its own hashes: hashlib alone
            return None
    return sha256


def digest(raw: bytes) -> str:
    return sha256(raw.replace(b"\r\n", b"\n")).hexdigest()


def schemas_digest() -> str:
    """One digest of every published schema (names and contents)."""
    global _schemas_digest
    if _schemas_digest is None:
        combined = sha256()
        for name in sorted(os.listdir(SCHEMA_DIR)):
            if name.endswith(".json"):
                with open(os.path.join(SCHEMA_DIR, name), "rb") as handle:
                    combined.update(name.encode() + b"\0" + digest(handle.read()).encode())
        _schemas_digest = combined.hexdigest()
    return _schemas_digest


def _document(test_dir: str) -> dict:
    """The manifest, when it is one made against today's schemas; else empty."""
    try:
        with open(os.path.join(test_dir, NAME), "rb") as handle:
            data = json.loads(handle.read().decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    if not isinstance(data, dict) or data.get("schema") != FORMAT:
        return {}
    if data.get("schemas") != schemas_digest() or not isinstance(data.get("files"), dict):
        return {}
    return data


def _read(test_dir: str) -> dict[str, str]:
    """The manifest's records ``{relative path: digest}``; empty when it is missing,
    malformed or made against other schemas."""
    return _files(_document(test_dir))


def _files(document: dict) -> dict[str, str]:
    files = document.get("files", {})
    return {path: value for path, value in files.items() if isinstance(value, str)}


def head_of(document) -> dict | None:
    """What discovery needs of a test file before its test runs (``kind``, ``points``,
    ``timeout_s``, as the file has them), or None for a file that is not a test."""
    if not isinstance(document, dict) or not isinstance(document.get("kind"), str):
        return None
    return {
        "kind": document["kind"],
        "points": document.get("points", 1.0),
        "timeout_s": document.get("timeout_s"),
    }


def _good_head(head) -> bool:
    """Whether ``head`` is one :func:`head_of` could have made: exactly its three keys, a
    kind the framework has, points and a limit that are finite numbers (a limit above
    zero, or none), both within the bounds of :mod:`autograder.schema`. A head that is
    not is no head (the file is decoded at discovery)."""
    if not isinstance(head, dict) or set(head) != {"kind", "points", "timeout_s"}:
        return False
    from autograder.kinds import KINDS  # the registry's names: no kind module loaded
    from autograder.schema import MAX_POINTS, MAX_TIMEOUT_S

    points, limit = head["points"], head["timeout_s"]
    return (
        head["kind"] in KINDS
        and _finite(points)
        and 0 <= points <= MAX_POINTS
        and (limit is None or (_finite(limit) and 0 < limit <= MAX_TIMEOUT_S))
    )


def _finite(value) -> bool:
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and value - value == 0  # not inf or nan
    )


def known(test_dir: str) -> dict[str, dict | str | None]:
    """The digests of the files recorded as valid in ``test_dir``'s manifest: a test
    file's with its head (:func:`head_of`) where the manifest has one that is well formed
    (discovery then decodes the file only when its test runs), else None; a question
    file's with ``QUESTION`` (a digest recorded in both roles counts as a test's)."""
    document = _document(test_dir)
    heads = document.get("heads")
    heads = heads if isinstance(heads, dict) else {}
    found: dict[str, dict | str | None] = {}
    for relative, value in _files(document).items():
        if relative.rsplit("/", 1)[-1] == QUESTION_FILE:
            found.setdefault(value, QUESTION)
        else:
            head = heads.get(value)
            found[value] = head if _good_head(head) else None
    return found


def record(test_dir: str, paths) -> str:
    """Record the files ``paths`` (just validated) in ``test_dir``'s manifest, keeping
    the records of other files that still have the recorded content, with each test
    file's head. The manifest is written only when its text changes. Returns its path."""
    records = {}
    contents = {}
    for relative, value in _read(test_dir).items():
        try:
            with open(os.path.join(test_dir, relative), "rb") as handle:
                raw = handle.read()
        except OSError:
            continue
        if digest(raw) == value:
            records[relative], contents[value] = value, raw
    for path in paths:
        relative = os.path.relpath(path, test_dir).replace(os.sep, "/")
        with open(path, "rb") as handle:
            raw = handle.read()
        records[relative] = digest(raw)
        contents[records[relative]] = raw
    heads = {}
    for value, raw in contents.items():
        try:
            head = head_of(json.loads(raw.decode("utf-8")))
        except (ValueError, RecursionError):
            head = None
        if head is not None:
            heads[value] = head
    from autograder import discovery, jsonfmt

    ordered = dict(sorted(records.items(), key=lambda item: discovery.natural_key(item[0])))
    document = {
        "schema": FORMAT,
        "schemas": schemas_digest(),
        "files": ordered,
        "heads": dict(sorted(heads.items())),
    }
    target = os.path.join(test_dir, NAME)
    text = jsonfmt.dumps(document)
    try:
        with open(target, encoding="utf-8") as handle:
            if handle.read() == text:
                return target
    except (OSError, ValueError):
        pass
    temporary = target + ".tmp"
    with open(temporary, "w", encoding="utf-8", newline="\n") as handle:
        handle.write(text)
    os.replace(temporary, target)
    return target
