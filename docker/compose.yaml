# N heredity workers on this host. From the repository root:
#   WORKERS=4 docker compose -f docker/compose.yaml up -d --build
# Each replica is limited to WORKER_CPUS cores, so its default concurrency (the cores it can see) adds up to
# no more than the machine has. Replicas take host ports from FIRST_PORT..LAST_PORT (keep at least WORKERS
# ports in the range); `docker compose -f docker/compose.yaml ps` shows which replica got which.
# Stop with `docker compose -f docker/compose.yaml down`: workers finish in-flight evaluations first.
name: heredity

services:
  worker:
    image: heredity-worker:${TAG:-latest}
    build:
      context: ..
      dockerfile: docker/Dockerfile.worker
      args:
        FEATURES: ${FEATURES:-}
    # Plaintext without a token (--insecure) is safe here only because the ports are published on the
    # host's loopback alone (below); see docs/remote.md for TLS and the token.
    command: ["serve", "--listen", "0.0.0.0:50051", "--insecure"]
    environment:
      RUST_LOG: ${RUST_LOG:-info}
    ports:
      - "127.0.0.1:${FIRST_PORT:-50051}-${LAST_PORT:-50082}:50051"
    deploy:
      replicas: ${WORKERS:-2}
      resources:
        limits:
          cpus: "${WORKER_CPUS:-1}"
    stop_signal: SIGTERM
    # Longest evaluation a request may ask for is 600 simulated seconds; in-flight work must finish.
    stop_grace_period: 10m
    restart: unless-stopped
