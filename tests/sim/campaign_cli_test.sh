#!/usr/bin/env bash
# Campaigns end to end against a real muons-server on a free loopback port: a kill -9 in the
# middle and a resume give exactly the rows of an uninterrupted run; two shards merged give
# the unsharded rows; --jobs 2 gives them too, and its workers end when it is killed. Rows are compared on everything but times.
# Then the campaign report on the results. Usage: campaign_cli_test.sh BUILD_DIR
set -uo pipefail
build=$1
work=$(mktemp -d)
trap 'kill -9 ${server_pid:-0} 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"$build/server/muons-server" --listen 127.0.0.1:0 --data-dir "$work/data" --port-file "$work/port" --metrics-listen off 2>/dev/null &
server_pid=$!
for _ in $(seq 500); do [ -s "$work/port" ] && break; sleep 0.02; done
port=$(head -1 "$work/port") || fail "no server"
cat >"$work/c.json" <<JSON
{"name": "cli", "terrains": ["T2"], "terrain_seeds": [1], "missions": [1, 2], "terrain_size": 30, "mission_distance": 12,
 "parameter_sets": [{"preset": "PS3"}, {"preset": "PS14"}], "repetitions": 2, "straight_line_baseline": true, "seed": 3}
JSON
sim=("$build/sim/muons-sim" campaign "$work/c.json" --server "127.0.0.1:$port" --cache-dir "$work/cache" --quiet)
# Deterministic columns: key..distance, plan_outcome, planned length, outcome, failure, TPL, excess, drive time.
det() { tail -n +2 "$1" | cut -d, -f1-17,19-24 | sort; }

"${sim[@]}" --results "$work/full.csv" >/dev/null 2>&1 || fail "uninterrupted run"
[ "$(tail -n +2 "$work/full.csv" | wc -l)" = 10 ] || fail "expected 10 rows, got $(tail -n +2 "$work/full.csv" | wc -l)"

"${sim[@]}" --results "$work/killed.csv" >/dev/null 2>&1 &
run_pid=$!
rows_in() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
for _ in $(seq 600); do [ "$(rows_in "$work/killed.csv")" -ge 4 ] && break; sleep 0.05; done
kill -9 "$run_pid"; wait "$run_pid" 2>/dev/null
printf 'T2/M9/torn-row' >>"$work/killed.csv"   # as if killed in the middle of a write
before=$(tail -n +2 "$work/killed.csv" | wc -l)
[ "$before" -lt 11 ] || fail "the kill came too late to test anything"
"${sim[@]}" --results "$work/killed.csv" >"$work/resume.log" 2>&1 || fail "resume: $(grep -v Dbg "$work/resume.log")"
[ "$(det "$work/killed.csv")" = "$(det "$work/full.csv")" ] ||
  fail "resumed rows differ from the uninterrupted run: $(diff <(det "$work/killed.csv") <(det "$work/full.csv"))"

"${sim[@]}" --results "$work/s0.csv" --shard 0/2 >/dev/null 2>&1 || fail "shard 0"
"${sim[@]}" --results "$work/s1.csv" --shard 1/2 >/dev/null 2>&1 || fail "shard 1"
[ "$(tail -n +2 "$work/s0.csv" | wc -l)" = 5 ] || fail "shard 0 should hold half the trials"
"$build/sim/muons-sim" merge "$work/s0.csv" "$work/s1.csv" "$work/s1.csv" --out "$work/merged.csv" || fail "merge"
[ "$(det "$work/merged.csv")" = "$(det "$work/full.csv")" ] || fail "merged shards differ from the unsharded run"

"${sim[@]}" --results "$work/jobs.csv" --jobs 2 >/dev/null 2>&1 || fail "--jobs 2"
[ "$(det "$work/jobs.csv")" = "$(det "$work/full.csv")" ] || fail "--jobs 2 rows differ from the serial run"
# Killing a --jobs run ends its workers too (they would go on appending rows unseen).
"${sim[@]}" --results "$work/orphans.csv" --jobs 2 >/dev/null 2>&1 &
run_pid=$!
workers() { pgrep -f -- "--results $work/orphans.csv .*--worker" | wc -l; }
for _ in $(seq 600); do [ "$(workers)" -ge 2 ] && break; sleep 0.05; done
[ "$(workers)" -ge 2 ] || fail "--jobs 2 started no workers"
kill -TERM "$run_pid"; wait "$run_pid" 2>/dev/null
for _ in $(seq 200); do [ "$(workers)" = 0 ] && break; sleep 0.05; done
[ "$(workers)" = 0 ] || fail "workers outlived their killed campaign: $(workers) still running"
# As a container's pid 1 (as in deploy/k8s/campaign-job.yaml) the workers' parent is pid 1,
# which is no sign of an orphan: the run must still complete (where pid namespaces are allowed).
if unshare --pid --fork --mount-proc true 2>/dev/null; then
  unshare --pid --fork --mount-proc "${sim[@]}" --results "$work/pid1.csv" --jobs 2 >"$work/pid1.log" 2>&1 ||
    fail "--jobs 2 as pid 1: $(tail -3 "$work/pid1.log")"
  [ "$(det "$work/pid1.csv")" = "$(det "$work/full.csv")" ] || fail "--jobs 2 as pid 1: rows differ from the serial run"
fi
# Rows carry the map's checksum (one per terrain), the terrain seed and the reference path.
/usr/bin/python3 - "$work/full.csv" <<'PY' || fail "rows' checksum, seed or reference path"
import csv, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
planned = {r["map_checksum"] for r in rows if r["straight_line"] == "0"}
assert len(planned) == 1 and re.fullmatch(r"[0-9a-f]{16}", planned.pop()), "one map, one checksum"
assert all(r["terrain_seed"] == "1" for r in rows)
assert all(r["recoveries"] == "0" for r in rows), "stall recoveries are off unless the campaign asks"
assert all(float(r["reference_length_m"]) >= float(r["distance_m"]) - 0.75 for r in rows), "reference shorter than the line"
# The driven plan's TA on the map: set exactly where a plan was driven.
for r in rows:
    driven = r["straight_line"] == "0" and r["outcome"] != "plan_failed"
    assert (r["planned_max_ta_cost"] != "") == driven, r["key"]
    if driven:
        assert 0 < float(r["planned_mean_ta_cost"]) <= float(r["planned_max_ta_cost"]) < 1, r["key"]
PY
# muons-sim drive replays the campaign's paths without a server: the drive is deterministic,
# so every replayed path ends as its row says.
replay() {  # replay NAME FLAGS...: the full run's paths driven into $work/NAME.out
  local name=$1; shift
  "$build/sim/muons-sim" drive --terrain T2 --terrain-seed 1 --size 30 --cache-dir "$work/cache" \
    --paths-file "$work/full.csv.paths.jsonl" --json "$@" >"$work/$name.out" 2>"$work/$name.err"
  [ $? -le 1 ] || fail "drive $*: $(tail -3 "$work/$name.err")"
}
replay replay --trajectory
/usr/bin/python3 - "$work/full.csv" "$work/replay.out" <<'PY' || fail "replayed drives differ from the rows"
import csv, json, sys
rows = {r["key"]: r for r in csv.DictReader(open(sys.argv[1]))}
replayed = [json.loads(l) for l in open(sys.argv[2])]
driven = [j for j in replayed if j["outcome"] is not None]
assert len(driven) >= 6, f"only {len(driven)} paths replayed"
for j in driven:
    r = rows[j["key"]]
    assert j["outcome"] == r["outcome"], (j["key"], j["outcome"], r["outcome"])
    assert abs(j["tpl_m"] - float(r["tpl_m"])) < 1e-3, (j["key"], j["tpl_m"], r["tpl_m"])
    # the least progress in any 3 s at 1 m/s (none when the drive lasted less)
    assert j["least_progress_m"] is not None or j["drive_time_s"] < 3.2, j
    assert j["least_progress_m"] is None or j["drive_time_s"] >= 3, j
    assert j["least_progress_m"] is None or 0 <= j["least_progress_m"] <= 3.05, j
    # the driven trajectory: from the path's start to the drive's end, TPL long
    t = j["trajectory"]
    assert len(t) >= 2 and all(len(q) == 3 for q in t), j["key"]
    assert abs(t[-1][0] - j["end"][0]) < 2e-3 and abs(t[-1][1] - j["end"][1]) < 2e-3, j["key"]
    length = sum(sum((b - a) ** 2 for a, b in zip(p, q)) ** 0.5 for p, q in zip(t, t[1:]))
    assert abs(length - j["tpl_m"]) < 0.02 + 0.002 * j["tpl_m"], (j["key"], length, j["tpl_m"])
PY
# The same paths on the dry runs' heightmap, its shadows filled from their lowest rim: a
# record for every path the plain replay drove.
replay low --on-map --dry-run-hole-fill lowest
/usr/bin/python3 - "$work/replay.out" "$work/low.out" <<'PY' || fail "low-filled replays missing"
import json, sys
plain, low = ([json.loads(l) for l in open(f)] for f in sys.argv[1:3])
assert [j["key"] for j in plain] == [j["key"] for j in low]
assert all((a["outcome"] is None) == (b["outcome"] is None) for a, b in zip(plain, low))
PY
# With stall recoveries: a drive that never stalled is the same, one that stalled backed up.
replay rec --drive-recoveries 2
/usr/bin/python3 - "$work/replay.out" "$work/rec.out" <<'PY' || fail "replays with stall recoveries"
import json, sys
plain, rec = ([json.loads(l) for l in open(f)] for f in sys.argv[1:3])
assert [j["key"] for j in plain] == [j["key"] for j in rec]
for a, b in zip(plain, rec):
    if a["outcome"] is None:
        continue
    assert a["recoveries"] == 0, a
    if a["outcome"] != "stuck":
        assert (b["outcome"], b["tpl_m"], b["recoveries"]) == (a["outcome"], a["tpl_m"], 0), (a, b)
    else:
        assert b["recoveries"] >= 1 and b["tpl_m"] > a["tpl_m"], (a, b)
PY
# At half the tracker's speed a drive that reaches the goal both ways takes longer (the
# perturbed replays of docs/campaigns/generalization use 0.98-1.02).
replay slow --speed-scale 0.5
/usr/bin/python3 - "$work/replay.out" "$work/slow.out" <<'PY' || fail "replays at half speed"
import json, sys
plain, slow = ([json.loads(l) for l in open(f)] for f in sys.argv[1:3])
assert [j["key"] for j in plain] == [j["key"] for j in slow]
both = [(a, b) for a, b in zip(plain, slow) if a["outcome"] == b["outcome"] == "success"]
assert len(both) >= 3, f"only {len(both)} drives reached the goal at both speeds"
for a, b in both:
    assert b["drive_time_s"] > 1.6 * a["drive_time_s"], (a, b)
PY
# --trajectory is a field of the JSON record only.
"$build/sim/muons-sim" drive --terrain T2 --size 30 --paths-file "$work/full.csv.paths.jsonl" --trajectory \
  >/dev/null 2>"$work/traj.err" && fail "drive --trajectory without --json passed"
grep -q -- "--trajectory: needs --json" "$work/traj.err" || fail "drive --trajectory without --json: $(cat "$work/traj.err")"
# A campaign of straight lines only, on two terrain seeds, needs no map and no server.
cat >"$work/b.json" <<JSON
{"name": "b", "terrains": ["T2"], "terrain_seeds": [1, 3], "missions_per_terrain": 2, "terrain_size": 30,
 "mission_distance": 12, "straight_line_baseline": true, "repetitions": 1}
JSON
"$build/sim/muons-sim" campaign "$work/b.json" --server 127.0.0.1:1 --cache-dir "$work/cache" --results "$work/b.csv" --quiet \
  >"$work/b.log" 2>&1 || fail "baseline-only campaign: $(tail -3 "$work/b.log")"
[ "$(tail -n +2 "$work/b.csv" | cut -d, -f1 | sort | tr '\n' ' ')" = "T2s1/M1/straight-line/r1 T2s1/M2/straight-line/r1 T2s3/M1/straight-line/r1 T2s3/M2/straight-line/r1 " ] ||
  fail "baseline-only rows: $(tail -n +2 "$work/b.csv" | cut -d, -f1 | tr '\n' ' ')"
! grep -q "scanning" "$work/b.log" || fail "a baseline-only campaign scanned a map"
# The report, end to end, on the uninterrupted run: every section and figure.
/usr/bin/python3 "$(dirname "$0")/report_test.py" "$work/full.csv" >"$work/report.log" 2>&1 ||
  fail "report: $(tail -20 "$work/report.log")"
echo "1 passed, 0 failed"
