# Unfold on Redis Streams with Docker Compose: one Redis (AOF, noeviction), one api replica that
# serves the HTTP API on :8080 and enqueues jobs on the stream unfold:jobs, and worker replicas
# (consumer group "workers") that solve them. From the repository root:
#   docker compose -f deploy/compose.yaml up --build --scale worker=4
# Checked statically by ctest deploy_lint (tests/server/deploy_lint.py); see deploy/README.md.
name: unfold

# The image and the settings api and worker share (a Compose extension field, merged below).
x-unfold: &unfold
  build:
    context: ..
    dockerfile: Dockerfile
  image: unfold:latest
  restart: unless-stopped
  depends_on:
    redis:
      condition: service_healthy

services:
  redis:
    image: redis:7
    command: ["redis-server", "--appendonly", "yes", "--appendfsync", "everysec",
              "--maxmemory-policy", "noeviction"]
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
      start_period: 5s
    restart: unless-stopped

  api:
    <<: *unfold
    environment:
      UNFOLD_ROLE: api
      UNFOLD_REDIS_URL: redis://redis:6379
      UNFOLD_REDIS_PREFIX: unfold
      # Bearer token on /v1/*: taken from the shell or an .env file beside this one; empty = none.
      UNFOLD_TOKEN: ${UNFOLD_TOKEN:-}
      # The api refuses a job whose memory estimate exceeds this (413) before it is enqueued, so
      # it must match the workers' budget (the default, half the host's memory, ignores limits).
      UNFOLD_MAX_JOB_MEMORY_MB: "3072"
      UNFOLD_SHUTDOWN_GRACE_S: "10"
    ports:
      - "8080:8080"
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    stop_grace_period: 20s

  worker:
    <<: *unfold
    environment:
      UNFOLD_ROLE: worker
      UNFOLD_REDIS_URL: redis://redis:6379
      UNFOLD_REDIS_PREFIX: unfold
      UNFOLD_WORKERS: "2"
      UNFOLD_MAX_JOB_MEMORY_MB: "3072"
      UNFOLD_CLAIM_TIMEOUT_S: "30"
      UNFOLD_MAX_ATTEMPTS: "3"
      UNFOLD_SHUTDOWN_GRACE_S: "60"
    # No published port: a worker serves only /healthz, /readyz and /metrics on 8080 inside.
    healthcheck:
      test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    # Longer than UNFOLD_SHUTDOWN_GRACE_S, so a running solve gets its grace before SIGKILL.
    stop_grace_period: 75s
    deploy:
      replicas: 2
      resources:
        limits:
          memory: 8g

volumes:
  redis-data:
