#!/bin/bash
# A site larger than a server should hold whole: a 1 km procedural terrain at 0.1 m (100 M
# points) uploaded to muons-server with --max-loaded-points 20000000, saved as tiles, planned
# on, the server restarted and planned on again from the tiles; beside it the central 100 m of
# the same surface (1 M points) and the same 35 m mission. Prints times and the server's memory,
# and the restarted server's warm plans on the two maps taken in turn, with their medians' ratio.
#
#   bash bench/site_bench.sh [BUILD_DIR] [WORK_DIR] [SIZE_M] [ROUNDS]   (needs ~6 GB of disk, ~3 GB of RAM)
#   SITE_BENCH_REUSE=1 bash bench/site_bench.sh ...   the restarted part alone, on WORK_DIR's maps
set -euo pipefail
B=${1:-build}
W=${2:-/tmp/muons-site-bench}
SIZE=${3:-1000}
ROUNDS=${4:-8}
D=$W/data
REUSE=${SITE_BENCH_REUSE:-0}
if [ "$REUSE" != 1 ]; then
  rm -rf "$W"
  mkdir -p "$D"
fi
trap 'kill $PID 2>/dev/null || true' EXIT

rss() { grep -E "VmHWM|VmRSS|RssAnon|RssFile|RssShmem" /proc/$PID/status | tr -s ' \t' ' ' | tr '\n' ';'; echo; }
now() { date +%s.%N; }
since() { echo "$(now) - $1" | bc; }
start() {
  rm -f "$D/port"
  "$B/server/muons-server" --data-dir "$D" --listen 127.0.0.1:0 --port-file "$D/port" --metrics-listen off \
    --max-points 200000000 --max-upload-bytes 4000000000 --max-loaded-points 20000000 > "$D/server.log" 2>&1 &
  PID=$!
  for _ in $(seq 600); do [ -s "$D/port" ] && break; sleep 0.1; done
  S=127.0.0.1:$(head -1 "$D/port")
}
plan() {  # plan NAME MAP: the 35 m mission, PS3, seed 1, the paper's Husky
  local t0
  t0=$(now)
  "$B/client/muons-client" --server "$S" plan "$2" --start -17.5,0 --goal 17.5,0 --params PS3 --seed 1 \
    --vehicle husky-paper --json > "$W/plan_$1.json"
  echo "plan $1 on $2: $(since "$t0") s in all, $(planning_ms "$1") ms planning," \
       "$(grep -oE '"outcome": *"[A-Z_]*"' "$W/plan_$1.json" | grep -oE '[A-Z_]+"$' | tr -d '"')"
}
planning_ms() { grep -oE '"planningTimeMs": *[0-9.]*' "$W/plan_$1.json" | grep -oE '[0-9.]+$'; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }'; }

if [ "$REUSE" != 1 ]; then
  echo "== generating the site ($SIZE m at 0.1 m) and its central 100 m"
  "$B/planner/muons-terrain" --out "$W/site.pcd" --size "$SIZE" --spacing 0.1 --seed 1
  "$B/planner/muons-terrain" --out "$W/small.pcd" --size "$SIZE" --sample 100 --spacing 0.1 --seed 1

  start
  echo "== upload"
  t0=$(now)
  "$B/client/muons-client" --server "$S" upload "$W/site.pcd" --name site 2>/dev/null | head -3
  echo "upload: $(since "$t0") s; server: $(rss)"
  ID=$(ls "$D/maps" | grep '\.pcd$' | sed 's/\.pcd$//')
  # An upload is built straight into its saved tiles: there when the answer comes.
  if [ -e "$D/maps/$ID.tiles/meta.v1.bin" ]; then echo "its tiles at the answer: $(du -sh "$D/maps/$ID.tiles" | cut -f1) on disk"
  else echo "its tiles at the answer: MISSING"; fi
  plan first site; plan warm1 site; plan warm2 site; plan warm3 site
  "$B/client/muons-client" --server "$S" upload "$W/small.pcd" --name small 2>/dev/null | head -1
  plan small1 small; plan small2 small; plan small3 small; plan small4 small
  echo "server after the plans: $(rss)"
  kill -TERM $PID; wait $PID || true
fi

echo "== restarted"
start
echo "server: $(rss)"
plan restart_first site; plan restart_warm1 site; plan restart_warm2 site; plan restart_warm3 site
plan restart_small1 small; plan restart_small2 small; plan restart_small3 small; plan restart_small4 small
echo "server after the plans: $(rss)"
# Warm plans taken in turn, so that whatever else the machine runs weighs on both alike.
: > "$W/turns"
for r in $(seq "$ROUNDS"); do
  plan "turn${r}_site" site > /dev/null
  plan "turn${r}_small" small > /dev/null
  echo "$(planning_ms "turn${r}_site") $(planning_ms "turn${r}_small")" >> "$W/turns"
done
SITE_MS=$(cut -d' ' -f1 "$W/turns" | median)
SMALL_MS=$(cut -d' ' -f2 "$W/turns" | median)
echo "warm plans in turn, $ROUNDS rounds: site $(cut -d' ' -f1 "$W/turns" | tr '\n' ' ')ms; small $(cut -d' ' -f2 "$W/turns" | tr '\n' ' ')ms"
echo "medians: site $SITE_MS ms, small $SMALL_MS ms: $(echo "scale=3; $SITE_MS / $SMALL_MS" | bc) x"
echo "server after them: $(rss)"
kill -TERM $PID; wait $PID || true
