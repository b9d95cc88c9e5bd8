#!/bin/sh
# The whole test suite, as the README gives it and .ci/run runs it:
#   1. a private Python environment with the independent reference readers (numpy, ezdxf,
#      pyembroidery, mmapy, html5lib, pypdf, Playwright), installed by this script itself;
#   2. Debian's Chromium (the job sheet's browser checks) and CalculiX (the shell model's code
#      verification), installed where missing (when one cannot be, the script says so and its
#      checks are reported as skipped, never passed);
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
# Debian packages the checks need, installed where missing: Chromium (the job sheet) and
# CalculiX (the shell model's code verification).
need=""
[ -x /usr/bin/chromium ] || need="$need chromium"
[ -x /usr/bin/ccx ] || need="$need calculix-ccx"
if [ -n "$need" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    # shellcheck disable=SC2086
    apt-get install -y -q $need >/dev/null 2>&1 ||
        { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q $need >/dev/null 2>&1; } || true
fi
if [ ! -x /usr/bin/ccx ]; then
    FSPA_CCX_SKIP="Debian's calculix-ccx could not be installed (not root, no apt-get, or no package registry)"
    export FSPA_CCX_SKIP
    echo "tests/run.sh: SKIPPING the CalculiX comparison: $FSPA_CCX_SKIP" >&2
fi
if [ ! -x /usr/bin/chromium ]; then
    FSPA_CHROMIUM_SKIP="Debian's chromium could not be installed (not root, no apt-get, or no package registry)"
    export FSPA_CHROMIUM_SKIP
    echo "tests/run.sh: SKIPPING the job sheet's browser checks: $FSPA_CHROMIUM_SKIP" >&2
fi
cargo test --release --locked "$@"
