#!/usr/bin/env python3
"""Replays chosen rows of a generalization campaign (train only) with one more option, trial by
trial through muons-sim, and writes one CSV line per replay: the row's key, its outcome and
the replay's. Usage:
  replay.py CAMPAIGN.json RESULTS.csv --where 'failure_reason.str.startswith("START_UNTRAVERSABLE")'
            --option=--allow-untraversable-start --out screen.csv --server 127.0.0.1:PORT"""
import argparse, csv, json, os, subprocess, sys
import pandas as pd

ap = argparse.ArgumentParser()
ap.add_argument("campaign"); ap.add_argument("results")
ap.add_argument("--where", required=True, help="pandas query on the results rows (planned rows only)")
ap.add_argument("--option", action="append", default=[], help="muons-sim trial option to add (repeatable)")
ap.add_argument("--out", required=True); ap.add_argument("--server", required=True)
ap.add_argument("--sim", default="build/sim/muons-sim"); ap.add_argument("--cache-dir", default="muons-sim-cache")
ap.add_argument("--limit", type=int, default=0)
a = ap.parse_args()
c = json.load(open(a.campaign))
if c.get("split") != "train":
    sys.exit("replay.py: screens look at train campaigns only")
d = pd.read_csv(a.results)
d = d[d.straight_line == 0]
rows = d[d.eval(a.where, engine="python")] if a.where else d
if a.limit:
    rows = rows.head(a.limit)
done = set()
if os.path.exists(a.out):
    done = {r["key"] for r in csv.DictReader(open(a.out))}
base = [a.sim, "trial", "--missions", str(c.get("missions_per_terrain", 5)), "--separation", str(c.get("mission_separation_m", 10)),
        "--server", a.server, "--cache-dir", a.cache_dir, "--json"]
if c.get("vehicle_profile"): base += ["--vehicle-profile", c["vehicle_profile"]]
if c.get("partial_extensions"): base += ["--partial-extensions"]
if c.get("birrt_max_iterations"): base += ["--birrt-iterations", str(c["birrt_max_iterations"])]
if c.get("refine_time_s"): base += ["--refine-time", str(c["refine_time_s"])]
if c.get("dry_run_plans"): base += ["--dry-run-plans", str(c["dry_run_plans"])]
if c.get("goal_tolerance_m"): base += ["--goal-tolerance", str(c["goal_tolerance_m"])]
if c.get("allow_untraversable_start"): base += ["--allow-untraversable-start"]
new = not os.path.exists(a.out)
with open(a.out, "a", newline="") as f:
    w = csv.writer(f)
    if new:
        w.writerow(["key", "outcome", "failure_reason", "replay_outcome", "replay_failure_reason", "replay_plan_outcome"])
    for _, r in rows.iterrows():
        if r.key in done:
            continue
        cmd = base + ["--terrain", r.terrain, "--terrain-seed", str(int(r.terrain_seed)), "--mission", str(int(r.mission)),
                      "--params", r.set, "--seed", str(int(r.seed))] + a.option
        p = subprocess.run(cmd, capture_output=True, text=True)
        try:
            j = json.loads(p.stdout)
        except ValueError:
            sys.exit(f"replay.py: {r.key}: {p.stderr.strip()[-300:]}")
        w.writerow([r.key, r.outcome, r.failure_reason if isinstance(r.failure_reason, str) else "", j["outcome"],
                    j["failure_reason"], j["plan_outcome"]])
        f.flush()
        print(f"{r.key}: {r.outcome} -> {j['outcome']}", flush=True)
