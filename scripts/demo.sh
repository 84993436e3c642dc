#!/usr/bin/env bash
# The main job end to end on built-in defaults: start muons-server, make the fractal terrain
# T1 and its virtual-lidar map, plan mission M3 through the server for its default vehicle
# profile (husky: the simulated Husky's measured limits and the planner settings chosen for
# it) with the paper's best parameter set (PS3), drive the plan with the simulated Husky, and
# print the result.
# Installs what it needs first (run as root on a fresh Debian 12 machine).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${MUONS_BUILD_DIR:-build}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j2 --target muons-server muons-sim muons-client
out="$build_dir/demo"
mkdir -p "$out"
rm -f "$out/server.port"

"$build_dir/server/muons-server" --listen 127.0.0.1:0 --data-dir "$out/data" --port-file "$out/server.port" \
  --metrics-listen off 2>"$out/server.log" &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null; wait "$server_pid" 2>/dev/null || true' EXIT
for _ in $(seq 500); do [ -s "$out/server.port" ] && break; sleep 0.02; done
port=$(head -1 "$out/server.port")
echo "muons-server listening on 127.0.0.1:$port (log: $out/server.log)"

sim=("$build_dir/sim/muons-sim" --terrain T1 --cache-dir "$out/cache")
"${sim[@]}" map
"${sim[@]}" missions
status=0
"${sim[@]}" trial --mission 3 --vehicle husky --params PS3 --seed 1 --server "127.0.0.1:$port" --paths --out "$out/trial.json" || status=$?
"${sim[@]}" picture --trial "$out/trial.json" --out "$out/T1.png"
echo "trial record: $out/trial.json; picture: $out/T1.png"
exit "$status"
