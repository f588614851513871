#!/usr/bin/env bash
# Fails if a source file outside config/robots/ and tests/ names a joint or link of a robot whose
# URDF a package ships (config/robots/*/*.urdf): what is particular to a robot lives in its
# package. Not counted: names of four characters or fewer, "world" (every planner's frame) and
# "torso_frame" (also the model.yaml key of that name).
# Usage: check_robot_names.sh <source dir>
set -uo pipefail
cd "$1" || exit 1
mapfile -t urdfs < <(git ls-files 'config/robots/*.urdf')
if ((${#urdfs[@]} == 0)); then
  echo "no URDF in config/robots"
  exit 1
fi
names=$(sed -n 's/.*<\(joint\|link\) name="\([A-Za-z0-9_]*\)".*/\2/p' "${urdfs[@]}" | sort -u |
  awk 'length($0) > 4 && $0 != "world" && $0 != "torso_frame"')
count=$(echo "$names" | wc -l)
mapfile -t files < <(git ls-files | grep -vE '^(config/robots|tests|docs)/' |
  grep -E '\.(c|h|cpp|hpp|py|sh|idl|cmake)$|(^|/)CMakeLists\.txt$')
hits=$(printf '%s\n' "${files[@]}" | xargs grep -nwF -f <(echo "$names") 2>/dev/null)
if [[ -n "$hits" ]]; then
  echo "$hits"
  echo "source files name joints or links of a shipped robot (move the fact into its package)"
  exit 1
fi
echo "${#files[@]} source files name none of the $count joints and links of ${urdfs[*]}"
