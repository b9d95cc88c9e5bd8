#!/bin/sh
# The whole test suite, as the README gives it and .ci/run runs it:
#   1. a private Python environment with the independent reference readers (numpy, ezdxf,
#      pyembroidery, mmapy, html5lib, pypdf, Playwright), installed by this script itself;
#   2. Debian's Chromium for the job sheet's browser checks, installed where missing (when it
#      cannot be, the script says so and those checks are reported as skipped, never passed);
#   3. every Rust test (unit, property, golden, end-to-end) in release mode, with the Python
#      checkers reached through FSPA_PYTHON.
set -eu
cd "$(dirname "$0")/.."
VENV=target/pyenv
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
FSPA_PYTHON="$PWD/$VENV/bin/python"
export FSPA_PYTHON
if [ ! -x /usr/bin/chromium ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        apt-get install -y -q chromium >/dev/null 2>&1 ||
            { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q chromium >/dev/null 2>&1; } || true
    fi
fi
if [ ! -x /usr/bin/chromium ]; then
    FSPA_CHROMIUM_SKIP="Debian's chromium could not be installed (not root, no apt-get, or no package registry)"
    export FSPA_CHROMIUM_SKIP
    echo "tests/run.sh: SKIPPING the job sheet's browser checks: $FSPA_CHROMIUM_SKIP" >&2
fi
cargo test --release --locked "$@"
