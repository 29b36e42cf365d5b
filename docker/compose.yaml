# One-command start from the repository's root:
#   docker compose -f docker/compose.yaml up --build      (or: podman-compose -f docker/compose.yaml up)
# vigil serve on http://127.0.0.1:8080 (this host's loopback only: write "8080:8080" under ports to
# serve other machines, and consider VIGIL_API_KEYS), plans in the named volume vigil-data.
name: vigil

services:
  vigil:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: vigil:latest
    # The image's CMD: vigil serve --host 0.0.0.0 --port 8080 --data-dir /var/lib/vigil. Every
    # other setting as VIGIL_<FLAG> (README, "Configuration"); uncomment or add as needed.
    environment:
      VIGIL_LOG_LEVEL: info
      VIGIL_RETENTION: 7d
      # VIGIL_WORKERS: "2"                      # plan threads (default: the host's cores)
      # VIGIL_QUEUE_LIMIT: "64"
      # VIGIL_API_KEYS: /run/secrets/vigil-keys  # with a secret or bind mount holding the keys file
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - vigil-data:/var/lib/vigil
    healthcheck:
      # (a string is CMD-SHELL: the list form is mangled by Debian's podman-compose 1.0.3)
      test: curl -fsS --max-time 4 -o /dev/null http://127.0.0.1:8080/healthz || exit 1
      interval: 30s
      timeout: 5s
      start_period: 10s
      retries: 3
    restart: unless-stopped
    # SIGTERM interrupts running plans within 10 s (they run again at the next start); allow that.
    stop_signal: SIGTERM
    stop_grace_period: 15s

volumes:
  vigil-data:
