"""Where things are: the project root, its standard folders, a submission's agent files."""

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


# The files students edit (the handout's and PrairieLearn's lists are the same).
AGENT_FILE_NAMES = (
    "valueIterationAgents.py",
    "qlearningAgents.py",
    "analysis.py",
    "passiveAgents.py",
)
SEARCH_DEPTH = 3  # folder levels below an upload searched for the agent files


def find_agent_folder(path: str) -> str:
    """The folder that holds the agent files: ``path`` itself when it holds one, else
    the folder below it, up to :data:`SEARCH_DEPTH` levels down, that holds the most of
    them (an upload zipped with its folder, or with the project's), the shallowest when
    several hold as many, and ``path`` itself when two folders of one level tie (there
    is no telling which the student meant: the report names what it found) or none
    holds any. Hidden folders, ``__MACOSX`` and ``__pycache__`` are not searched, and no
    symbolic link is followed."""
    if _agent_files_in(path):
        return path
    level = [path]
    for _depth in range(SEARCH_DEPTH):
        below = [sub for folder in level for sub in _subfolders(folder)]
        counts = [(_agent_files_in(folder), folder) for folder in below]
        most = max((count for count, _folder in counts), default=0)
        if most:
            chosen = [folder for count, folder in counts if count == most]
            return chosen[0] if len(chosen) == 1 else path
        level = below
    return path


def _agent_files_in(folder: str) -> int:
    """How many of the agent files ``folder`` holds (plain files, not links)."""
    try:
        names = set(os.listdir(folder))
    except OSError:
        return 0
    return sum(
        name in names
        and os.path.isfile(os.path.join(folder, name))
        and not os.path.islink(os.path.join(folder, name))
        for name in AGENT_FILE_NAMES
    )


def _subfolders(folder: str) -> list[str]:
    try:
        entries = sorted(os.scandir(folder), key=lambda entry: entry.name)
    except OSError:
        return []
    return [
        entry.path
        for entry in entries
        if entry.is_dir(follow_symlinks=False) and not entry.name.startswith((".", "__"))
    ]
