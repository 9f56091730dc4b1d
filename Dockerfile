# syntax=docker/dockerfile:1
# Multi-stage build of vantaged + the vantage CLI on Debian 12.
# Both stages install from the one package list, scripts/deps.txt, through
# scripts/install-deps (build stage: everything, as on a developer machine;
# runtime stage: the `runtime` packages only). Only the three list files are
# copied first, so the package layers stay cached while the sources change.
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/deps scripts/deps.txt scripts/install-deps scripts/
RUN scripts/install-deps all && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVANTAGE_NO_CCACHE=ON -DVANTAGE_DASHBOARD=OFF \
 && cmake --build /build -j2 --target vantaged vantage
# The dashboard is not built here (Debian 12's nodejs 18 is too old for
# Vite 8 and the build has no npm registry): the one `make build` left in
# the build context (clients/dashboard/dist) is taken if there is one, else
# the image serves none (docs/deploy.md). /dashboard exists either way, so
# the COPY below never fails.
RUN mkdir /dashboard \
 && if [ -f clients/dashboard/dist/index.html ]; then cp -R clients/dashboard/dist/. /dashboard/; fi

# Runtime stage: shared libraries only, non-root, data dir as a volume.
# tests/packaging/runtime_deps_test.sh checks that the runtime list covers
# every library the two binaries load.
FROM debian:bookworm-slim
# The name deploy/compose.yaml and deploy/k8s/ run it under (docker build -t
# vantage:dev .); tests/packaging/deploy_manifests_test.py checks they agree.
LABEL org.opencontainers.image.ref.name="vantage:dev"
COPY scripts/deps scripts/deps.txt scripts/install-deps /tmp/vantage-deps/
RUN /tmp/vantage-deps/install-deps runtime \
 && rm -rf /var/lib/apt/lists/* /tmp/vantage-deps \
 && useradd --system --uid 10001 --home-dir /var/lib/vantage --shell /usr/sbin/nologin vantage \
 && mkdir -p /var/lib/vantage && chown vantage:vantage /var/lib/vantage
COPY --from=build /build/server/vantaged /build/clients/cli/vantage /usr/local/bin/
# Where vantaged looks for the dashboard without --http-static-dir:
# ../share/vantage/dashboard from its bin/ (served at / with --http-listen).
COPY --from=build /dashboard /usr/local/share/vantage/dashboard
USER vantage
VOLUME ["/var/lib/vantage"]
# 50051: the API (--listen below); 8081: plaintext health only, when run
# with --health-listen 0.0.0.0:8081 (Kubernetes gRPC probes speak no TLS).
EXPOSE 50051 8081
ENV VANTAGE_SERVER=127.0.0.1:50051
# start-period: a quick_check after an unclean stop may take minutes.
HEALTHCHECK --interval=10s --timeout=5s --start-period=600s --retries=3 \
  CMD ["vantage", "--timeout", "3", "health"]
# SIGTERM: vantaged stops accepting, re-queues running jobs and closes the
# store; give it --shutdown-grace-ms plus a little.
STOPSIGNAL SIGTERM
# vantaged refuses plaintext or no auth beyond loopback unless --insecure is
# given (docs/security.md): a deployment adds --tls-cert/--tls-key and
# --tokens-file or --jwt-* (deploy/k8s), or says --insecure explicitly on a
# private network (deploy/compose.yaml).
ENTRYPOINT ["vantaged", "--listen", "0.0.0.0:50051", "--data-dir", "/var/lib/vantage"]
CMD ["--workers", "2"]
