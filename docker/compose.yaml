# N heredity workers on this host, and optionally the master beside them. From the repository root:
#   export HEREDITY_TOKEN=$(head -c 32 /dev/urandom | base64)     # the shared token (never on a command line)
#   WORKERS=4 docker compose -f docker/compose.yaml up -d --build
#   docker compose -f docker/compose.yaml --profile master up --build master    # a study on those workers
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
    command: ["serve", "--listen", "0.0.0.0:50051", "--metrics", "0.0.0.0:9090"]
    environment:
      RUST_LOG: ${RUST_LOG:-info}
      # The worker and the master read the token from this variable.
      HEREDITY_TOKEN: ${HEREDITY_TOKEN:?export HEREDITY_TOKEN first (see the top of this file)}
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

  # The master, only with --profile master: a study (or any master command) on the workers above, found
  # through compose's DNS (the service name resolves to every replica). Databases go to the volume
  # heredity-data; copy them out with `docker compose -f docker/compose.yaml cp master:/data/study ./study`.
  master:
    profiles: ["master"]
    image: heredity-master:${TAG:-latest}
    build:
      context: ..
      dockerfile: docker/Dockerfile.master
      args:
        FEATURES: ${FEATURES:-}
    command:
      - study
      - --config
      - /opt/heredity/experiments/paper-study.toml
      - --out
      - /data/study
      - --scale
      - ${SCALE:-smoke}
      - --worker
      - dns:///worker:50051
      - --metrics
      - 0.0.0.0:9090
    environment:
      RUST_LOG: ${RUST_LOG:-info}
      HEREDITY_TOKEN: ${HEREDITY_TOKEN:?export HEREDITY_TOKEN first (see the top of this file)}
    volumes:
      - heredity-data:/data
    depends_on:
      - worker
    # Killed or stopped at any point, the same command continues where it stopped.
    restart: on-failure

volumes:
  heredity-data: {}
