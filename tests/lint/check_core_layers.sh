#!/usr/bin/env bash
# Fails if a file of rwbc::core includes a core header from a layer above its own. The layers,
# lowest first; a file may include headers of its own folder and of lower layers only, so folders
# on one line (peers) do not include each other:
#   model common      the rigid-body model; numbers without a robot (parameters, damping, ...)
#   tasks             what every task shares and one file pair per task
#   collision base    the collision tasks; the mobile base's admittance
#   controller        the task table and the controller that runs the step
# Every file of service/core/include/rwbc/core and service/core/src stands in one of these folders.
# Usage: check_core_layers.sh <source dir>
set -uo pipefail
cd "$1/service/core" || exit 1
declare -A rank=([model]=0 [common]=0 [tasks]=1 [collision]=2 [base]=2 [controller]=3)
failures=0
checked=0
while IFS= read -r file; do
  rel=${file#include/rwbc/core/}
  rel=${rel#src/}
  folder=${rel%%/*}
  if [[ "$rel" != */* || -z "${rank[$folder]+x}" ]]; then
    echo "$file: not in a layer folder (${!rank[*]})"
    failures=$((failures + 1))
    continue
  fi
  checked=$((checked + 1))
  while IFS= read -r used; do
    if [[ -z "${rank[$used]+x}" ]]; then
      echo "$file: includes rwbc/core/$used/, which is no layer"
      failures=$((failures + 1))
    elif [[ "$used" != "$folder" && ${rank[$used]} -ge ${rank[$folder]} ]]; then
      echo "$file: $folder/ (layer ${rank[$folder]}) includes $used/ (layer ${rank[$used]})"
      failures=$((failures + 1))
    fi
  done < <(sed -n 's|^#include "rwbc/core/\([a-z_]*\)/.*|\1|p' "$file")
done < <(git ls-files include/rwbc/core src)
if ((checked == 0)); then
  echo "no core files found"
  exit 1
fi
if ((failures > 0)); then
  echo "$failures include(s) against the layers"
  exit 1
fi
echo "$checked core files, every include downwards or within its layer"
