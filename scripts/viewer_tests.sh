#!/usr/bin/env bash
# The viewer's tests (python/viz_tests; ctest python.viewer): hierslam.viz against the extension
# of a build tree, in a venv that has the Rerun SDK (the package's `viewer` extra).
#
#   scripts/viewer_tests.sh PYTHON MODULE_DIR VENV [pytest arguments]
#
# PYTHON is the interpreter the extension was built for, MODULE_DIR the folder holding its
# hierslam/ (<build>/python), VENV where the venv is made once and kept (<build>/viewer-venv).
# The venv sees PYTHON's packages (numpy, pytest) and adds rerun-sdk; numpy stays below 2,
# because the extension built with Debian's pybind11 (2.10) does not load under numpy 2, and
# rerun-sdk[numpy1] then picks a pyarrow that supports numpy 1. Exits 77 (ctest: skipped) when
# rerun-sdk cannot be installed (no network).
set -euo pipefail
PYTHON="$1" MODULE_DIR="$2" VENV="$3"
shift 3
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RERUN_VERSION="0.47.0"
RERUN_REQUIREMENT="rerun-sdk[numpy1]==$RERUN_VERSION"

if ! "$VENV/bin/python" -c "import rerun, sys; sys.exit(rerun.__version__ != '$RERUN_VERSION')" >/dev/null 2>&1; then
  rm -rf "$VENV"
  "$PYTHON" -m venv --system-site-packages "$VENV"
  start=$(date +%s)
  if ! "$VENV/bin/python" -m pip install -q --disable-pip-version-check --timeout 30 --retries 1 \
        "$RERUN_REQUIREMENT" "numpy<2"; then
    echo "[viewer tests] could not install $RERUN_REQUIREMENT (offline?): skipped"
    rm -rf "$VENV"
    exit 77
  fi
  echo "[viewer tests] installed $RERUN_REQUIREMENT into $VENV in $(( $(date +%s) - start )) s"
fi
export PYTHONPATH="$MODULE_DIR" PYTHONDONTWRITEBYTECODE=1
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
exec "$VENV/bin/python" -m pytest -q -p no:cacheprovider "$HERE/python/viz_tests" "$@"
