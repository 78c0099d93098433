#!/usr/bin/env bash
# CI: the Python package in a fresh virtual environment — `pip install ./python` (the README's
# command; maturin builds the extension in release mode into the workspace's target/, reusing the
# crates `cargo build --release` compiled), then its pytest suite, which also executes
# examples/python/quickstart.ipynb headless (nbclient). Run from .ci/run after the cargo steps
# (the tests compare with target/release/rehabtune).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Python package (pip install ./python, pytest, the notebook)"
venv=$(mktemp -d)/venv
python3 -m venv "$venv"
# maturin's build hook runs `maturin` from PATH: the venv's first.
export PATH="$venv/bin:$PATH"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.9.4,<2" numpy polars pyarrow pandas optuna \
  pytest nbclient nbformat ipykernel matplotlib
# No build isolation: the maturin just installed builds in the tree, so cargo reuses target/.
t0=$(date +%s)
"$venv/bin/python" -m pip install --no-build-isolation ./python
echo "pip install ./python: $(( $(date +%s) - t0 )) s"
"$venv/bin/python" -m ipykernel install --user --name rehabtune-ci >/dev/null
status=0
REHABTUNE_KERNEL=rehabtune-ci "$venv/bin/python" -m pytest -q python/tests || status=$?
if [ "$status" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
exit "$status"
