#!/usr/bin/env bash
# Fails if a production function in service/, plant/ or idl/ is longer than the line threshold
# (clang-tidy's readability-function-size over the build's compile_commands.json): functions
# should read in one screen.
# Usage: check_function_size.sh <source dir> <build dir> [threshold]
set -uo pipefail
src=$1
build=$2
threshold=${3:-80}
if ! command -v clang-tidy >/dev/null; then
  echo "clang-tidy not found (docker/install-deps.sh installs it)" >&2
  exit 1
fi
if [[ ! -f $build/compile_commands.json ]]; then
  echo "$build/compile_commands.json missing (CMAKE_EXPORT_COMPILE_COMMANDS)" >&2
  exit 1
fi
cd "$src"
mapfile -t files < <(git ls-files 'service/*.cpp' 'plant/*.cpp' 'idl/*.cpp' 2>/dev/null ||
  find service plant idl -name '*.cpp')
config="{CheckOptions: [{key: readability-function-size.LineThreshold, value: $threshold}]}"
report=$(printf '%s\n' "${files[@]}" |
  xargs -P2 -n6 clang-tidy -p "$build" --quiet -checks='-*,readability-function-size' \
    -config="$config" 2>/dev/null |
  grep -A3 'warning: function' | grep -E 'warning: function|note: [0-9]+ lines' | sort -u)
if [[ -n $report ]]; then
  echo "functions longer than $threshold lines:"
  echo "$report"
  exit 1
fi
echo "${#files[@]} files: no function longer than $threshold lines"
