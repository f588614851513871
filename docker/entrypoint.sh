#!/bin/sh
# rwbc-entrypoint: start one rwbc program by name inside the image.
#
#   IMAGE service [ARGS...]        rwbc-service
#   IMAGE plant [ARGS...]          rwbc-plant (e.g. plant --lockstep)
#   IMAGE goal|cmd|echo|... ARGS   the client rwbc-<name>; rwbc-<name> works too
#   IMAGE help                     this text and the programs in the image
#   IMAGE shell                    /bin/bash, for debugging
#
# Environment:
#   FASTRTPS_DEFAULT_PROFILES_FILE  DDS profile (default /opt/rwbc/config/dds/loopback.xml;
#                                   /opt/rwbc/config/dds/lan.xml for a real robot network)
# The DDS domain is each program's --domain option.
set -eu

usage() {
  sed -n '2,13s/^# \{0,1\}//p' "$0"
  echo
  echo "programs:"
  for p in /usr/local/bin/rwbc-*; do
    n=${p##*/}
    [ "$n" = rwbc-entrypoint ] || echo "  ${n#rwbc-}"
  done
}

name=${1:-help}
[ $# -gt 0 ] && shift

case "$name" in
  help | -h | --help) usage; exit 0 ;;
  shell) exec /bin/bash "$@" ;;
  rwbc-*) program=$name ;;
  *) program=rwbc-$name ;;
esac

if [ "$program" = rwbc-entrypoint ] || ! command -v "$program" >/dev/null 2>&1; then
  echo "rwbc-entrypoint: no program '$name' in this image; try 'help'" >&2
  exit 127
fi

profile=${FASTRTPS_DEFAULT_PROFILES_FILE:-/opt/rwbc/config/dds/loopback.xml}
if [ ! -r "$profile" ]; then
  echo "rwbc-entrypoint: FASTRTPS_DEFAULT_PROFILES_FILE=$profile is not a readable file" >&2
  exit 2
fi
export FASTRTPS_DEFAULT_PROFILES_FILE="$profile"

exec "$program" "$@"
