#!/usr/bin/env bash
# The main job on its built-in defaults: set-up, then `python -m floatbase` (a tour of the built-in NAO
# with a dynamics check). Extra arguments go to `python -m floatbase`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
exec "${PYTHON:-python3}" -m floatbase "$@"
