#!/usr/bin/env bash
# Installs everything the tests need into .venv (inside this checkout) and runs every
# test: the Rust suites (release profile, the same one the wheel uses, so the bundled
# HDF5 C library is compiled once) and pytest against the freshly built extension.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q -r requirements-dev.txt

echo "== building the extension (maturin develop --release)"
maturin develop --release --quiet

echo "== cargo test"
cargo test --release --workspace --exclude colloidem-py --features colloidem-core/hdf5

echo "== pytest"
set +e
python -m pytest -q "$@"
status=$?
set -e
case $status in
  0) ;;
  5) echo "pytest collected no tests: the suite is missing" >&2; exit 1 ;;
  *) exit "$status" ;;
esac

echo "== mkdocs build --strict"
site=$(mktemp -d)
NO_MKDOCS_2_WARNING=1 mkdocs build --strict --site-dir "$site"
rm -rf "$site"
