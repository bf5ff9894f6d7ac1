#!/usr/bin/env bash
# Every test: set-up, the Rust tests of the core (cargo) and the Python tests (pytest).
# The PyO3 crate is excluded from `cargo test`: an extension module cannot link as a test binary; it is
# tested through pytest. Any failure (or pytest collecting no test, exit 5) fails the run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
source scripts/python.sh   # PY: the interpreter set-up installed into
echo "== cargo test" >&2
cargo test --workspace --exclude floatbase-py
echo "== pytest" >&2
"$PY" -m pytest tests -q
