#!/usr/bin/env bash
# The Python package's tests: build its wheel with maturin (through pip, in a virtual environment
# under target/), install it, and run pytest. Run from anywhere; needs python3 with venv.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[ -x "$venv/bin/pip" ] || python3 -m venv "$venv"
# The dev profile, as `cargo test` builds it, so the dependencies are compiled once; a user's
# `pip install ./python` builds the release profile.
export MATURIN_PEP517_ARGS="${MATURIN_PEP517_ARGS:---profile dev}"
rm -rf target/wheels
"$venv/bin/pip" wheel -q --no-deps ./python -w target/wheels
"$venv/bin/pip" install -q --force-reinstall target/wheels/halfway-*.whl pytest pillow
"$venv/bin/pytest" -q python/tests
