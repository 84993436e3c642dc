#!/usr/bin/env bash
# muons-client, the Python example, TLS and graceful shutdown against a real muons-server on
# a free loopback port. Usage: cli_client_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build=$1 src=$2
server_bin=$build/server/muons-server client=$build/client/muons-client
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$work/server.log" ] && tail -20 "$work/server.log"; exit 1; }

start_server() {  # start_server NAME [extra flags...]; sets $port and $pid
  local name=$1; shift
  rm -f "$work/$name.port"
  "$server_bin" --listen 127.0.0.1:0 --data-dir "$work/$name" --port-file "$work/$name.port" \
    --metrics-listen off "$@" 2>>"$work/server.log" &
  pid=$!
  pids+=("$pid")
  for _ in $(seq 500); do [ -s "$work/$name.port" ] && break; sleep 0.02; done
  port=$(head -1 "$work/$name.port" 2>/dev/null) || fail "server $name did not start"
}
expect_status() {  # expect_status WANT COMMAND...
  local want=$1; shift
  "$@" >"$work/out" 2>"$work/err"
  local got=$?
  [ "$got" = "$want" ] || fail "$* exited $got, expected $want: $(cat "$work/err")"
}

"$build/planner/muons-terrain" --out "$work/t.pcd" --size 40 --seed 3 --keep-clear -15,0 --keep-clear 15,0 2>/dev/null
# A robot's new scan of the middle of it, for the live-map updates.
"$build/planner/muons-terrain" --out "$work/scan.pcd" --size 4 --seed 5 --relief 0.2 --mounds 0 --rocks 0 2>/dev/null
start_server plain
c=("$client" --server "127.0.0.1:$port")
expect_status 0 "${c[@]}" health
grep -q SERVING "$work/out" || fail "health is not SERVING"
expect_status 0 "${c[@]}" upload "$work/t.pcd" --name field
grep -q "160801 points" "$work/out" || fail "upload summary: $(cat "$work/out")"
expect_status 0 "${c[@]}" maps
grep -q field "$work/out" || fail "maps lists no field"
expect_status 0 "${c[@]}" --json get field
grep -q '"pointCount": "160801"' "$work/out" || fail "get --json: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --seed 2 --out "$work/plan.json"
grep -q "outcome     SUCCESS" "$work/out" || fail "plan summary: $(cat "$work/out")"
grep -q "^vehicle     0.99 x 0.68 m, roll " "$work/out" || fail "plan names no vehicle (the default husky's footprint): $(cat "$work/out")"
grep -q '"outcome": "PLAN_OUTCOME_SUCCESS"' "$work/plan.json" || fail "plan --out JSON"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --stream
grep -q "lto     done" "$work/err" || fail "plan --stream shows no progress"
# A 3 s budget, but the first path within 31 m is good enough: the client stops there.
t0=$(date +%s%N)
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --stream --time-budget 3 --good-enough 31
elapsed_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
grep -q "^path .*(lto)" "$work/err" || fail "plan --stream shows no path improvements: $(cat "$work/err")"
grep -q "stopped by the client" "$work/out" || fail "--good-enough did not stop early: $(cat "$work/out")"
[ "$elapsed_ms" -lt 2500 ] || fail "--good-enough took $elapsed_ms ms of a 3 s budget"
# What TA sees: the map as a raster, drawn with the plan's path, and written for GIS tools.
expect_status 0 "${c[@]}" assess-map field --res 1 --plan "$work/plan.json" --png "$work/ta.png" --geotiff "$work/ta.tif"
grep -q "^grid        40 x 40 cells of 1.00 m" "$work/out" || fail "assess-map summary: $(cat "$work/out")"
grep -q "traversable" "$work/out" || fail "assess-map counts no traversable cell: $(cat "$work/out")"
[ "$(head -c 8 "$work/ta.png" | od -An -c | tr -d ' ')" = '211PNG\r\n032\n' ] || fail "assess-map --png wrote no PNG"
[ "$(head -c 4 "$work/ta.tif" | od -An -tx1 | tr -d ' ')" = 49492a00 ] || fail "assess-map --geotiff wrote no TIFF"
expect_status 0 "${c[@]}" assess-map field --box -10,-5,10,5 --heading 0 --heading 90
grep -q "^grid        40 x 20 cells of 0.50 m .* 2 layers" "$work/out" || fail "assess-map --box --heading: $(cat "$work/out")"
expect_status 2 "${c[@]}" assess-map field --headings 4 --heading 0
grep -q -- "--headings: give --headings N" "$work/err" || fail "assess-map --headings with --heading: $(cat "$work/err")"
expect_status 67 "${c[@]}" assess-map field --res 0.001   # INVALID_ARGUMENT, naming the field
grep -q "resolution" "$work/err" || fail "assess-map --res 0.001: $(cat "$work/err")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --seed 2 --geojson "$work/plan.geojson"
grep -q '"type": "LineString"' "$work/plan.geojson" || fail "plan --geojson: $(cat "$work/plan.geojson")"
/usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['features'][0]['geometry']['coordinates'][0][:2]==[-15,0], d" \
  "$work/plan.geojson" || fail "plan --geojson does not start at the start"
# Bad client options: status 2 and the option named (not a silent default, not an RPC error).
expect_status 2 "${c[@]}" plan field --start -15,0 --goal 15,0 --stream --good-enough -1
grep -q -- "--good-enough: must be > 0" "$work/err" || fail "--good-enough -1: $(cat "$work/err")"
expect_status 2 "${c[@]}" --timeout 0 maps
grep -q -- "--timeout: must be > 0" "$work/err" || fail "--timeout 0: $(cat "$work/err")"
expect_status 2 "${c[@]}" plan field --start -15,0 --goal 15,0 --seed -1
grep -q -- "--seed: must be an integer" "$work/err" || fail "--seed -1: $(cat "$work/err")"
expect_status 2 "${c[@]}" plan field --start -15,0 --goal 15,0 --good-enough 31   # needs --stream
expect_status 1 "${c[@]}" plan field --start -19.9,0 --goal 15,0 --vehicle husky-paper   # untraversable start: an outcome
grep -q "^passes at   (" "$work/out" || fail "untraversable start without the nearest passing pose: $(cat "$work/out")"
expect_status 1 "${c[@]}" plan field --start -15,0 --goal 19.95,0 --vehicle husky-paper   # goal over the map's edge
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 19.95,0 --vehicle husky-paper --goal-tolerance 1.5
grep -q "goal        substituted (goal was hole)" "$work/out" || fail "goal tolerance summary: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --partial-extensions --json
grep -q '"outcome": "PLAN_OUTCOME_SUCCESS"' "$work/out" || fail "plan --partial-extensions: $(cat "$work/out")"
expect_status 1 "${c[@]}" plan field --start -15,0 --goal 15,0 --birrt-iterations 1 --birrt-focus 3 --geojson "$work/none.geojson"   # too few: no_path
grep -q "within 1 iterations and 3 more focused where its trees came nearest" "$work/out" || fail "plan --birrt-iterations 1 --birrt-focus 3: $(cat "$work/out")"
grep -q "the plan has no path: .* not written (--geojson)" "$work/err" || fail "--geojson without a path: $(cat "$work/err")"
[ ! -e "$work/none.geojson" ] || fail "--geojson wrote a file for a plan with no path"
grep -q "^frontier    start tree .* m from the goal at .*, trees .* m apart at (" "$work/out" || fail "no_path without its frontier line: $(cat "$work/out")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --birrt-iterations 2000000   # INVALID_ARGUMENT
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --birrt-focus 2000000
grep -q "birrt_focus_iterations" "$work/err" || fail "--birrt-focus out of range without the field: $(cat "$work/err")"
expect_status 2 "${c[@]}" plan field --start -15,0 --goal 15,0 --birrt-focus -1
grep -q -- "--birrt-focus" "$work/err" || fail "--birrt-focus -1 without the flag: $(cat "$work/err")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --refine-time 0.2 --json
grep -q '"name": "refine"' "$work/out" || fail "plan --refine-time: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --refine-time 0.2 --w-turn 1 --json
grep -q '"name": "refine"' "$work/out" || fail "plan --w-turn: $(cat "$work/out")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --refine-time 0.2 --w-turn -1   # INVALID_ARGUMENT
grep -q "w_turn" "$work/err" || fail "plan --w-turn -1 names no field: $(cat "$work/err")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --refine-evaluations 3000 --w-terrain 1 --json
grep -q '"name": "refine"' "$work/out" || fail "plan --w-terrain: $(cat "$work/out")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --refine-evaluations 3000 --w-terrain 500   # INVALID_ARGUMENT
grep -q "w_terrain" "$work/err" || fail "plan --w-terrain 500 names no field: $(cat "$work/err")"
las=$src/../shared/realmaps/las/4_6_crop.las
if [ -f "$las" ]; then  # a LAS file written by other software (PDAL's test data)
  expect_status 0 "${c[@]}" upload "$las" --name crop --ground-only
  grep -q "points not classified ground left out" "$work/out" || fail "LAS upload summary: $(cat "$work/out")"
  cp "$las" "$work/crop.laz" && chmod u+w "$work/crop.laz"
  printf '\x83' | dd of="$work/crop.laz" bs=1 seek=104 conv=notrunc status=none  # LASzip's mark on format 3
  expect_status 67 "${c[@]}" upload "$work/crop.laz" --name crop-laz
  grep -q "LAZ (compressed LAS) cannot be read" "$work/err" || fail "LAZ upload: $(cat "$work/err")"
  expect_status 67 "${c[@]}" upload "$work/t.pcd" --name pcd-ground --ground-only
  grep -q "header.ground_only" "$work/err" || fail "ground_only on PCD: $(cat "$work/err")"
fi
expect_status 0 "${c[@]}" plan field --start -19.9,0 --goal 15,0 --vehicle husky-paper --allow-untraversable-start
grep -q "start       hole, allowed" "$work/out" || fail "allowed start summary: $(cat "$work/out")"
# Vehicle profiles: the built-ins, an operator's (stored, named in plans, deleted), bad ones.
expect_status 0 "${c[@]}" profiles
grep -q "^husky .*(built in)" "$work/out" || fail "profiles without husky: $(cat "$work/out")"
grep -q "^husky-paper .*(built in)" "$work/out" || fail "profiles without husky-paper: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --json   # the default: husky, refined
grep -q '"name": "refine"' "$work/out" || fail "the default profile does not refine: $(cat "$work/out")"
printf '{"name": "cart", "description": "a small cart", "vehicle": {"length": 0.8, "width": 0.6, "roughness_limit": 0.1},
 "planner": {"refine_evaluations": 0}}
' > "$work/cart.json"
expect_status 0 "${c[@]}" put-profile "$work/cart.json"
expect_status 0 "${c[@]}" profiles --json
grep -q '"name": "cart"' "$work/out" || fail "stored profile not listed: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --vehicle cart --json
grep -q '"name": "refine"' "$work/out" && fail "profile cart (no refinement) refined: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --vehicle "$work/cart.json" --width 0.5   # a file, one field overridden
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --vehicle nosuch
grep -q 'unknown vehicle profile "nosuch" (known: husky, husky-paper, cart)' "$work/err" || fail "unknown profile: $(cat "$work/err")"
printf '{"name": "bad", "vehicle": {"roll_limit": 3}}
' > "$work/bad.json"
expect_status 2 "${c[@]}" put-profile "$work/bad.json"
grep -q "vehicle.roll_limit" "$work/err" || fail "bad profile names no field: $(cat "$work/err")"
expect_status 0 "${c[@]}" delete-profile cart
# Profiles from a file at server start: stored and listed; a bad file stops the server naming the field.
plain_port=$port plain_pid=$pid
start_server profiled --vehicle-profiles "$work/cart.json"
expect_status 0 "$client" --server "127.0.0.1:$port" profiles
grep -q "^cart .*a small cart" "$work/out" || fail "--vehicle-profiles not stored: $(cat "$work/out")"
kill "$pid"
port=$plain_port pid=$plain_pid
expect_status 2 "$server_bin" --listen 127.0.0.1:0 --data-dir "$work/badprof" --metrics-listen off --vehicle-profiles "$work/bad.json"
grep -q "vehicle.roll_limit" "$work/err" || fail "bad --vehicle-profiles: $(cat "$work/err")"
expect_status 69 "${c[@]}" delete-profile cart   # NOT_FOUND
expect_status 67 "${c[@]}" delete-profile husky  # built in
expect_status 0 "${c[@]}" plan field --start -15,0 --goal 15,0 --keep-out 0,0,3 --keep-out 8,2,1 --json
/usr/bin/python3 -c "
import json, math, sys
w = [(p.get('x', 0), p.get('y', 0)) for p in json.load(open(sys.argv[1]))['waypoints']]  # proto JSON leaves zeros out
near = min(math.hypot(a[0] + (b[0] - a[0]) * k / 50, a[1] + (b[1] - a[1]) * k / 50) for a, b in zip(w, w[1:]) for k in range(51))
assert near > 3, near" "$work/out" || fail "plan --keep-out 0,0,3: the path enters the zone: $(cat "$work/out")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --keep-out 14,0,2   # INVALID_ARGUMENT
grep -q "keep_out\[0\]: holds the goal" "$work/err" || fail "plan --keep-out over the goal: $(cat "$work/err")"
expect_status 2 "${c[@]}" plan field --start -15,0 --goal 15,0 --keep-out 0,0
grep -q -- "--keep-out" "$work/err" || fail "plan --keep-out X,Y: $(cat "$work/err")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --goal-tolerance -1
grep -q "goal_tolerance_m" "$work/err" || fail "bad goal tolerance: $(cat "$work/err")"
expect_status 67 "${c[@]}" plan field --start -15,0 --goal 15,0 --params PS0   # INVALID_ARGUMENT = 64 + 3
expect_status 69 "${c[@]}" plan nosuch --start -15,0 --goal 15,0               # NOT_FOUND = 64 + 5
expect_status 2 "${c[@]}" plan field --start -15 --goal 15,0                   # bad usage
expect_status 0 "${c[@]}" assess field --pose 0,0 --pose -15,0,1.57
[ "$(wc -l <"$work/out")" = 2 ] || fail "assess prints one line per pose"
expect_status 0 "${c[@]}" presets
grep -q "^PS18" "$work/out" || fail "presets"
expect_status 0 /usr/bin/python3 "$src/client/python/muons_example.py" --server "127.0.0.1:$port" "$work/t.pcd" \
  --start=-15,0 --goal=15,0 --add-scan "$work/scan.pcd" --sensor-origin 0,0,2 --remove-box 5,-3,7,3 --keep-out=0,0,2
grep -q "outcome PLAN_OUTCOME_SUCCESS on version 1" "$work/out" || fail "python example: $(cat "$work/out")"
grep -q "^  vehicle 0.99 x 0.68 m: roll " "$work/out" || fail "python example names no vehicle: $(cat "$work/out")"
grep -q "updated .* to version 2: .* ([1-9][0-9]* removed, [0-9]* cleared, 1681 added)" "$work/out" || fail "python example's update: $(cat "$work/out")"
grep -q "outcome PLAN_OUTCOME_SUCCESS on version 2" "$work/out" || fail "python example's plan after the update: $(cat "$work/out")"
grep -q "^TA around the mission: traversable" "$work/out" || fail "python example's AssessRegion: $(cat "$work/out")"
# Live maps: a scan added from its sensor, a box removed, versions named, kept and deleted.
expect_status 0 "${c[@]}" update field --add "$work/scan.pcd" --origin 0,0,2
grep -q "version 2: [0-9]* points (0 removed in regions, [0-9]* cleared by the scan's beams, 1681 added)" "$work/out" \
  || fail "update --add summary: $(cat "$work/out")"
expect_status 0 "${c[@]}" update field --remove-box 5,-3,7,3 --remove-polygon 8,-3,10,-3,9,3 --expect-version 2
grep -q "version 3: .* ([1-9][0-9]* removed in regions, 0 cleared" "$work/out" || fail "update --remove-box: $(cat "$work/out")"
# The map was in memory: the server redid it only near the edit (a few thousand of 160,000 points).
grep -q "version 3: .*ms (redone near the edit: [0-9]\{1,5\} points, [0-9]\{1,3\} ray-cast tiles)" "$work/out" || fail "update not incremental: $(cat "$work/out")"
expect_status 0 "${c[@]}" get field@1
grep -q "160801 points" "$work/out" || fail "get field@1: $(cat "$work/out")"
expect_status 0 "${c[@]}" plan field@2 --start -15,0 --goal 15,0 --vehicle husky-paper --json
grep -q '"mapVersion": "2"' "$work/out" || fail "plan field@2: $(cat "$work/out")"
expect_status 74 "${c[@]}" update field --remove-box 0,0,1,1 --expect-version 2   # ABORTED = 64 + 10
grep -q "is at version 3" "$work/err" || fail "update --expect-version: $(cat "$work/err")"
expect_status 67 "${c[@]}" update field --remove-box 1,0,1,1   # no area
grep -q "header.remove\[0\]" "$work/err" || fail "update with an empty box: $(cat "$work/err")"
expect_status 2 "${c[@]}" update field
expect_status 2 "${c[@]}" update field --remove-box 0,0,1,1 --origin 0,0,1
expect_status 0 "${c[@]}" delete field --versions-before 3
grep -q "versions kept 3 to 3" "$work/out" || fail "delete --versions-before: $(cat "$work/out")"
expect_status 69 "${c[@]}" get field@2   # NOT_FOUND: deleted
expect_status 0 "${c[@]}" delete field
expect_status 69 "${c[@]}" get field

# Graceful shutdown: a plan in flight at SIGTERM finishes; the server exits.
"${c[@]}" plan t --start -15,0 --goal 15,0 >/dev/null 2>&1 || true
slow=(--param-values 1.0,1.0,1.0,0.01,1e9,0.5,0.01)
"${c[@]}" plan t --start -15,0 --goal 15,0 --time-budget 1.5 --stream "${slow[@]}" >"$work/inflight" 2>&1 &
client_pid=$!
# SIGTERM once the plan runs (its first phase has started), however loaded the machine is.
for _ in $(seq 400); do grep -q "started" "$work/inflight" && break; sleep 0.05; done
kill -TERM "$pid"
wait "$client_pid"
grep -q "TIMED_OUT" "$work/inflight" || fail "the in-flight plan did not finish during the grace period: $(cat "$work/inflight")"
for _ in $(seq 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
kill -0 "$pid" 2>/dev/null && fail "server still running after SIGTERM"

# Bad server options: status 2 and the option named. A port past 65535 used to be taken
# modulo 65536 (99999 listened on 34463).
for bad in "--listen 127.0.0.1:99999" "--listen 127.0.0.1:" "--metrics-listen 127.0.0.1:notaport"; do
  # shellcheck disable=SC2086
  expect_status 2 timeout 20 "$build/server/muons-server" --data-dir "$work/bad" $bad
  grep -q -- "${bad%% *}: must be HOST:PORT" "$work/err" || fail "muons-server $bad: $(cat "$work/err")"
done
# A grace past an hour is refused (1e12 s overflowed the clock: plans cancelled at once).
expect_status 2 timeout 20 "$build/server/muons-server" --data-dir "$work/bad" --shutdown-grace 1e12
grep -q -- "--shutdown-grace: must be in \[0, 3600\] s" "$work/err" || fail "muons-server --shutdown-grace 1e12: $(cat "$work/err")"

# TLS with a self-signed certificate, and a bearer token.
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -addext subjectAltName=DNS:localhost \
  -keyout "$work/key.pem" -out "$work/cert.pem" 2>/dev/null || fail "openssl"
echo "tok-123" >"$work/token"
start_server tls --tls-cert "$work/cert.pem" --tls-key "$work/key.pem" --auth-token-file "$work/token"
t=("$client" --server "127.0.0.1:$port" --tls-ca "$work/cert.pem" --tls-server-name localhost)
expect_status 0 "${t[@]}" health
expect_status 80 "${t[@]}" maps                          # UNAUTHENTICATED = 64 + 16
expect_status 0 "${t[@]}" --token-file "$work/token" maps
expect_status 78 "$client" --server "127.0.0.1:$port" --timeout 3 health   # plaintext to a TLS port: UNAVAILABLE
echo "1 passed, 0 failed"
