#!/usr/bin/env bash
# Set up a fresh machine and run the whole test suite (the README's test command; CI runs it too).
#   - Debian's chromium for the browser tests (Playwright drives /usr/bin/chromium; no browser download)
#   - the package with its test extras
#   - OpenSim 4.6, the oracle for the live comparisons (skipped, not failed, where it cannot install)
#
#   bash scripts/test.sh            everything: two pytest workers (pytest-xdist, work-stealing: an idle
#                                   worker takes tests from the busy one), then alone the tests marked
#                                   `serial` (they measure time or load)
#   bash scripts/test.sh --quick    all but the browser, live OpenSim and load tests (-m "not e2e and not
#                                   opensim and not slow"); no chromium or OpenSim install; two workers, then
#                                   the `serial` ones alone, as in the full run
# Any other arguments go to pytest (one run, no workers).
set -euo pipefail
cd "$(dirname "$0")/.."

# Bytecode cached outside the tree (an environment may forbid writing it beside the sources): otherwise each of
# the suite's processes (pytest workers, the CLI and servers the tests start) compiles every module again.
unset PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX="${PYTHONPYCACHEPREFIX:-${XDG_CACHE_HOME:-$HOME/.cache}/explorer/pycache}"
# The two pytest workers fill the two cores: a BLAS pool of its own in each would only time-slice them.
workers() { OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 python -m pytest -q -n 2 --dist worksteal "$@"; }
# The `serial` tests alone (marker expression $1, then pytest's arguments). With no arguments only the files that
# hold one are collected (importing the other ~100 test modules to deselect them took ~5 s); a test is made serial
# by `pytest.mark.serial` in its own file (pyproject.toml registers the marker).
serial() {
    local m=$1; shift
    if [ $# -eq 0 ]; then set -- $(grep -rl --include='test_*.py' 'mark\.serial' tests | sort); fi
    python -m pytest -q -m "$m" "$@"
}
# The package with its test extras, installed once per environment, checkout and pyproject.toml: a clean clone in a
# fresh virtual environment (CI) installs it; a second run in the same one skips pip (~6 s) unless the explorer it
# imports is no longer this checkout's.
install() {
    local stamp want here
    here="$(pwd -P)"
    stamp="${XDG_CACHE_HOME:-$HOME/.cache}/explorer/installed-$(python -c 'import sys; print(sys.prefix)' | sha256sum | cut -c1-16)"
    want="$here $(sha256sum pyproject.toml | cut -c1-16)"
    if [ "$(cat "$stamp" 2>/dev/null)" = "$want" ] && (cd / && python -I -c "import explorer, pathlib, sys
sys.exit(pathlib.Path(explorer.__file__).resolve().parents[1] != pathlib.Path(sys.argv[1]))" "$here"); then
        return 0
    fi
    python -m pip install -q --disable-pip-version-check -e ".[test]"
    mkdir -p "$(dirname "$stamp")" && echo "$want" > "$stamp"
}

quick=0
args=()
for a in "$@"; do
    if [ "$a" = "--quick" ]; then quick=1; else args+=("$a"); fi
done
if [ "$quick" = 1 ]; then
    install
    python -c "import explorer.dynamics.warm"  # compile (or load) the numba loops once, before the tests
    quick="not e2e and not opensim and not slow"
    status=0
    workers -m "$quick and not serial" ${args[@]+"${args[@]}"} || status=$?
    serial "$quick and serial" ${args[@]+"${args[@]}"} || status=$?
    exit $status
fi

if [ ! -x /usr/bin/chromium ]; then
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
install
python -c "import opensim, sys; sys.exit(tuple(map(int, opensim.__version__.split('.')[:2])) < (4, 6))" 2>/dev/null \
    || python -m pip install -q --disable-pip-version-check "opensim>=4.6" \
    || echo "note: opensim could not be installed here; live OpenSim comparisons will be skipped"
python -c "import explorer.dynamics.warm"  # compile (or load) the numba loops once, before the tests
if [ ${#args[@]} -gt 0 ]; then
    exec python -m pytest -q "${args[@]}"
fi
status=0
workers -m "not serial" || status=$?
serial serial || status=$?
exit $status
