#!/usr/bin/env bash
# The main job end to end on built-in defaults: make a rough terrain point cloud, plan a
# 35 m mission across it with the paper's best parameter set (PS3) and print the result.
# Installs what it needs first (run as root on a fresh Debian 12 machine).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${MUONS_BUILD_DIR:-build}
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j2 --target muons-terrain muons-plan
out="$build_dir/demo"
mkdir -p "$out"
"$build_dir/planner/muons-terrain" --out "$out/terrain.pcd" --size 100 --spacing 0.1 --seed 7 \
  --keep-clear -17.5,0 --keep-clear 17.5,0
"$build_dir/planner/muons-plan" --map "$out/terrain.pcd" --start -17.5,0 --goal 17.5,0 --params PS3 --seed 1 \
  --out "$out/path.json"
echo "path written to $out/path.json"
