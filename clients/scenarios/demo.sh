#!/bin/sh
# The main job (README command (1)): start rwbc-plant (lock-step) and rwbc-service on a private
# DDS domain with the loopback profile, run the reach-and-return scenario with the clients,
# print the summary (goal reached or not, final errors, loop figures), write the plots to the
# folder named in the output, and stop every process cleanly.
#
# Usage: clients/scenarios/demo.sh [BUILD_DIR] [run_scenario.py options...]
#   BUILD_DIR defaults to build/release. Extra options go to run_scenario.py, e.g.
#   clients/scenarios/demo.sh build/release fig14 fig16 fig17
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build=${1:-$root/build/release}
[ $# -gt 0 ] && shift
case "$build" in /*) ;; *) build=$(pwd)/$build ;; esac
for exe in rwbc-plant rwbc-service rwbc-cmd rwbc-goal rwbc-echo rwbc-record rwbc-push; do
  if [ ! -x "$build/bin/$exe" ]; then
    echo "demo.sh: error: $build/bin/$exe is missing: build first (cmake --build --preset release)" >&2
    exit 1
  fi
done
export FASTRTPS_DEFAULT_PROFILES_FILE="$root/config/dds/loopback.xml"
if [ $# -eq 0 ]; then set -- reach-and-return; fi
# Debian's interpreter carries python3-matplotlib; a pyenv/venv python3 first on PATH may not.
python=python3
[ -x /usr/bin/python3 ] && python=/usr/bin/python3
exec "$python" "$here/run_scenario.py" --build-dir "$build" "$@"
