# Sourced by the test scripts whose tests need packages from PyPI (viewer_tests.sh,
# suite_tests.sh): one way to make their venv once and to skip without the network.
#
#   ensure_test_venv LABEL PYTHON VENV CHECK REQUIREMENT...
#
# Unless VENV's interpreter already runs the Python code CHECK, (re)makes VENV with PYTHON and
# its site packages (numpy, pytest) and pip-installs the requirements. Exits 77 (ctest: skipped)
# when pip cannot install them (no network), leaving no half-made venv.
ensure_test_venv() {
  local label="$1" python="$2" venv="$3" check="$4"
  shift 4
  if "$venv/bin/python" -c "$check" >/dev/null 2>&1; then return; fi
  rm -rf "$venv"
  "$python" -m venv --system-site-packages "$venv"
  local start
  start=$(date +%s)
  if ! "$venv/bin/python" -m pip install -q --disable-pip-version-check --timeout 30 --retries 1 "$@"; then
    echo "[$label] could not install $* (offline?): skipped"
    rm -rf "$venv"
    exit 77
  fi
  echo "[$label] installed $* into $venv in $(( $(date +%s) - start )) s"
}
