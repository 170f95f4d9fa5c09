# Shared by run_demo.sh and run_tests.sh: install what is missing, then configure and build.
# Sourced, not run. Idempotent: packages already present are skipped, and so is apt-get update.
set -euo pipefail

HIERSLAM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${HIERSLAM_BUILD_DIR:-$HIERSLAM_ROOT/build}"

# Debian 12 packages the build, the tests and the demo need.
HIERSLAM_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev nlohmann-json3-dev libgtest-dev libgmock-dev libceres-dev
  python3 python3-pytest wordnet-base python3-dev pybind11-dev python3-numpy python3-venv python3-pip
  glslang-tools mesa-vulkan-drivers libvulkan-dev libglm-dev
)
# What run_sanitizers.sh and fuzz.sh need on top (they add these to the list above): clang, its
# sanitizer and libFuzzer runtimes (libclang-rt, not pulled in by clang with
# --no-install-recommends) and LLVM's OpenMP (clang's -fopenmp links libomp, not GCC's libgomp).
HIERSLAM_SANITIZER_PACKAGES=(clang libclang-rt-14-dev libomp-dev)

# Prints those of the packages given that are not installed.
missing_packages() {
  for pkg in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
      echo "$pkg"
    fi
  done
}

install_missing_packages() {
  local missing=()
  mapfile -t missing < <(missing_packages "${HIERSLAM_PACKAGES[@]}")
  if [ ${#missing[@]} -eq 0 ]; then
    echo "[hierslam] all ${#HIERSLAM_PACKAGES[@]} Debian packages present"
    return
  fi
  echo "[hierslam] installing: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# What some tests use when it is there and skip without: Chromium for the web viewer's
# screenshot test (python.viewer). Installed by run_tests.sh when it can be; a failed install
# (offline, a system without the package) is said and is not an error.
HIERSLAM_OPTIONAL_TEST_PACKAGES=(chromium)

install_optional_test_packages() {
  local missing=()
  mapfile -t missing < <(missing_packages "${HIERSLAM_OPTIONAL_TEST_PACKAGES[@]}")
  [ ${#missing[@]} -eq 0 ] && return
  echo "[hierslam] installing for the tests (optional): ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  local install=($sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}")
  "${install[@]}" >/dev/null 2>&1 || { $sudo apt-get update -qq >/dev/null 2>&1 && "${install[@]}" >/dev/null 2>&1; } \
    || echo "[hierslam] could not install ${missing[*]}: the tests that need it skip"
}

configure_and_build() {
  mkdir -p "$BUILD_DIR"
  echo "[hierslam] configuring $BUILD_DIR (Release)"
  cmake -S "$HIERSLAM_ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > "$BUILD_DIR/configure.log" 2>&1 \
    || { cat "$BUILD_DIR/configure.log"; exit 1; }
  echo "[hierslam] building with $(nproc) jobs"
  cmake --build "$BUILD_DIR" -j "$(nproc)"
}
