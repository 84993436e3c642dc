#!/usr/bin/env python3
"""Plans a results CSV's planned trials again through muons-server, with and without Bi-RRT's focus.

Each row's first plan request as a trial makes it (the mission's start and goal from the sim's
mission cache, the row's set and planner seed, the server's default `husky` profile), sent
with `muons-client plan` to a server holding the terrains' maps under their labels (T1s1,
...): with `--birrt-focus 0` (as before the focus), then the rows whose first search ran out
of iterations (`at_capability` or NO_PATH) again with the profile's focus, and --controls
more rows as well (their plans must be the same to the bit). One JSON line per plan in --out
(resumed).
Usage: focus_plans.py RESULTS.csv --cache-dir DIR --server HOST:PORT --out OUT.jsonl
       [--muons-client PATH] [--controls N]
"""
import argparse, glob, json, os, subprocess, sys

import pandas as pd


def missions(cache, terrain, seed):
    label = terrain if seed == 0 else f"{terrain}s{seed}"
    files = glob.glob(os.path.join(cache, f"{label}-missions-*.txt"))
    if len(files) != 1:
        raise SystemExit(f"{label}: expected one missions file in {cache}, found {len(files)}")
    out = {}
    for line in open(files[0]).read().splitlines()[1:]:
        f = line.split()
        out[int(f[0])] = tuple(float(v) for v in f[1:5])
    return out, label


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--cache-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--server", required=True)
    ap.add_argument("--muons-client", default="build/client/muons-client")
    ap.add_argument("--controls", type=int, default=10)
    a = ap.parse_args()
    rows = pd.read_csv(a.csv)
    rows = rows[rows["straight_line"] == 0]
    done = {}
    if os.path.exists(a.out):
        for l in open(a.out):
            if l.strip():
                r = json.loads(l)
                done[(r["key"], r["focus"])] = r
    out = open(a.out, "a")
    cache = {}

    def run(r, focus):
        if (r.key, focus) in done:
            return done[(r.key, focus)]
        k = (r.terrain, int(r.terrain_seed))
        if k not in cache:
            cache[k] = missions(a.cache_dir, *k)
        ms, label = cache[k]
        sx, sy, gx, gy = ms[int(r.mission)]
        cmd = [a.muons_client, "--server", a.server, "plan", label, "--start", f"{sx!r},{sy!r}", "--goal", f"{gx!r},{gy!r}", "--params", r.set,
               "--seed", str(int(r.seed)), "--json"] + ([] if focus else ["--birrt-focus", "0"])
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 1):
            raise SystemExit(f"{r.key}: {' '.join(cmd)}\n{p.stderr}")
        j = json.loads(p.stdout)
        ph = j.get("phases", [])
        rec = {"key": r.key, "focus": focus, "outcome": j["outcome"].replace("PLAN_OUTCOME_", "").lower(),
               "at_capability": j.get("atCapability", False), "exit": ph[0].get("exit", "") if ph else "",
               "iterations": ph[0].get("iterations", 0) if ph else 0, "length_m": j.get("pathLengthM", 0),
               "time_ms": j.get("planningTimeMs", 0), "message": j.get("message", "")}
        out.write(json.dumps(rec) + "\n")
        out.flush()
        done[(r.key, focus)] = rec
        print(f"{r.key} focus={focus}: {rec['outcome']} at_capability={rec['at_capability']} exit={rec['exit']}", file=sys.stderr)
        return rec

    controls = 0
    for _, r in rows.iterrows():
        base = run(r, False)
        ran_out = base["at_capability"] or base["outcome"] != "success"
        if ran_out or controls < a.controls:
            run(r, True)
            controls += not ran_out


if __name__ == "__main__":
    main()
