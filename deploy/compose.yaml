# Two vantaged replicas over one PostgreSQL 15, sharing one data volume
# (scene payloads) - what deploy/k8s/ runs with a ReadWriteMany claim.
#
#   docker compose -f deploy/compose.yaml up --build
#
# Checked without a container engine by tests/packaging/deploy_manifests_test.py
# (images, ports, probes, volumes and flags against the Dockerfile and
# `vantaged --help`). Set POSTGRES_PASSWORD and VANTAGE_STORE in the
# environment (or an .env file next to this one) for anything but a trial.
name: vantage

x-vantaged: &vantaged
  build:
    context: ..
  image: vantage:dev
  environment:
    # The store URL: vantaged reads VANTAGE_STORE as --store. Host, port,
    # user and database are the postgres service's below.
    VANTAGE_STORE: ${VANTAGE_STORE:-postgresql://vantage:vantage-dev@postgres:5432/vantage}
  volumes:
    # Both replicas share the payload directory (docs/storage.md).
    - vantage-data:/var/lib/vantage
  # The ENTRYPOINT (Dockerfile) sets --listen 0.0.0.0:50051 and --data-dir.
  # Plaintext beyond loopback needs --insecure: the compose network is
  # private and the published ports below bind 127.0.0.1 only; use
  # deploy/k8s/ (TLS) for anything reachable from other machines.
  command: ["--workers", "2", "--log-level", "info", "--lease-seconds", "30",
            "--shutdown-grace-ms", "10000", "--insecure"]
  healthcheck:
    # gRPC health through the CLI in the image (VANTAGE_SERVER=127.0.0.1:50051).
    test: ["CMD", "vantage", "--timeout", "3", "health"]
    interval: 10s
    timeout: 5s
    retries: 3
    start_period: 60s
  depends_on:
    postgres:
      condition: service_healthy
  restart: unless-stopped
  # --shutdown-grace-ms (10 s) plus time to re-queue running jobs and close
  # the store; compose sends SIGKILL after this.
  stop_grace_period: 15s

services:
  postgres:
    image: postgres:15.10-bookworm
    environment:
      POSTGRES_USER: vantage
      POSTGRES_DB: vantage
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-vantage-dev}
    volumes:
      - pg-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-h", "127.0.0.1", "-p", "5432", "-U", "vantage", "-d", "vantage"]
      interval: 5s
      timeout: 3s
      retries: 10
      start_period: 30s
    restart: unless-stopped
    stop_grace_period: 30s

  vantaged-1:
    <<: *vantaged
    ports:
      - "127.0.0.1:50051:50051"

  vantaged-2:
    <<: *vantaged
    ports:
      - "127.0.0.1:50052:50051"

volumes:
  vantage-data:
  pg-data:
