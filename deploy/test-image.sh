#!/usr/bin/env bash
# Builds the two images from deploy/Dockerfile with podman (no Docker engine runs on these
# machines): muons-server (server + client, only the libraries they load) and muons-sim (sim,
# client, report). Starts a server container, waits for its gRPC health, uploads a map and
# plans through it, restarts it and checks its maps survived on the volume; then runs
# deploy/compose.yaml with podman-compose (server + the small campaign and its report), checks
# the report and takes it down. Run as root from the repository: bash deploy/test-image.sh
# (~20 min the first time: the base image and the build stage; later builds reuse layers).
set -euo pipefail
cd "$(dirname "$0")/.."
log() { echo "test-image: $*"; }
export DEBIAN_FRONTEND=noninteractive
need=()
for p in podman runc debootstrap podman-compose golang-github-containernetworking-plugin-dnsname; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
[ ${#need[@]} -eq 0 ] || { apt-get update -q && apt-get install -y -q --no-install-recommends "${need[@]}"; }
# crun fails on this kernel's hybrid cgroups: runc, cgroupfs, no default ulimits, for podman and
# podman-compose alike (CONTAINERS_CONF). Images are built in Docker format: the OCI format has
# no HEALTHCHECK.
conf=$(mktemp --suffix=.conf)
printf '[containers]\ndefault_ulimits = []\n[engine]\ncgroup_manager = "cgroupfs"\nruntime = "runc"\n' >"$conf"
export CONTAINERS_CONF=$conf
pm=(podman --runtime runc)
base=docker.io/library/debian:bookworm-slim
if ! "${pm[@]}" image exists "$base"; then
  mirror=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  mirror=${mirror:-http://deb.debian.org/debian}
  rootfs=$(mktemp -d)
  log "making the base image with debootstrap from $mirror"
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >/dev/null
  tar -C "$rootfs" -c . | "${pm[@]}" import - "$base" >/dev/null
  rm -rf "$rootfs"
fi
size_mb() { "${pm[@]}" image inspect "$1" --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}'; }
start=$(date +%s)
for target in server sim; do
  log "building muons-$target"
  "${pm[@]}" build --format docker --pull=never --network host --target "$target" -t "muons-$target" \
    -f deploy/Dockerfile . >"/tmp/muons-image-$target.log" 2>&1 || { tail -30 "/tmp/muons-image-$target.log"; exit 1; }
done
log "images built in $(( $(date +%s) - start )) s: muons-server $(size_mb muons-server), muons-sim $(size_mb muons-sim), base $(size_mb "$base")"

build=${MUONS_BUILD_DIR:-build}
[ -x "$build/client/muons-client" ] || cmake --build "$build" --target muons-client muons-terrain
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
mport=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
name=muons-test-$$
volume=muons-test-data-$$
cleanup() { "${pm[@]}" rm -f "$name" >/dev/null 2>&1 || true; "${pm[@]}" volume rm -f "$volume" >/dev/null 2>&1 || true; }
trap cleanup EXIT
"${pm[@]}" run -d --name "$name" --network host -v "$volume:/data" \
  -e MUONS_LISTEN="127.0.0.1:$port" -e MUONS_METRICS_LISTEN="127.0.0.1:$mport" muons-server >/dev/null
client=("$build/client/muons-client" --server "127.0.0.1:$port")
wait_healthy() {
  for _ in $(seq 100); do "${client[@]}" --timeout 1 health >/dev/null 2>&1 && return 0; sleep 0.2; done
  "${pm[@]}" logs "$name" | tail -20
  return 1
}
wait_healthy || { log "FAIL: no health"; exit 1; }
"${pm[@]}" healthcheck run "$name" >/dev/null || { log "FAIL: the image's HEALTHCHECK failed"; exit 1; }
log "container healthy on 127.0.0.1:$port (HEALTHCHECK passes)"
map=$(mktemp --suffix=.pcd)
"$build/planner/muons-terrain" --out "$map" --size 40 --seed 3 --keep-clear -15,0 --keep-clear 15,0 2>/dev/null
"${client[@]}" upload "$map" --name field >/dev/null
"${client[@]}" plan field --start -15,0 --goal 15,0 --seed 2 | grep -q "outcome     SUCCESS" || { log "FAIL: plan"; exit 1; }
log "uploaded a map and planned through the container"
"${pm[@]}" restart "$name" >/dev/null
wait_healthy || { log "FAIL: no health after the restart"; exit 1; }
"${client[@]}" maps | grep -q field || { log "FAIL: the map did not survive the restart"; exit 1; }
"${client[@]}" plan field --start -15,0 --goal 15,0 --seed 2 | grep -q "outcome     SUCCESS" || { log "FAIL: plan after restart"; exit 1; }
"${pm[@]}" exec "$name" id -u | grep -qx 10001 || { log "FAIL: the server does not run as the muons user"; exit 1; }
rm -f "$map"
log "restarted: the map survived on the volume and plans again; runs as uid 10001"
cleanup

# The compose file, for real: the server, then the small campaign and its report against it by
# service name (the CNI dnsname plugin resolves `server`).
project=muonstest$$
compose=(podman-compose -f deploy/compose.yaml -p "$project")
compose_down() { "${compose[@]}" down -v >/dev/null 2>&1 || true; }
trap 'cleanup; compose_down' EXIT
log "compose up (server + small campaign)"
"${compose[@]}" up -d >/tmp/muons-compose.log 2>&1 || { tail -20 /tmp/muons-compose.log; exit 1; }
status=$("${pm[@]}" wait "${project}_campaign_1" 2>/dev/null || echo "?")
[ "$status" = 0 ] || { "${pm[@]}" logs "${project}_campaign_1" 2>&1 | tail -20; log "FAIL: the campaign exited $status"; exit 1; }
reports=$("${pm[@]}" volume inspect "${project}_reports" --format '{{.Mountpoint}}')
rows=$(($(wc -l <"$reports/small.csv") - 1))
[ "$rows" -gt 0 ] && [ -s "$reports/small-report/report.md" ] ||
  { ls -R "$reports" | head; log "FAIL: no campaign results or report on the volume"; exit 1; }
log "compose: the campaign wrote $rows trials and its report ($(ls "$reports/small-report" | wc -l) files) through service name 'server'"
compose_down
echo "2 passed, 0 failed"
