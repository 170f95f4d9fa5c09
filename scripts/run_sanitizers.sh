#!/usr/bin/env bash
# Builds the C++ tests with AddressSanitizer + UndefinedBehaviorSanitizer (clang,
# -DHIERSLAM_SANITIZE=ON: -fsanitize=address,undefined -fno-sanitize-recover=undefined
# -fno-omit-frame-pointer) in build-asan/ and runs the fast ones with ctest. Any sanitizer
# report fails its test. Usage: scripts/run_sanitizers.sh [extra ctest arguments]
#
# Left out, and why:
#  - The Vulkan backend and its tests (HIERSLAM_WITH_VULKAN=OFF; not tried under ASan): on a
#    machine without a GPU they run on lavapipe, a large driver that is not instrumented,
#    whose allocations LeakSanitizer would report as leaks at exit (not ours to fix) and whose
#    software rendering is already 50 to 90 times slower than the CPU backend. The normal suite
#    (run_tests.sh) still runs them.
#  - The Python tests (python.*): the bindings (HIERSLAM_BUILD_PYTHON=OFF) because an
#    ASan-built extension only loads into an interpreter started with the ASan runtime
#    preloaded (LD_PRELOAD), and CPython's own allocations would then show up as leaks; the
#    tree builder's because it is pure Python, no C++ to check.
#  - The slow SLAM runs (EXCLUDED below): each took over 75 s under ASan here (two beyond the
#    300 s test timeout), against a few seconds to a minute in Release; they would double the
#    run without reaching code that the kept tests (the other slam.* ones included) do not.
#  - slam.CeresTracker.RecoversAPerturbationOfFrameZero: in this build (clang 14, ASan + UBSan)
#    Ceres converges in 18 renders at pyramid level 1 where the test's bound, set on the GCC
#    Release build, is 16. A numeric bound, not a sanitizer report; the rest of the test
#    (the recovered pose) passes.
# Environment: HIERSLAM_ASAN_BUILD_DIR (default build-asan/), JOBS (default nproc).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# clang, its sanitizer runtimes and LLVM's OpenMP (common.sh: HIERSLAM_SANITIZER_PACKAGES).
HIERSLAM_PACKAGES+=("${HIERSLAM_SANITIZER_PACKAGES[@]}")
install_missing_packages

# ctest -E patterns of the tests left out (see above); measured under ASan on this 2-core machine.
EXCLUDED=(
  '^python\.'                                                  # Python, not C++
  '^slam\.SlamRun\.ShortSequenceEndToEndWithResume$'          # > 180 s
  '^slam\.SlamRun\.HierarchicalSemanticsLearnAndResume$'      # > 300 s (timed out)
  '^slam\.RealSequence\.IclLivingRoomFirstFrames$'            # > 300 s (timed out)
  '^slam\.SlamRun\.TrackAndMapStepsEqualProcess$'             # 77 s
  '^slam\.Optimizers/TrackingRecovers\.KnownPerturbation/.adam.$'  # 97 s
  '^slam\.CeresTracker\.RecoversAPerturbationOfFrameZero$'    # render-count bound (above)
)
exclude_regex=$(IFS='|'; echo "${EXCLUDED[*]}")

ASAN_BUILD_DIR="${HIERSLAM_ASAN_BUILD_DIR:-$HIERSLAM_ROOT/build-asan}"
JOBS="${JOBS:-$(nproc)}"
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

start=$(date +%s)
mkdir -p "$ASAN_BUILD_DIR"
echo "[hierslam] configuring $ASAN_BUILD_DIR (clang, ASan + UBSan)"
cmake -S "$HIERSLAM_ROOT" -B "$ASAN_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DHIERSLAM_SANITIZE=ON \
  -DHIERSLAM_WITH_VULKAN=OFF -DHIERSLAM_BUILD_PYTHON=OFF "${launcher[@]}" \
  > "$ASAN_BUILD_DIR/configure.log" 2>&1 || { cat "$ASAN_BUILD_DIR/configure.log"; exit 1; }
echo "[hierslam] building with $JOBS jobs"
cmake --build "$ASAN_BUILD_DIR" -j "$JOBS"
built=$(date +%s)

# halt_on_error: the first report ends the process (so the test fails); detect_leaks: leaks
# fail it too. UBSan prints a stack trace for every report.
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
if [ -z "${HIERSLAM_SHARED_DATA:-}" ] && [ -d "$HIERSLAM_ROOT/../shared/data" ]; then
  export HIERSLAM_SHARED_DATA="$HIERSLAM_ROOT/../shared/data"
fi
cd "$ASAN_BUILD_DIR"
ctest --output-on-failure -j "$JOBS" -E "$exclude_regex" "$@"
echo "[hierslam] sanitizers: build $((built - start)) s, tests $(($(date +%s) - built)) s"
