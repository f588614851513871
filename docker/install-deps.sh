#!/usr/bin/env bash
# The one list of Debian 12 packages rwbc needs to build, test and run.
# Non-interactive and idempotent; runs `apt-get update` once. Used by the README,
# .ci/run and docker/Dockerfile.
#
#   docker/install-deps.sh            build + test + run (default)
#   docker/install-deps.sh --runtime  only the shared libraries the binaries need
set -euo pipefail

runtime_packages=(
  libfastrtps2.9 libfastcdr1 libtinyxml2-9
  liburdfdom-model3.0 liburdfdom-world3.0
  libode8 libyaml-cpp0.7 libspdlog1.10 libfmt9
  libddsc0debian
  ca-certificates
)

build_packages=(
  build-essential cmake ninja-build pkg-config git
  clang-format clang-tidy
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  cyclonedds-dev cyclonedds-tools
  libeigen3-dev libfcl-dev libccd-dev liburdfdom-dev liburdfdom-headers-dev libtinyxml2-dev
  libode-dev libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev libqhull-dev
  python3 python3-matplotlib python3-numpy
  iproute2 procps
  # container system test (tests/system): podman with runc (crun fails on these hosts' cgroups)
  podman buildah runc debootstrap python3-yaml
)

mode=${1:-all}
case "$mode" in
  --runtime) packages=("${runtime_packages[@]}") ;;
  all | --all) packages=("${build_packages[@]}" "${runtime_packages[@]}") ;;
  *) echo "usage: $0 [--runtime]" >&2; exit 2 ;;
esac

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps.sh: must run as root (apt-get install)" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages present"
  exit 0
fi

export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps.sh: installed ${#missing[@]} packages: ${missing[*]}"
