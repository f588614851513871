#!/usr/bin/env bash
# Container system test (ctest label `container`): builds the rwbc image with podman from a base
# image made here with debootstrap, runs rwbc-plant and rwbc-service in two containers, sends a
# TCP goal from a third and requires SUCCEEDED on rwbc/goal/status; then removes what it made.
#
#   tests/system/container_test.sh SOURCE_DIR [HOST_BIN_DIR]
#
# Network rule: every container uses the host network and host IPC with the loopback DDS profile
# and a domain id of its own (230..232 by default; the other tests use 10..229), so DDS stays on
# 127.0.0.1 (UDP; the loopback profile uses no shared memory). The only traffic off the machine
# is debootstrap's and apt's, to the Debian mirror configured in
# /etc/apt/sources.list.d/debian.sources (read here, never hard-coded).
#
# Environment:
#   RWBC_CONTAINER_KEEP=1         keep the base image and the build cache (faster repeated runs)
#   RWBC_CONTAINER_DOMAIN=N       DDS domain id (default 230 + pid % 3)
#   RWBC_CONTAINER_BASE_IMAGE     base image name (default localhost/rwbc-base:bookworm); used
#                                 as it is when it exists, else made with debootstrap
#   RWBC_CONTAINER_BUILD_TIMEOUT  seconds for the image build (default 2100)
#   RWBC_CONTAINER_RT_RUNTIME_US  real-time budget per second asked for the service container
#                                 (--cpu-rt-runtime) where the kernel groups real-time time by
#                                 cgroup (default 500000)
set -uo pipefail

if [ $# -lt 1 ] || [ ! -f "$1/docker/Dockerfile" ]; then
  echo "usage: $0 SOURCE_DIR [HOST_BIN_DIR]   (SOURCE_DIR holds docker/Dockerfile)" >&2
  exit 2
fi
SRC=$(cd "$1" && pwd)
HOST_BIN=${2:-}

T0=$(date +%s)
RUN_ID="$$-$T0"
KEEP=${RWBC_CONTAINER_KEEP:-0}
BASE_IMAGE=${RWBC_CONTAINER_BASE_IMAGE:-localhost/rwbc-base:bookworm}
IMAGE="localhost/rwbc:test-$RUN_ID"
DOMAIN=${RWBC_CONTAINER_DOMAIN:-$((230 + $$ % 3))}
BUILD_TIMEOUT=${RWBC_CONTAINER_BUILD_TIMEOUT:-2100}
PROFILE=/opt/rwbc/config/dds/loopback.xml
NAME_PREFIX="rwbc-test-$RUN_ID"
# crun fails on these hosts' cgroups; runc works. Podman's default ulimits are refused here.
PODMAN=(podman --runtime runc)
ULIMITS=(--ulimit nofile=1024:1024 --ulimit nproc=1024:1024)
RUN_FLAGS=(--network=host --ipc=host "${ULIMITS[@]}" -e "FASTRTPS_DEFAULT_PROFILES_FILE=$PROFILE")

WORK=$(mktemp -d /var/tmp/rwbc-container-test.XXXXXX) || { echo "FAIL: mktemp" >&2; exit 1; }
STEP="start"
BASE_CREATED=0
IMAGE_BUILT=0
IMAGE_SIZE=""
BUILD_SECONDS=""
CONTAINERS=()

elapsed() { local s=$(($(date +%s) - T0)); printf '%d:%02d' $((s / 60)) $((s % 60)); }
step() { STEP=$1; echo "=== [$(elapsed)] $1"; }
fail() {
  echo "FAIL [step: $STEP]: $*" >&2
  exit 1
}
# Last lines of a log file, indented, for a failure message.
show_log() { [ -f "$1" ] && tail -n "${2:-40}" "$1" | sed 's/^/    | /' >&2; }

cleanup() {
  local rc=$?
  trap - EXIT
  echo "=== [$(elapsed)] cleanup"
  local c killed=0
  for c in "${CONTAINERS[@]}"; do
    if [ "$rc" -ne 0 ]; then
      echo "--- last log lines of container $c:" >&2
      "${PODMAN[@]}" logs --tail 30 "$c" 2>&1 | sed 's/^/    | /' >&2
    fi
    "${PODMAN[@]}" stop -t 10 "$c" >/dev/null 2>&1
    [ "$("${PODMAN[@]}" inspect --format '{{.State.ExitCode}}' "$c" 2>/dev/null)" = 137 ] && killed=1
    "${PODMAN[@]}" rm -f "$c" >/dev/null 2>&1
  done
  # A killed Fast DDS process on loopback-shm.xml leaves its shared-memory files behind (host IPC:
  # they are ours); with the default profile there are none and this finds nothing.
  # rwbc-shm-clean, run here on the host (it sees the containers' pid namespaces), removes its
  # data-sharing segments and runs `fastdds shm clean`; the latter alone leaves the segments.
  if [ "$killed" = 1 ]; then
    if [ -n "$HOST_BIN" ] && [ -x "$HOST_BIN/rwbc-shm-clean" ]; then
      "$HOST_BIN/rwbc-shm-clean" --quiet || echo "warning: rwbc-shm-clean failed" >&2
    elif command -v fastdds >/dev/null; then
      fastdds shm clean >/dev/null 2>&1
    fi
  fi
  if [ "$IMAGE_BUILT" = 1 ]; then
    IMAGE_SIZE=$("${PODMAN[@]}" image inspect --format '{{.Size}}' "$IMAGE" 2>/dev/null)
    "${PODMAN[@]}" rmi -f "$IMAGE" >/dev/null 2>&1 || echo "warning: could not remove $IMAGE" >&2
  fi
  # Without RWBC_CONTAINER_KEEP the build ran with --layers=false: no cached layers to remove.
  if [ "$KEEP" != 1 ] && [ "$BASE_CREATED" = 1 ]; then
    "${PODMAN[@]}" rmi -f "$BASE_IMAGE" >/dev/null 2>&1 || echo "warning: could not remove $BASE_IMAGE" >&2
  fi
  rm -rf "$WORK"
  echo "--- report"
  [ -n "$IMAGE_SIZE" ] && echo "runtime image size: $IMAGE_SIZE bytes ($((IMAGE_SIZE / 1000000)) MB)"
  [ -n "$BUILD_SECONDS" ] && echo "image build: $((BUILD_SECONDS / 60)) min $((BUILD_SECONDS % 60)) s"
  local total=$(($(date +%s) - T0))
  echo "container test took $((total / 60)) min $((total % 60)) s ($(awk "BEGIN{printf \"%.1f\", $total/60}") minutes)"
  if [ "$rc" -eq 0 ]; then echo "container test: PASSED"; else echo "container test: FAILED in step '$STEP'"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Runs a client in a third, short-lived container: client NAME ARGS... (stdout+stderr to the log).
client() {
  local name="$NAME_PREFIX-client-$1"
  shift
  "${PODMAN[@]}" run --rm --name "$name" "${RUN_FLAGS[@]}" "$IMAGE" "$@"
}

# docker/compose.yaml, checked and turned into shell commands: compose_sh check|health|demo.
# `check` validates the deployment rules; `health` and `demo` print the service's health check
# and the demo client's command with ${RWBC_DOMAIN:-0} set to this test's domain ($$ -> $).
compose_sh() {
  python3 - "$SRC/docker/compose.yaml" "$DOMAIN" "$1" <<'PY'
import sys, yaml
path, domain, what = sys.argv[1], sys.argv[2], sys.argv[3]
doc = yaml.safe_load(open(path))
services = doc.get("services", {})
def sub(text):
    return text.replace("${RWBC_DOMAIN:-0}", domain).replace("$$", "$")
if what == "check":
    errors = []
    for name in ("plant", "service", "demo"):
        s = services.get(name)
        if s is None:
            errors.append(f"no service '{name}'")
            continue
        if s.get("network_mode") != "host": errors.append(f"{name}: network_mode is not host")
        if s.get("ipc") != "host": errors.append(f"{name}: ipc is not host")
        env = s.get("environment") or {}
        if isinstance(env, list): env = dict(e.split("=", 1) for e in env)
        if "loopback.xml" not in str(env.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")):
            errors.append(f"{name}: FASTRTPS_DEFAULT_PROFILES_FILE does not default to loopback.xml")
    if "healthcheck" not in services.get("service", {}): errors.append("service: no healthcheck")
    for e in errors: print(e)
    sys.exit(1 if errors else 0)
if what == "health":
    test = services["service"]["healthcheck"]["test"]
    assert test[0] == "CMD-SHELL", "healthcheck is expected as CMD-SHELL"
    print(sub(test[1]))
elif what == "demo":
    demo = services["demo"]
    assert demo["entrypoint"][:1] == ["/bin/sh"], "demo is expected to run /bin/sh -ec SCRIPT"
    print(sub(demo["command"][0]))
PY
}

# True while container $1 runs.
running() { [ "$("${PODMAN[@]}" inspect --format '{{.State.Running}}' "$1" 2>/dev/null)" = true ]; }

# ---------------------------------------------------------------------------------------------
step "1/7 preflight"
[ "$(id -u)" -eq 0 ] || fail "must run as root (rootful podman)"
for tool in podman runc debootstrap tar python3; do
  command -v "$tool" >/dev/null || fail "'$tool' not found: run docker/install-deps.sh (it installs podman, runc, debootstrap)"
done
python3 -c "import yaml" 2>/dev/null || fail "python3-yaml missing (it reads docker/compose.yaml): run docker/install-deps.sh"
"${PODMAN[@]}" info >"$WORK/info.log" 2>&1 || { show_log "$WORK/info.log"; fail "podman --runtime runc info failed"; }
echo "source: $SRC; DDS domain $DOMAIN; image $IMAGE; work dir $WORK"

# ---------------------------------------------------------------------------------------------
step "2/7 base image $BASE_IMAGE"
if "${PODMAN[@]}" image exists "$BASE_IMAGE"; then
  echo "exists; using it"
else
  mirror=""
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    mirror=$(awk '$1 == "URIs:" { print $2; exit }' /etc/apt/sources.list.d/debian.sources)
  fi
  if [ -z "$mirror" ] && [ -f /etc/apt/sources.list ]; then
    mirror=$(awk '$1 == "deb" && $0 !~ /security/ { print $2; exit }' /etc/apt/sources.list)
  fi
  [ -n "$mirror" ] || fail "no Debian mirror found in /etc/apt/sources.list.d/debian.sources or /etc/apt/sources.list"
  echo "debootstrap --variant=minbase bookworm from $mirror"
  root="$WORK/rootfs"
  if ! timeout 900 debootstrap --variant=minbase bookworm "$root" "$mirror" >"$WORK/debootstrap.log" 2>&1; then
    show_log "$WORK/debootstrap.log"
    fail "debootstrap failed (log above)"
  fi
  # apt in the image uses the host's sources (same mirror, updates and security suites) and the
  # host's Acquire::Check-* settings (a snapshot mirror serves Release files past Valid-Until).
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/debian.sources"
    rm -f "$root/etc/apt/sources.list"
  fi
  apt-config dump 2>/dev/null | grep -E '^Acquire::Check-(Valid-Until|Date) ' \
    >"$root/etc/apt/apt.conf.d/99rwbc-host-mirror" || rm -f "$root/etc/apt/apt.conf.d/99rwbc-host-mirror"
  rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
  if ! tar -C "$root" -c . | "${PODMAN[@]}" import - "$BASE_IMAGE" >"$WORK/import.log" 2>&1; then
    show_log "$WORK/import.log"
    fail "podman import failed"
  fi
  BASE_CREATED=1
  rm -rf "$root"
fi

# ---------------------------------------------------------------------------------------------
step "3/7 podman build (docker/Dockerfile, release preset; compiles the project)"
b0=$(date +%s)
layers=false
[ "$KEEP" = 1 ] && layers=true
if ! timeout "$BUILD_TIMEOUT" "${PODMAN[@]}" build --network=host "${ULIMITS[@]}" --layers="$layers" \
    --format docker --build-arg "BASE=$BASE_IMAGE" \
    -f "$SRC/docker/Dockerfile" -t "$IMAGE" "$SRC" >"$WORK/build.log" 2>&1; then
  show_log "$WORK/build.log" 60
  fail "podman build failed or took more than $BUILD_TIMEOUT s (last lines of the build log above)"
fi
IMAGE_BUILT=1
"${PODMAN[@]}" image exists "$IMAGE" || { show_log "$WORK/build.log" 30; fail "podman build ended without the image $IMAGE"; }
BUILD_SECONDS=$(($(date +%s) - b0))
echo "built in $((BUILD_SECONDS / 60)) min $((BUILD_SECONDS % 60)) s"

# ---------------------------------------------------------------------------------------------
step "4/7 image contents"
user=$("${PODMAN[@]}" image inspect --format '{{.Config.User}}' "$IMAGE")
[ -n "$user" ] && [ "$user" != root ] && [ "$user" != 0 ] || fail "the image runs as '${user:-root}', expected a non-root user"
uid=$("${PODMAN[@]}" run --rm "${RUN_FLAGS[@]}" --entrypoint /usr/bin/id "$IMAGE" -u)
[ "$uid" != 0 ] || fail "processes in the image run as uid 0"
"${PODMAN[@]}" run --rm "${RUN_FLAGS[@]}" "$IMAGE" help >"$WORK/help.log" 2>&1 || { show_log "$WORK/help.log"; fail "'IMAGE help' failed"; }
missing=()
for p in plant service goal echo cmd; do
  grep -qx "  $p" "$WORK/help.log" || missing+=("rwbc-$p")
done
echo "programs in the image: $(sed -n '/^programs:/,$p' "$WORK/help.log" | tail -n +2 | tr -d ' ' | tr '\n' ' ')"
"${PODMAN[@]}" run --rm "${RUN_FLAGS[@]}" "$IMAGE" plant --help >"$WORK/plant-help.log" 2>&1 ||
  { show_log "$WORK/plant-help.log"; fail "'IMAGE plant --help' failed (rwbc-plant does not start in the image)"; }
"${PODMAN[@]}" run --rm "${RUN_FLAGS[@]}" "$IMAGE" no-such-program >/dev/null 2>&1 &&
  fail "the entrypoint accepted an unknown program name"
compose_sh check >"$WORK/compose.log" 2>&1 || { show_log "$WORK/compose.log"; fail "docker/compose.yaml breaks the deployment rules (above)"; }
echo "docker/compose.yaml: plant, service, demo; host network and IPC; loopback profile; health check"
for p in plant echo; do
  printf '%s\n' "${missing[@]}" | grep -qx "rwbc-$p" && fail "rwbc-$p is not in the image (needed by every later step)"
done

# ---------------------------------------------------------------------------------------------
# Alone, in real time (a lock-step plant publishes nothing until a commander appears).
step "5/7 plant container alone (real-time clock, domain $DOMAIN)"
plant="$NAME_PREFIX-plant-rt"
"${PODMAN[@]}" run -d --name "$plant" "${RUN_FLAGS[@]}" "$IMAGE" plant --domain "$DOMAIN" >/dev/null ||
  fail "could not start the plant container"
CONTAINERS+=("$plant")
# A client container sees the plant's sensor samples: DDS between containers over loopback UDP.
if ! client echo-sensors echo plant/sensors --count 3 --timeout 30 --domain "$DOMAIN" >"$WORK/sensors.log" 2>&1; then
  show_log "$WORK/sensors.log"
  running "$plant" || fail "the plant container exited (its log is below)"
  fail "no rwbc/plant/sensors sample reached a client container within 30 s"
fi
[ "$(grep -c '^{' "$WORK/sensors.log")" -ge 3 ] || { show_log "$WORK/sensors.log"; fail "rwbc-echo printed fewer than 3 sensor samples"; }
echo "a client container received 3 rwbc/plant/sensors samples"
if [ -n "$HOST_BIN" ] && [ -x "$HOST_BIN/rwbc-echo" ]; then
  # The host's own build sees the container too (same host network), as root, not the image's
  # user: loopback.xml shares nothing in /dev/shm, so the users need not match (with
  # loopback-shm.xml they must: data-sharing segments are opened read-write by both sides).
  FASTRTPS_DEFAULT_PROFILES_FILE="$SRC/config/dds/loopback.xml" \
    timeout 60 "$HOST_BIN/rwbc-echo" plant/sensors --count 1 --timeout 30 --domain "$DOMAIN" \
    >"$WORK/host-sensors.log" 2>&1 || { show_log "$WORK/host-sensors.log"; fail "the host's rwbc-echo saw no sensor sample from the plant container"; }
  echo "the host's rwbc-echo received a rwbc/plant/sensors sample"
fi

# DDS sockets of the plant: UDP bound to loopback only (the profile in the image took effect).
pid=$("${PODMAN[@]}" inspect --format '{{.State.Pid}}' "$plant")
if command -v ss >/dev/null && [ -n "$pid" ] && [ "$pid" != 0 ]; then
  ss -H -uanp 2>/dev/null | grep "pid=$pid," >"$WORK/sockets.log"
  [ -s "$WORK/sockets.log" ] || fail "no UDP socket of the plant process (pid $pid) found"
  if awk '{ print $4 }' "$WORK/sockets.log" | grep -qv '^127\.0\.0\.1:'; then
    show_log "$WORK/sockets.log"
    fail "the plant binds UDP sockets outside 127.0.0.1: the loopback profile is not in effect"
  fi
  echo "plant UDP sockets: $(wc -l <"$WORK/sockets.log"), all on 127.0.0.1"
fi

"${PODMAN[@]}" stop -t 15 "$plant" >/dev/null 2>&1
code=$("${PODMAN[@]}" inspect --format '{{.State.ExitCode}}' "$plant")
[ "$code" = 0 ] || fail "the plant container exited with $code after SIGTERM (expected a clean exit 0)"

# ---------------------------------------------------------------------------------------------
# Lock-step plant with the service, as the integration tests run them: deterministic on a
# loaded machine.
step "6/7 lock-step plant and service containers, TCP goal from a client container"
plant="$NAME_PREFIX-plant"
"${PODMAN[@]}" run -d --name "$plant" "${RUN_FLAGS[@]}" "$IMAGE" plant --lockstep --domain "$DOMAIN" >/dev/null ||
  fail "could not start the lock-step plant container"
CONTAINERS+=("$plant")
for p in service goal cmd; do
  printf '%s\n' "${missing[@]}" | grep -qx "rwbc-$p" &&
    fail "rwbc-$p is not in the image: the plant works in a container, but the goal round trip needs rwbc-service, rwbc-cmd and rwbc-goal (missing: ${missing[*]})"
done
service="$NAME_PREFIX-service"
# SCHED_FIFO for the control thread (service.yaml: control_thread.priority 50) needs CAP_SYS_NICE
# in the container and, where the kernel groups real-time time by cgroup (CONFIG_RT_GROUP_SCHED on
# cgroup v1), a real-time budget for the container's cgroup, which podman can give only out of
# its parent cgroup's budget. chrt in the image, as the image's user, finds out which flags work
# here; the service must then log that its control thread runs on SCHED_FIFO. Where none work it
# must say that SCHED_FIFO was refused and run on (README: "Real-time scheduling in a container").
RT_RUNTIME=${RWBC_CONTAINER_RT_RUNTIME_US:-500000}
RT_FLAGS=()
rt_how="none: SCHED_FIFO refused in a container here"
for flags in "--cap-add=SYS_NICE --cpu-rt-runtime=$RT_RUNTIME" "--cap-add=SYS_NICE"; do
  # shellcheck disable=SC2086 # the flags are words
  if "${PODMAN[@]}" run --rm "${RUN_FLAGS[@]}" $flags --entrypoint /usr/bin/chrt "$IMAGE" \
      -f 50 /bin/true >"$WORK/rt_probe.log" 2>&1; then
    read -r -a RT_FLAGS <<<"$flags"
    rt_how="$flags"
    break
  fi
  echo "SCHED_FIFO probe with $flags: $(tail -n 1 "$WORK/rt_probe.log" | head -c 200)"
done
echo "SCHED_FIFO in the service container: $rt_how"
# The service's 30 ms sensor watchdog is the real robot's; a lock-step plant on a loaded CI machine
# pauses longer than that between steps (a stall FAULTed one run mid-goal), so the test allows 2 s,
# as the integration tests do.
"${PODMAN[@]}" run -d --name "$service" "${RUN_FLAGS[@]}" "${RT_FLAGS[@]}" "$IMAGE" service --domain "$DOMAIN" --watchdog-ms 2000 >/dev/null ||
  fail "could not start the service container"
CONTAINERS+=("$service")
if ! client status echo status --count 1 --timeout 60 --domain "$DOMAIN" >"$WORK/status.log" 2>&1; then
  show_log "$WORK/status.log"
  running "$service" || fail "the service container exited (its log is below)"
  fail "no rwbc/status sample from the service container within 60 s"
fi
echo "rwbc/status: $(head -c 300 "$WORK/status.log")"
"${PODMAN[@]}" logs "$service" >"$WORK/service.log" 2>&1
if [ ${#RT_FLAGS[@]} -gt 0 ]; then
  grep -q "control thread: SCHED_FIFO, priority 50" "$WORK/service.log" ||
    { show_log "$WORK/service.log"; fail "chrt got SCHED_FIFO with $rt_how, but the service did not log its control thread on SCHED_FIFO 50"; }
  echo "service: $(grep -o "control thread: SCHED_FIFO, priority 50" "$WORK/service.log") ($rt_how)"
else
  grep -q "control_thread.priority 50: SCHED_FIFO refused" "$WORK/service.log" ||
    { show_log "$WORK/service.log"; fail "SCHED_FIFO is refused here, but the service did not say so"; }
  echo "service: $(grep -o "control_thread.priority 50: SCHED_FIFO refused ([^)]*)" "$WORK/service.log"), runs on"
fi
# The compose file's health check, run inside the service container as the engine would: it
# passes once the service sees the plant (plant_link_ok) and is not in FAULT.
health=$(compose_sh health) || fail "could not read the health check from docker/compose.yaml"
healthy=no
for _ in $(seq 1 30); do
  if "${PODMAN[@]}" exec "$service" /bin/sh -c "$health" >"$WORK/health.log" 2>&1; then
    healthy=yes
    break
  fi
  running "$service" || break
  sleep 2
done
if [ "$healthy" = no ]; then
  client last-status cmd status --json --timeout 5 --domain "$DOMAIN" >>"$WORK/health.log" 2>&1
  show_log "$WORK/health.log"
  running "$service" || fail "the service container exited (its log is below)"
  fail "the compose health check did not pass within about 2 minutes (no plant link, or FAULT): $health"
fi
echo "compose health check passes (plant link up, not FAULT)"
if ! client activate cmd activate --timeout 60 --domain "$DOMAIN" >"$WORK/activate.log" 2>&1; then
  show_log "$WORK/activate.log"
  fail "rwbc-cmd activate failed (the service did not reach ACTIVE)"
fi
echo "activate: $(tail -n 1 "$WORK/activate.log")"
# The compose file's demo client (activate, 10 cm up and back), in a third container.
demo_cmd=$(compose_sh demo) || fail "could not read the demo command from docker/compose.yaml"
if ! "${PODMAN[@]}" run --rm --name "$NAME_PREFIX-client-demo" "${RUN_FLAGS[@]}" --entrypoint /bin/sh \
    "$IMAGE" -ec "$demo_cmd" >"$WORK/demo.log" 2>&1; then
  show_log "$WORK/demo.log"
  fail "the compose demo client failed: $demo_cmd"
fi
echo "compose demo client succeeded"
# 5 cm up with the right TCP in 1 s, relative to its current pose from rwbc/state.
if ! client goal goal tcp --tcp right --position 0 0 0.05 --relative --duration 1 --timeout 60 \
    --json --domain "$DOMAIN" >"$WORK/goal.log" 2>&1; then
  show_log "$WORK/goal.log"
  fail "rwbc-goal tcp did not end in SUCCEEDED (exit code other than 0; its output is above)"
fi
grep -q '"status":"SUCCEEDED"' "$WORK/goal.log" ||
  { show_log "$WORK/goal.log"; fail "rwbc-goal exited 0 but printed no SUCCEEDED GoalStatus"; }
echo "goal: $(grep '"status":"SUCCEEDED"' "$WORK/goal.log" | tail -n 1 | head -c 300)"
running "$plant" || fail "the plant container died during the goal"
running "$service" || fail "the service container died during the goal"

# ---------------------------------------------------------------------------------------------
step "7/7 clean stop"
for c in "$service" "$plant"; do
  "${PODMAN[@]}" stop -t 15 "$c" >/dev/null 2>&1
  code=$("${PODMAN[@]}" inspect --format '{{.State.ExitCode}}' "$c")
  [ "$code" = 0 ] || fail "container $c exited with $code after SIGTERM (expected a clean exit 0)"
done
echo "service and plant stopped cleanly on SIGTERM"
exit 0
