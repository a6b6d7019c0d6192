"""Fresh virtual environments of other Pythons, with a lock installed from a wheel cache.

Installing a lock needs its wheels: they are downloaded into a cache folder
(``$RLGRADE_WHEELHOUSE``, default ``~/.cache/rlgrade/wheelhouse``) when the package index
answers, and installed from that folder alone (``--no-index``). With neither the index nor
a complete cache, :func:`wheelhouse` skips the test and says so.
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import sys
import zipfile

import pytest

from autograder.instructor import pins

CACHE = os.environ.get("RLGRADE_WHEELHOUSE") or os.path.join(
    os.path.expanduser("~"), ".cache", "rlgrade", "wheelhouse"
)
BUILD = ("setuptools",)  # what the container recipe's `pip install .` builds it with


def find_python(version: str) -> str | None:
    """An interpreter of ``version`` (``3.10``) among pyenv's or on PATH (a pyenv shim
    that has no such version is not one), or None."""
    root = os.environ.get("PYENV_ROOT") or os.path.join(os.path.expanduser("~"), ".pyenv")
    pattern = os.path.join(root, "versions", f"{version}.*", "bin", "python3")
    candidates = sorted(glob.glob(pattern), reverse=True)
    candidates += [shutil.which(f"python{version}") or ""]
    for path in filter(None, candidates):
        probe = subprocess.run(
            [path, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
            capture_output=True,
            text=True,
        )
        if probe.returncode == 0 and probe.stdout.strip() == version:
            return path
    return None


def newest_python() -> str:
    """The newest supported Python found here (the running one at least)."""
    here = f"{sys.version_info[0]}.{sys.version_info[1]}"
    found = [v for v in pins.PYTHONS if v == here or find_python(v)]
    return found[-1]


def interpreter(version: str) -> str:
    here = f"{sys.version_info[0]}.{sys.version_info[1]}"
    path = sys.executable if version == here else find_python(version)
    if path is None:
        pytest.skip(f"no Python {version} here (on PATH as python{version} or under pyenv)")
    return path


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _missing(folder: str, python: str) -> list[str]:
    have = set()
    for path in glob.glob(os.path.join(folder, "*.whl")):
        project, version = os.path.basename(path).split("-")[:2]
        have.add((_normal(project), version))
    wanted = [(_normal(n), v) for n, v in pins.pinned(python).items()]
    missing = [f"{n}=={v}" for n, v in wanted if (n, v) not in have]
    if not any(
        _normal(os.path.basename(p)).startswith("setuptools-")
        for p in glob.glob(os.path.join(folder, "*.whl"))
    ):
        missing.append("setuptools")
    return missing


def wheelhouse(python: str) -> str:
    """A folder holding every wheel of the lock for ``python`` (and setuptools)."""
    folder = os.path.join(CACHE, f"python{python}")
    os.makedirs(folder, exist_ok=True)
    if not _missing(folder, python):
        return folder
    command = [sys.executable, "-m", "pip", "download", "--quiet", "--dest", folder]
    command += ["--retries", "0", "--timeout", "20", "--only-binary=:all:"]
    command += ["--python-version", python, "--implementation", "cp"]
    for platform in pins.PLATFORMS:
        command += ["--platform", platform]
    command += ["-r", pins.lock_path(python), *BUILD]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    missing = _missing(folder, python)
    if missing:
        why = (result.stderr.strip().splitlines() or ["?"])[-1]
        pytest.skip(
            f"installing the lock for Python {python} needs the package index or a wheel "
            f"cache: the index did not answer ({why}) and {folder} lacks "
            f"{', '.join(missing[:4])}; set RLGRADE_WHEELHOUSE to a folder of those wheels"
        )
    return folder


def offline_pip(folder: str) -> dict:
    """Environment variables that make pip install from ``folder`` alone."""
    # Without PYTHONDONTWRITEBYTECODE (this machine sets it): pip compiles nothing, so a
    # fresh venv's numpy, pymunk and matplotlib are compiled, and their bytecode written,
    # by the first process that imports them (the grader, the maker of hidden tests),
    # not by every process after it.
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith("PIP_") and k != "PYTHONDONTWRITEBYTECODE"
    }
    env.update(
        PIP_NO_INDEX="1",
        PIP_FIND_LINKS=folder,
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        PIP_NO_WARN_SCRIPT_LOCATION="1",
        # pip's --no-compile, which PIP_NO_COMPILE=1 does not give: pip reads the
        # variable as the value of the option's destination, "compile", so "1" compiles
        # every module of every wheel (7 of a lock's 10 s of CPU time) and "0" none.
        PIP_NO_COMPILE="0",
        PIP_CONFIG_FILE=os.devnull,
    )
    return env


def venv(python: str, folder) -> str:
    """A new virtual environment of ``python`` in ``folder``, holding what ``ensurepip``
    puts there (pip; setuptools too before 3.12); its interpreter.

    It is made without pip, and the wheels ensurepip bundles are unpacked into its
    site-packages: the same packages, less the ``pip`` scripts in ``bin/`` (setup.sh and
    the container recipe run ``python -m pip``), in a tenth of a second where ensurepip,
    which starts pip to install pip, takes five of CPU time. Where the bundled wheels
    are not at hand (a Debian Python without them), ensurepip runs."""
    python_path = interpreter(python)
    folder = str(folder)
    bundled = _bundled_wheels(python_path)
    if not bundled:
        subprocess.run([python_path, "-m", "venv", folder], check=True, timeout=120)
        return os.path.join(folder, "bin", "python")
    subprocess.run([python_path, "-m", "venv", "--without-pip", folder], check=True, timeout=120)
    site = os.path.join(folder, "lib", f"python{python}", "site-packages")
    for wheel in bundled:
        with zipfile.ZipFile(wheel) as archive:
            archive.extractall(site)
    return os.path.join(folder, "bin", "python")


def _bundled_wheels(python_path: str) -> list[str]:
    """The wheels ``ensurepip`` of that interpreter installs, when every one of them is
    plain (no ``.data`` folder, which unpacking alone would not place)."""
    probe = subprocess.run(
        [python_path, "-c", "import ensurepip, os; print(os.path.dirname(ensurepip.__file__))"],
        capture_output=True,
        text=True,
    )
    folder = os.path.join(probe.stdout.strip(), "_bundled")
    wheels = sorted(glob.glob(os.path.join(folder, "*.whl"))) if probe.returncode == 0 else []
    if not any(os.path.basename(w).startswith("pip-") for w in wheels):
        return []
    for wheel in wheels:
        with zipfile.ZipFile(wheel) as archive:
            if any(name.split("/", 1)[0].endswith(".data") for name in archive.namelist()):
                return []
    return wheels
