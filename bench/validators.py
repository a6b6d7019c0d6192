"""Our schema validator against jsonschema-rs and jsonschema, on our own documents: every
stored test file (against test.json and its kind's schema) and every answer the reference
gives in a full grade (against its kind's answer schema). Run: python bench/validators.py"""

import glob
import json
import os
import time

from _timing import ROOT

from autograder import schema


def answers():
    """Every (answer, answer schema) pair of a full grade of the reference."""
    from autograder import cli, grading

    seen = []
    original = schema.problem

    def recording(document, answer_schema, key=None):
        seen.append((document, answer_schema))
        return original(document, answer_schema, key)

    grading.schema.problem = recording
    try:
        with open(os.devnull, "w", encoding="utf-8") as quiet:
            import contextlib

            with contextlib.redirect_stdout(quiet):
                cli.main(["--student-dir", os.path.join(ROOT, "reference"), "--no-pictures"])
    finally:
        grading.schema.problem = original
    return seen


def walked(document, root: dict) -> bool:
    """Our validator's verdict read as it walks (``schema._check``, the definition that
    the compiled one follows; design note 99)."""
    try:
        schema._check(document, root, root, "")
    except schema.SchemaViolation:
        return False
    return True


def best(function, repeat=3):
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return min(times)


def main():
    import jsonschema
    import jsonschema_rs
    from referencing import Registry, Resource

    files = []
    for path in sorted(glob.glob(os.path.join(ROOT, "test_cases", "q*", "*.json"))):
        with open(path, encoding="utf-8") as handle:
            document = json.load(handle)
        names = ["question"] if path.endswith("question.json") else ["test", document["kind"]]
        files += [(document, name) for name in names]
    pairs = answers()
    names = sorted(n[:-5] for n in os.listdir(schema.SCHEMA_DIR) if n.endswith(".json"))
    resources = [(f"{n}.json", schema.load_schema(n)) for n in names]
    rs_registry = jsonschema_rs.Registry(resources)
    rs = {
        n: jsonschema_rs.validator_for(schema.load_schema(n), registry=rs_registry) for n in names
    }
    py_registry = Registry().with_resources(
        [(name, Resource.from_contents(document)) for name, document in resources]
    )
    py = {
        n: jsonschema.Draft202012Validator(schema.load_schema(n), registry=py_registry)
        for n in names
    }
    rows = [
        ("test files, ours", lambda: [schema.is_valid(d, n, library=False) for d, n in files]),
        (
            "test files, ours as it walks (schema._check)",
            lambda: [walked(d, schema.load_schema(n)) for d, n in files],
        ),
        ("test files, jsonschema-rs", lambda: [rs[n].is_valid(d) for d, n in files]),
        ("test files, jsonschema", lambda: [py[n].is_valid(d) for d, n in files]),
        (
            "answers, ours",
            lambda: [schema._compiled_check(schema.schema_key(s), s)(d, "") for d, s in pairs],
        ),
        ("answers, ours as it walks (schema._check)", lambda: [walked(d, s) for d, s in pairs]),
        (
            "answers, jsonschema-rs (compiled each time)",
            lambda: [jsonschema_rs.validator_for(s).is_valid(d) for d, s in pairs],
        ),
        (
            "answers, schema.problem (as grading calls it)",
            lambda: [schema.problem(d, s) for d, s in pairs],
        ),
        (
            "answers, jsonschema",
            lambda: [jsonschema.Draft202012Validator(s).is_valid(d) for d, s in pairs],
        ),
    ]
    print(f"{len(files)} (file, schema) pairs, {len(pairs)} answers; best of 3")
    for name, function in rows:
        print(f"{name:<48} {best(function):8.4f} s")


if __name__ == "__main__":
    main()
