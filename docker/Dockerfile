# rwbc image: rwbc-service, rwbc-plant and the command-line clients in one runtime image.
#
#   docker build -f docker/Dockerfile -t rwbc .                       (public debian:bookworm)
#   podman --runtime runc build --network=host --format docker \
#     --build-arg BASE=localhost/rwbc-base:bookworm -f docker/Dockerfile -t rwbc .
#
#   docker run --rm --network=host --ipc=host rwbc plant --lockstep
#   docker run --rm --network=host --ipc=host rwbc service
#   docker run --rm --network=host --ipc=host rwbc echo rwbc/status --count 1
#
# Build context: the repository root (see .dockerignore). BASE is any Debian 12 image.
ARG BASE=debian:bookworm

# ---------------------------------------------------------------------------------------------
# build: compilers and -dev packages, the release preset without tests and benchmarks.
FROM ${BASE} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8
# The package list first and alone, so a source change does not reinstall the packages.
COPY docker/install-deps.sh /usr/local/sbin/rwbc-install-deps
RUN rwbc-install-deps && rm -rf /var/lib/apt/lists/*

# The sources live at /opt/rwbc in this stage: the programs compile in <source>/config as their
# default configuration directory, and the runtime stage links /opt/rwbc/config to the installed
# copy, so the compiled-in defaults resolve there too.
WORKDIR /opt/rwbc
COPY . /opt/rwbc
ARG RWBC_BUILD_JOBS=
RUN cmake --preset release -DRWBC_BUILD_TESTS=OFF -DRWBC_BUILD_BENCHMARKS=OFF \
      -DCMAKE_INSTALL_PREFIX=/usr/local \
 && cmake --build --preset release --target rwbc_shipped ${RWBC_BUILD_JOBS:+--parallel ${RWBC_BUILD_JOBS}} \
 && DESTDIR=/stage cmake --install build/release --strip \
 && ls -l /stage/usr/local/bin

# ---------------------------------------------------------------------------------------------
# runtime: shared libraries only, the programs, config/, a non-root user.
FROM ${BASE} AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8
COPY docker/install-deps.sh /usr/local/sbin/rwbc-install-deps
RUN rwbc-install-deps --runtime \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/rwbc --create-home \
      --shell /usr/sbin/nologin rwbc

COPY --from=build /stage/usr/local/ /usr/local/
COPY docker/entrypoint.sh /usr/local/bin/rwbc-entrypoint
RUN mkdir -p /opt/rwbc && ln -s /usr/local/share/rwbc/config /opt/rwbc/config \
 && chmod 0755 /usr/local/bin/rwbc-entrypoint \
 && for p in /usr/local/bin/rwbc-*; do \
      if ldd "$p" 2>/dev/null | grep -q 'not found'; then \
        echo "runtime image: $p misses shared libraries (fix install-deps.sh --runtime):"; \
        ldd "$p" | grep 'not found'; exit 1; \
      fi; \
    done

# Everything stays on this host unless the deployment mounts or selects another profile
# (e.g. FASTRTPS_DEFAULT_PROFILES_FILE=/opt/rwbc/config/dds/lan.xml).
ENV FASTRTPS_DEFAULT_PROFILES_FILE=/opt/rwbc/config/dds/loopback.xml
USER rwbc
WORKDIR /var/lib/rwbc
ENTRYPOINT ["/usr/local/bin/rwbc-entrypoint"]
CMD ["help"]
