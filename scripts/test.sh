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

quick=0
args=()
for a in "$@"; do
    if [ "$a" = "--quick" ]; then quick=1; else args+=("$a"); fi
done
if [ "$quick" = 1 ]; then
    python -m pip install -q --disable-pip-version-check -e ".[test]"
    python -c "import explorer.dynamics.warm"  # compile (or load) the numba loops once, before the tests
    quick="not e2e and not opensim and not slow"
    status=0
    workers -m "$quick and not serial" ${args[@]+"${args[@]}"} || status=$?
    python -m pytest -q -m "$quick and serial" ${args[@]+"${args[@]}"} || status=$?
    exit $status
fi

if [ ! -x /usr/bin/chromium ]; then
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
python -m pip install -q --disable-pip-version-check -e ".[test]"
python -m pip install -q --disable-pip-version-check "opensim>=4.6" \
    || echo "note: opensim could not be installed here; live OpenSim comparisons will be skipped"
python -c "import explorer.dynamics.warm"  # compile (or load) the numba loops once, before the tests
if [ ${#args[@]} -gt 0 ]; then
    exec python -m pytest -q "${args[@]}"
fi
status=0
workers -m "not serial" || status=$?
python -m pytest -q -m serial || status=$?
exit $status
