#!/bin/sh
# The whole test suite, as the README gives it and .ci/run runs it:
#   1. a private Python environment with the independent reference readers (numpy, ezdxf,
#      pyembroidery, mmapy), installed by this script itself;
#   2. every Rust test (unit, property, golden, end-to-end) in release mode, with the Python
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
cargo test --release --locked "$@"
