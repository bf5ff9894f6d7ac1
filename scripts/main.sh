#!/usr/bin/env bash
# The main job on its built-in defaults: set-up, then the comparison of the analytic balance law, the
# residual policies and pure RL on the seeded push protocol, with the shipped checkpoints
# (training/compare.py; writes training/results/). Extra arguments go to compare.py: --retrain trains
# every shipped policy from scratch first, --quick runs a coarse protocol.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
source scripts/python.sh   # PY: the interpreter set-up installed into
exec "$PY" training/compare.py "$@"
