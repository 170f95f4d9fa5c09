#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ (clang, -DHIERSLAM_FUZZ=ON: ASan + UBSan + libFuzzer)
# in build-fuzz/ and runs each for SECONDS, one after the other, starting from the committed
# seeds of fuzz/corpus/<harness>/. Prints per harness the executions and whether it found
# anything; exits 1 when one did. Not part of CI.
#
#   scripts/fuzz.sh SECONDS [HARNESS...]     e.g. scripts/fuzz.sh 300, scripts/fuzz.sh 60 map_ply
#
# What libFuzzer learns is kept in build-fuzz/corpus/<harness>/ (reused by the next run; the
# committed seeds are only read). A finding is written to build-fuzz/findings/<harness>/
# (crash-*, leak-*, timeout-*, oom-*); reproduce it with build-fuzz/bin/fuzz_<harness> FILE,
# minimise it with build-fuzz/bin/fuzz_<harness> -minimize_crash=1 -runs=10000 FILE.
# Environment: HIERSLAM_FUZZ_BUILD_DIR (default build-fuzz/), JOBS (default nproc).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

if [ $# -lt 1 ] || ! [[ "$1" =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/fuzz.sh SECONDS [HARNESS...]" >&2
  exit 2
fi
SECONDS_EACH="$1"
shift
ALL_HARNESSES=(map_ply checkpoint class_tree slam_config tum_trajectory pose_files intrinsics image_files)
HARNESSES=("${@:-${ALL_HARNESSES[@]}}")

HIERSLAM_PACKAGES+=("${HIERSLAM_SANITIZER_PACKAGES[@]}")
install_missing_packages

FUZZ_BUILD_DIR="${HIERSLAM_FUZZ_BUILD_DIR:-$HIERSLAM_ROOT/build-fuzz}"
JOBS="${JOBS:-$(nproc)}"
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
mkdir -p "$FUZZ_BUILD_DIR"
echo "[hierslam] configuring $FUZZ_BUILD_DIR (clang, libFuzzer + ASan + UBSan)"
cmake -S "$HIERSLAM_ROOT" -B "$FUZZ_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DHIERSLAM_FUZZ=ON -DHIERSLAM_BUILD_TESTS=OFF \
  -DHIERSLAM_WITH_VULKAN=OFF -DHIERSLAM_BUILD_PYTHON=OFF "${launcher[@]}" \
  > "$FUZZ_BUILD_DIR/configure.log" 2>&1 || { cat "$FUZZ_BUILD_DIR/configure.log"; exit 1; }
targets=()
for h in "${HARNESSES[@]}"; do targets+=("fuzz_$h"); done
echo "[hierslam] building ${targets[*]} with $JOBS jobs"
cmake --build "$FUZZ_BUILD_DIR" -j "$JOBS" --target "${targets[@]}"

# Reports end the process (libFuzzer then saves the input); UBSan's included.
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export OMP_NUM_THREADS=1

summary=()
found=0
for h in "${HARNESSES[@]}"; do
  corpus="$FUZZ_BUILD_DIR/corpus/$h"
  findings="$FUZZ_BUILD_DIR/findings/$h"
  log="$FUZZ_BUILD_DIR/fuzz_$h.log"
  mkdir -p "$corpus" "$findings"
  echo "[hierslam] fuzzing $h for ${SECONDS_EACH} s (log: $log)"
  # -timeout: an input that takes over 10 s is a hang; -rss_limit_mb: over 2 GB is a finding
  # (no reader should need that for a file of a few KB).
  set +e
  "$FUZZ_BUILD_DIR/bin/fuzz_$h" "$corpus" "$HIERSLAM_ROOT/fuzz/corpus/$h" \
    -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$findings/" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  artifacts=$(find "$findings" -type f | wc -l)
  if [ "$rc" -ne 0 ] || [ "$artifacts" -ne 0 ]; then
    found=1
    result="FOUND (exit $rc): $(grep -m1 -E '^==[0-9]+==ERROR|runtime error|deadly signal|uncaught|out-of-memory|timeout' "$log" || echo 'see log')"
  else
    result="nothing"
  fi
  summary+=("$(printf '%-16s %6s s  %12s executions  %s' "$h" "$SECONDS_EACH" "${execs:-?}" "$result")")
done

echo
echo "[hierslam] fuzzing summary (findings under $FUZZ_BUILD_DIR/findings/)"
printf '%s\n' "${summary[@]}"
exit "$found"
