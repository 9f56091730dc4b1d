# syntax=docker/dockerfile:1
# Multi-stage build of vantaged + the vantage CLI on Debian 12.
# Build stage: the same package list as scripts/install-deps.
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps scripts/deps.txt scripts/
RUN scripts/install-deps && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVANTAGE_NO_CCACHE=ON \
 && cmake --build /build -j2 --target vantaged vantage

# Runtime stage: shared libraries only, non-root, data dir as a volume.
FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libabsl20220623 libsqlite3-0 libspdlog1.10 libfmt9 \
      libproj25 proj-data libssl3 libembree3-3 libompl16 \
      libpcl-common1.13 libpcl-features1.13 libpcl-filters1.13 libpcl-io1.13 libpcl-kdtree1.13 \
      libpcl-octree1.13 libpcl-sample-consensus1.13 libpcl-search1.13 libpcl-surface1.13 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /var/lib/vantage --shell /usr/sbin/nologin vantage \
 && mkdir -p /var/lib/vantage && chown vantage:vantage /var/lib/vantage
COPY --from=build /build/server/vantaged /build/clients/cli/vantage /usr/local/bin/
USER vantage
VOLUME ["/var/lib/vantage"]
EXPOSE 50051
ENV VANTAGE_SERVER=127.0.0.1:50051
HEALTHCHECK --interval=10s --timeout=5s --start-period=10s --retries=3 \
  CMD ["vantage", "--timeout", "3", "health"]
# SIGTERM: vantaged stops accepting, re-queues running jobs and closes the
# store; give it --shutdown-grace-ms plus a little.
STOPSIGNAL SIGTERM
ENTRYPOINT ["vantaged", "--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/vantage"]
CMD ["--workers", "2"]
