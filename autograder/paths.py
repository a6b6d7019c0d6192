"""Where things are: the project root and its standard folders."""

import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEST_DIR = os.path.join(ROOT, "test_cases")
SCHEMA_DIR = os.path.join(TEST_DIR, "schema")
SPEC_DIR = os.path.join(TEST_DIR, "specs")
STUDENT_DIR = os.path.join(ROOT, "student")
REFERENCE_DIR = os.path.join(ROOT, "reference")


def shown(path: str) -> str:
    """A path as a person would like to read it: relative to the working folder if inside."""
    path = os.path.abspath(path)
    try:
        relative = os.path.relpath(path)
    except ValueError:  # another drive on Windows
        return path
    return path if relative.startswith("..") else relative
