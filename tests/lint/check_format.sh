#!/usr/bin/env bash
# Fails if a tracked C or C++ file is not as clang-format (.clang-format) would write it.
# Usage: check_format.sh <source dir>
set -uo pipefail
cd "$1"
if ! command -v clang-format >/dev/null; then
  echo "clang-format not found (docker/install-deps.sh installs it)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.c' '*.h')
if ! clang-format --dry-run --Werror "${files[@]}"; then
  echo "run: clang-format -i on the files above"
  exit 1
fi
echo "${#files[@]} files formatted"
