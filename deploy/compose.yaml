# muons-server plus a one-shot simulation client that runs the small campaign against it and
# writes the results and the report to a volume.
#   podman-compose -f deploy/compose.yaml up   (or docker compose where an engine runs)
# Build the images first: deploy/test-image.sh (podman; it also runs this file), or
#   docker build -f deploy/Dockerfile --target server -t muons-server . (and --target sim -t muons-sim)
services:
  server:
    image: muons-server
    command: ["--workers", "2", "--queue", "16"]
    environment:
      MUONS_LISTEN: 0.0.0.0:50051
      MUONS_METRICS_LISTEN: 0.0.0.0:9464
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9464:9464"
    volumes:
      - maps:/data
    healthcheck:
      test: ["CMD", "muons-client", "--server", "127.0.0.1:50051", "--timeout", "2", "health"]
      interval: 10s
      timeout: 3s
      retries: 3
  campaign:
    image: muons-sim
    depends_on:
      server:
        condition: service_healthy
    entrypoint: ["/bin/sh", "-c"]
    command:
      # depends_on's health condition is not honoured by every compose implementation
      # (podman-compose 1.0): wait for the server's gRPC health first.
      - >-
        until muons-client --server server:50051 --timeout 2 health >/dev/null 2>&1; do sleep 1; done &&
        muons-sim campaign /usr/share/muons/campaigns/small.json --server server:50051 --jobs 2
        --results /reports/small.csv --cache-dir /reports/cache &&
        python3 /usr/local/bin/muons-report /reports/small.csv --out /reports/small-report
    volumes:
      - reports:/reports
    restart: "no"
volumes:
  maps:
  reports:
