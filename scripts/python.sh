# Sourced by setup.sh, test.sh and main.sh: sets PY to the interpreter everything installs into and
# runs with, the same rule in all three:
#   1. a virtual environment is active (VIRTUAL_ENV, or a conda env: CONDA_PREFIX): its python;
#   2. else PYTHON names an interpreter that is itself a virtual environment's: that one;
#   3. else the clone's own .venv/ (git-ignored), which setup.sh creates from ${PYTHON:-python3}.
# Rule 3 holds for every interpreter that is not a virtual environment's, not only a distribution's
# externally managed one (PEP 668, Debian 12+, Ubuntu 23.04+): set-up never writes into a system or
# user site-packages, and a clone behaves the same whatever python3 the machine has.
# FLOATBASE_VENV overrides where the clone's venv lives (default: <clone>/.venv).
FB_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FB_VENV="${FLOATBASE_VENV:-$FB_ROOT/.venv}"

fb_in_venv() { # is "$1" a virtual environment's interpreter?
  "$1" -c 'import sys; sys.exit(0 if sys.prefix != sys.base_prefix else 1)' 2>/dev/null
}

fb_resolve_python() {
  FB_BASE_PY="${PYTHON:-python3}"
  if [[ -n "${VIRTUAL_ENV:-}" || -n "${CONDA_PREFIX:-}" ]]; then
    PY="$FB_BASE_PY"; FB_PY_KIND="the active environment (${VIRTUAL_ENV:-$CONDA_PREFIX})"
  elif [[ -n "${PYTHON:-}" ]] && fb_in_venv "$PYTHON"; then
    PY="$PYTHON"; FB_PY_KIND="the virtual environment of PYTHON=$PYTHON"
  else
    PY="$FB_VENV/bin/python"; FB_PY_KIND="the clone's virtual environment $FB_VENV"
  fi
}
fb_resolve_python
