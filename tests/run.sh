#!/usr/bin/env bash
# The README's test command after install-deps.sh: configure, build and test the release preset
# (cmake --workflow), then print why tests were skipped and the counts (tests/summary.py).
# Exits with the workflow's status.
set -uo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
cmake --workflow --preset release
status=$?
python3 tests/summary.py build/release --since "$start" || true
exit $status
