#!/usr/bin/env bash
# The Python package's tests: build its wheel with maturin (in a virtual environment under
# target/), install it, and run pytest. Run from anywhere; needs python3 with venv.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[ -x "$venv/bin/pip" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q maturin pytest pillow
# The wheel, by maturin, in the dev profile that `cargo test` builds, so the dependencies are
# compiled once (a user's `pip install ./python` builds the release profile).
rm -rf target/wheels
"$venv/bin/maturin" build --quiet --profile dev -m python/Cargo.toml -o target/wheels
"$venv/bin/pip" install -q --force-reinstall target/wheels/halfway-*.whl
"$venv/bin/pytest" -q python/tests
