#!/usr/bin/env bash
# Builds the muons image from deploy/Dockerfile with podman (no Docker engine runs on these
# machines), starts a container, waits for its gRPC health, uploads a map and plans through
# it with muons-client, restarts the container and checks its maps survived on the volume.
# Run as root from the repository: bash deploy/test-image.sh   (~15 min the first time)
set -euo pipefail
cd "$(dirname "$0")/.."
log() { echo "test-image: $*"; }
export DEBIAN_FRONTEND=noninteractive
command -v podman >/dev/null && command -v runc >/dev/null && command -v debootstrap >/dev/null ||
  { apt-get update -q && apt-get install -y -q --no-install-recommends podman runc debootstrap; }
# crun fails on this kernel's hybrid cgroups: runc, cgroupfs, no default ulimits. Images are built in
# Docker format: the OCI format has no HEALTHCHECK.
if [ ! -f /etc/containers/containers.conf ]; then
  mkdir -p /etc/containers
  printf '[containers]\ndefault_ulimits = []\n[engine]\ncgroup_manager = "cgroupfs"\n' >/etc/containers/containers.conf
fi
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
log "building the image"
start=$(date +%s)
"${pm[@]}" build --format docker --pull=never --network host -t muons -f deploy/Dockerfile . >/tmp/muons-image-build.log 2>&1 ||
  { tail -30 /tmp/muons-image-build.log; exit 1; }
log "image built in $(( $(date +%s) - start )) s ($("${pm[@]}" image inspect muons --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}'))"

build=${MUONS_BUILD_DIR:-build}
[ -x "$build/client/muons-client" ] || cmake --build "$build" --target muons-client muons-terrain
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
mport=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
name=muons-test-$$
volume=muons-test-data-$$
cleanup() { "${pm[@]}" rm -f "$name" >/dev/null 2>&1 || true; "${pm[@]}" volume rm -f "$volume" >/dev/null 2>&1 || true; }
trap cleanup EXIT
"${pm[@]}" run -d --name "$name" --network host -v "$volume:/data" \
  -e MUONS_LISTEN="127.0.0.1:$port" -e MUONS_METRICS_LISTEN="127.0.0.1:$mport" muons >/dev/null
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
echo "1 passed, 0 failed"
