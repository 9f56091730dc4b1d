# docker compose -f deploy/compose.yaml up --build
services:
  vantaged:
    build:
      context: ..
    image: vantage:dev
    ports:
      - "127.0.0.1:50051:50051"
    volumes:
      - vantage-data:/var/lib/vantage
    command: ["--workers", "2", "--log-level", "info"]
    stop_grace_period: 15s
    restart: unless-stopped
volumes:
  vantage-data:
