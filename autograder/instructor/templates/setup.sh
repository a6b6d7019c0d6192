#!/usr/bin/env bash
# Gradescope runs this once, in /autograder/source, to build the grading image: it
# installs the pinned dependencies.
# requirements.txt pins the dependencies for the Python named in python-version;
# PYTHON chooses the interpreter (python3 by default).
set -euo pipefail
cd "$(dirname "$0")"
PYTHON="${PYTHON:-python3}"
if ! command -v "$PYTHON" >/dev/null 2>&1; then
    apt-get update && apt-get install -y python3 python3-pip
fi
wanted="$(cat python-version)"
found="$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
if [ "$found" != "$wanted" ]; then
    echo "setup.sh: this package pins its dependencies for Python $wanted, but $PYTHON is" \
        "Python $found; build the package again with --python $found" >&2
    exit 1
fi
# Ubuntu 24.04 marks its Python as externally managed; older pips ignore this variable.
export PIP_BREAK_SYSTEM_PACKAGES=1
"$PYTHON" -m pip install -r requirements.txt
# Nothing more: run_autograder runs autograder.py from this folder, which imports the
# framework from here (installing the project as well cost a build of it each time).
