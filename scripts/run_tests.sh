#!/usr/bin/env bash
# Installs what is missing, builds build/ in Release and runs the whole test suite with ctest
# (GoogleTest and the Python tests). Usage: scripts/run_tests.sh [extra ctest arguments]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_missing_packages
install_optional_test_packages
mkdir -p "$BUILD_DIR"
configure_and_build
# Real sample data for the tests that read it (they skip cleanly without it).
if [ -z "${HIERSLAM_SHARED_DATA:-}" ] && [ -d "$HIERSLAM_ROOT/../shared/data" ]; then
  export HIERSLAM_SHARED_DATA="$HIERSLAM_ROOT/../shared/data"
fi
# ctest runs tests side by side on every core; OpenMP threads that spin while waiting would
# then steal each other's cores (tests ran 3-5x slower), so let them sleep instead.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"
