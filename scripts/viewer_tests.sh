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

source "$HERE/scripts/test_venv.sh"
ensure_test_venv "viewer tests" "$PYTHON" "$VENV" \
  "import rerun, sys; sys.exit(rerun.__version__ != '$RERUN_VERSION')" \
  "$RERUN_REQUIREMENT" "numpy<2"
export PYTHONPATH="$MODULE_DIR" PYTHONDONTWRITEBYTECODE=1
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
exec "$VENV/bin/python" -m pytest -q -p no:cacheprovider "$HERE/python/viz_tests" "$@"
