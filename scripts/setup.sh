#!/usr/bin/env bash
# Idempotent set-up of a fresh clone, into the current Python (or $PYTHON): installs maturin, the runtime
# dependencies (numpy, matplotlib, pillow: pyproject.toml) and the test
# dependencies from PyPI, and builds and installs floatbase (the Rust extension in release mode, editable
# Python sources from env/). Re-running it rebuilds only what changed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PY="${PYTHON:-python3}"

command -v cargo >/dev/null || { echo "setup: cargo (Rust) is required" >&2; exit 1; }
"$PY" -c 'import sys; assert sys.version_info >= (3, 11), sys.version' \
  || { echo "setup: Python >= 3.11 is required ($PY)" >&2; exit 1; }

"$PY" -m pip install --disable-pip-version-check -q "maturin>=1.9,<2"
echo "setup: building floatbase (cargo, release; the first build takes a few minutes)..." >&2
"$PY" -m pip install --disable-pip-version-check -q --no-build-isolation -e ".[test]"
"$PY" -c 'import floatbase; print(f"setup: floatbase {floatbase.__version__} ready", flush=True)' >&2
