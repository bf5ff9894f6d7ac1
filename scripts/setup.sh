#!/usr/bin/env bash
# Idempotent set-up of a clone: chooses the interpreter (scripts/python.sh: the active virtual
# environment, else PYTHON if it is a venv's, else the clone's own .venv/, created here), installs maturin,
# the runtime dependencies (numpy, matplotlib, pillow, gymnasium: pyproject.toml), the test and training
# dependencies and Ray Tune (the sweep extra) from PyPI into it, and builds and installs floatbase (the Rust extension in release mode,
# editable Python sources from env/). Re-running it installs nothing new and rebuilds only what changed
# (cargo's incremental build). Works on a distribution's own, externally managed Python (PEP 668).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/python.sh

command -v cargo >/dev/null || { echo "setup: cargo (Rust) is required" >&2; exit 1; }
"$FB_BASE_PY" -c 'import sys; assert sys.version_info >= (3, 11), sys.version' \
  || { echo "setup: Python >= 3.11 is required ($FB_BASE_PY)" >&2; exit 1; }

if [[ "$PY" == "$FB_VENV/bin/python" ]] && ! "$PY" -c 'import sys; assert sys.version_info >= (3, 11)' 2>/dev/null; then
  echo "setup: creating the virtual environment $FB_VENV from $("$FB_BASE_PY" -c 'import sys; print(sys.executable)')" >&2
  rm -rf "$FB_VENV"
  "$FB_BASE_PY" -m venv "$FB_VENV" || {
    echo "setup: '$FB_BASE_PY -m venv' failed; on Debian/Ubuntu install the venv module first:" \
         "sudo apt-get install python3-venv (or activate a virtual environment of your own and re-run)" >&2
    exit 1; }
  "$PY" -m pip install --disable-pip-version-check -q --upgrade pip
fi
echo "setup: using $("$PY" -c 'import sys; print(sys.executable)' 2>/dev/null || echo "$PY"), $FB_PY_KIND" >&2
if [[ "$PY" == "$FB_VENV/bin/python" ]]; then
  echo "setup: to use floatbase afterwards: source ${FB_VENV#"$PWD/"}/bin/activate" >&2
fi

PIP=("$PY" -m pip install --disable-pip-version-check -q)
# The editable install below builds without isolation, so the build back-ends of every sdist it meets come
# from this environment: maturin for floatbase, setuptools with bdist_wheel (>= 70.1) for rliable's sdist.
"${PIP[@]}" "maturin>=1.9,<2" "setuptools>=70.1" wheel
echo "setup: building floatbase (cargo, release; the first build takes a few minutes)..." >&2
# The training stack at the releases the shipped checkpoints were trained with (training/constraints.txt:
# another torch release trains other weights from the same seed).
"${PIP[@]}" --no-build-isolation -c training/constraints.txt -e ".[test,sweep]"
"$PY" -c 'import floatbase; print(f"setup: floatbase {floatbase.__version__} ready", flush=True)' >&2
