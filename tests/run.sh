#!/usr/bin/env bash
# The README's test command after install-deps.sh: configure, build and test the release preset
# (cmake --workflow), then print why tests were skipped and the counts (tests/summary.py), and
# check that the tests left no Fast DDS file in /dev/shm (the kill tests clean up after
# themselves). Exits with the workflow's status, or 1 if files were left.
set -uo pipefail
cd "$(dirname "$0")/.."

# Fast DDS's shared-memory files (transport ports and segments, their locks and mutexes,
# data-sharing segments).
fastdds_shm_files() {
  ls /dev/shm 2>/dev/null | grep -E '^(fastrtps_|fast_datasharing_|sem\.fastrtps_)' | sort
}
shm_before=$(fastdds_shm_files)

start=$(date +%s)
cmake --workflow --preset release
status=$?
python3 tests/summary.py build/release --since "$start" || true

# New files that no live process maps are what a test left behind.
left=$(comm -13 <(echo "$shm_before") <(fastdds_shm_files) | while read -r f; do
  [[ -n "$f" ]] && ! grep -qsF "/dev/shm/$f" /proc/[0-9]*/maps && echo "$f"
done)
if [[ -n "$left" ]]; then
  echo "tests: Fast DDS files left in /dev/shm that no process maps ($(echo "$left" | wc -l)):"
  echo "$left" | sed 's/^/  /'
  status=1
else
  echo "tests: /dev/shm as found (no Fast DDS file left)"
fi
exit $status
