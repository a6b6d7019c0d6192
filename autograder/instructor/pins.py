"""Pinned runtime dependencies, one lock per Python, for every place a grade is made.

The packages we write for a platform (Gradescope, PrairieLearn, a student repository's CI,
a container image) install the dependencies from one of the locks in ``locks/`` beside
this module: every package of the runtime tree (numpy, pymunk, matplotlib and what they
pull in) at one version known to have a wheel for that Python on manylinux x86_64. The
builder's own versions are not used: numpy 2.4 and matplotlib 3.11 do not exist for
Python 3.10, the Python of Gradescope's Ubuntu 22.04 image.

Every lock pins the same pymunk: the crawler's live tests were calibrated with it and the
hidden crawler tests are recorded with it at grading time, so the physics is the same on
every image (docs/design-notes.md, items 14 and 45).

Refresh the locks (needs the package index): ``python -m autograder.instructor.pins``.
"""

from __future__ import annotations

import os

from autograder.errors import GraderError

LOCKS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "locks")
PYTHONS = ("3.10", "3.11", "3.12", "3.13")  # oldest first
# The Gradescope base images we claim, with the Python each one ships.
IMAGES = {"ubuntu-22.04": "3.10", "ubuntu-24.04": "3.12"}
RUNTIME = ("numpy", "pymunk", "matplotlib", "jsonschema-rs")
PLATFORMS = ("manylinux_2_28_x86_64", "manylinux_2_17_x86_64", "manylinux2014_x86_64")


def lock_path(python: str) -> str:
    return os.path.join(LOCKS, f"python{python}.txt")


def choose(image: str | None = None, python: str | None = None) -> str:
    """The Python whose lock a package uses: ``python`` if given, else the image's,
    else the oldest supported. A mismatch of the two, or an unknown name, is refused."""
    if image is not None and image not in IMAGES:
        raise GraderError(
            f"unknown image {image!r}: the images with a lock are {', '.join(IMAGES)}"
            " (or give --python)"
        )
    if python is not None and python not in PYTHONS:
        raise GraderError(
            f"no lock for Python {python!r}: the supported Pythons are {', '.join(PYTHONS)}"
        )
    if image is not None and python is not None and IMAGES[image] != python:
        raise GraderError(
            f"--image {image} has Python {IMAGES[image]}, not {python}: give one of the two"
        )
    if python is not None:
        return python
    return IMAGES[image] if image is not None else PYTHONS[0]


def add_arguments(parser) -> None:
    """``--image`` and ``--python``, the same for every verb that writes a package."""
    parser.add_argument(
        "--image",
        choices=sorted(IMAGES),
        help="the platform's base image; its Python chooses the pins "
        + ", ".join(f"{name}: Python {version}" for name, version in IMAGES.items()),
    )
    parser.add_argument(
        "--python",
        choices=PYTHONS,
        help=f"the Python the package will run on (default: {PYTHONS[0]}, the oldest)",
    )


def requirements(python: str) -> str:
    """The text of the lock for ``python``."""
    with open(lock_path(python), encoding="utf-8") as handle:
        return handle.read()


def pinned(python: str) -> dict[str, str]:
    """The lock as ``{name: version}``."""
    pins = {}
    for line in requirements(python).splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[name.strip().lower()] = version.strip()
    return pins


def _resolve(python: str, folder: str) -> dict[str, str]:
    """Let pip choose, for ``python`` on manylinux x86_64, wheels of the runtime tree."""
    import subprocess
    import sys

    command = [sys.executable, "-m", "pip", "download", "--quiet", "--dest", folder]
    command += ["--python-version", python, "--only-binary=:all:", "--implementation", "cp"]
    for platform in PLATFORMS:
        command += ["--platform", platform]
    subprocess.run(command + list(RUNTIME), check=True)
    versions = {}
    for name in os.listdir(folder):
        if name.endswith(".whl"):
            project, version = name.split("-")[:2]
            versions[project.lower().replace("_", "-")] = version
    return versions


def refresh() -> int:
    """Write every lock anew from what the index offers now, and check that they agree
    on pymunk (the calibrated engine)."""
    import tempfile

    engines = set()
    for python in PYTHONS:
        with tempfile.TemporaryDirectory() as folder:
            versions = _resolve(python, folder)
        engines.add(versions["pymunk"])
        images = [name for name, version in IMAGES.items() if version == python]
        header = f"# rlgrade's runtime dependencies for CPython {python}"
        header += f" (Gradescope {', '.join(images)})" if images else ""
        lines = [header, "# made by: python -m autograder.instructor.pins"]
        lines += [f"{name}=={versions[name]}" for name in sorted(versions)]
        with open(lock_path(python), "w", encoding="utf-8") as handle:
            handle.write("\n".join(lines) + "\n")
        print(f"wrote {lock_path(python)}: {len(versions)} packages")
    if len(engines) != 1:
        print(
            f"the locks pin different pymunk releases ({', '.join(sorted(engines))}): "
            "pin one by hand (see docs/design-notes.md item 45)"
        )
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(refresh())
