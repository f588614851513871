# rwbc on one host: the ODE plant, the whole-body control service and a demo client.
#
#   docker compose -f docker/compose.yaml up --build        (docs/containers.md: podman, lan.xml)
#
# Host networking and the host's IPC namespace: with the default loopback profile every DDS
# sample stays on 127.0.0.1 (UDP, no shared memory), nothing multicasts, and planners running on
# the host (or in other host-network containers) see the same topics. The host IPC namespace
# matters only with loopback-shm.xml (Fast DDS's shared-memory segments in /dev/shm).
#
# Variables (shell environment or an .env file next to this one):
#   RWBC_IMAGE        image name                          (default rwbc:latest)
#   RWBC_BASE         base image for the build            (default debian:bookworm)
#   RWBC_DOMAIN       DDS domain id, 0..232               (default 0)
#   RWBC_DDS_PROFILE  profile path inside the container   (default the loopback profile;
#                     /opt/rwbc/config/dds/lan.xml for a real robot network)
name: rwbc

x-rwbc: &rwbc
  image: ${RWBC_IMAGE:-rwbc:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    args:
      BASE: ${RWBC_BASE:-debian:bookworm}
  network_mode: host
  ipc: host
  environment:
    FASTRTPS_DEFAULT_PROFILES_FILE: ${RWBC_DDS_PROFILE:-/opt/rwbc/config/dds/loopback.xml}
  ulimits:
    nofile: {soft: 1024, hard: 1024}
  stop_signal: SIGTERM
  stop_grace_period: 10s

services:
  # The robot stand-in: publishes rwbc/plant/sensors at 1 kHz of wall clock, reads
  # rwbc/plant/command, brakes while no command comes. Leave it out on a real robot.
  plant:
    <<: *rwbc
    command: ["plant", "--domain", "${RWBC_DOMAIN:-0}"]
    restart: unless-stopped

  # The controller: rwbc/plant/sensors in, rwbc/plant/command out, the public topics for clients.
  service:
    <<: *rwbc
    command: ["service", "--domain", "${RWBC_DOMAIN:-0}"]
    restart: unless-stopped
    depends_on:
      plant:
        condition: service_started
    healthcheck:
      # Healthy while rwbc/status (latched) says the plant (or robot) link is up and the mode is
      # not FAULT.
      test:
        - CMD-SHELL
        - >-
          s=$$(rwbc-echo status --count 1 --timeout 5 --domain ${RWBC_DOMAIN:-0}) &&
          printf '%s' "$$s" | grep -q '"plant_link_ok":true' &&
          ! printf '%s' "$$s" | grep -q '"mode":"FAULT"'
      interval: 10s
      timeout: 15s
      retries: 3
      start_period: 30s

  # Demo: once the service is healthy, activate it and move the right hand 10 cm up and back.
  demo:
    <<: *rwbc
    depends_on:
      service:
        condition: service_healthy
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - >-
        d=${RWBC_DOMAIN:-0};
        rwbc-cmd activate --domain $$d --timeout 30;
        rwbc-goal tcp --tcp right --position 0 0 0.10 --relative --duration 2 --domain $$d --timeout 30;
        rwbc-goal tcp --tcp right --position 0 0 -0.10 --relative --duration 2 --domain $$d --timeout 30;
        rwbc-echo state --count 1 --domain $$d --timeout 10
    restart: "no"
