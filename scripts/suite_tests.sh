#!/usr/bin/env bash
# hierslam-suite's Ray engine and plots (python/suite_tests; ctest python.suite_ray) in a venv
# that has Ray and matplotlib (the package's `ray` and `plot` extras).
#
#   scripts/suite_tests.sh PYTHON VENV [pytest arguments]
#
# PYTHON makes the venv (it sees PYTHON's pytest); VENV is where it is made once and kept
# (<build>/suite-venv). The suite package is pure Python: it is imported from python/src, and
# hierslam_run comes from $HIERSLAM_RUN. Installing Ray takes about half a minute on a fresh
# machine (a 67 MB wheel, about 470 MB installed with its dependencies). Exits 77 (ctest:
# skipped) when they cannot be installed (no network); the local-pool tests (python.suite) do
# not need either.
set -euo pipefail
PYTHON="$1" VENV="$2"
shift 2
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RAY_VERSION="2.61.0"

source "$HERE/scripts/test_venv.sh"
ensure_test_venv "suite tests" "$PYTHON" "$VENV" \
  "import matplotlib, ray, sys; sys.exit(ray.__version__ != '$RAY_VERSION')" \
  "ray==$RAY_VERSION" matplotlib "numpy<2"
export PYTHONPATH="$HERE/python/src" PYTHONDONTWRITEBYTECODE=1 RAY_USAGE_STATS_ENABLED=0
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
exec "$VENV/bin/python" -m pytest -q -p no:cacheprovider \
  "$HERE/python/suite_tests/test_ray_engine.py" "$HERE/python/suite_tests/test_local_suite.py::test_plots_or_the_reason" "$@"
